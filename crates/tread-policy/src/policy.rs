//! [`PolicyModel`] (a card and its ONNX bytes, shared) and [`Policy`] (one ONNX Runtime session,
//! one per thread: `Session::run` takes `&mut self`).

use std::path::Path;
use std::sync::Arc;

use ort::session::builder::GraphOptimizationLevel;
use ort::session::Session;
use ort::value::{TensorElementType, TensorRef, ValueType};
use sha2::Digest;
use tread_systems::Robot;

use crate::card::{Card, PolicyKind};
use crate::runtime::environment;
use crate::PolicyError;

/// A policy as loaded: its card and its ONNX bytes (checked against each other). Cheap to share.
#[derive(Debug, Clone)]
pub struct PolicyModel {
    card: Arc<Card>,
    label: Arc<str>,
    onnx: Arc<[u8]>,
}

fn sha256_hex(bytes: &[u8]) -> String {
    sha2::Sha256::digest(bytes).iter().map(|b| format!("{b:02x}")).collect()
}

impl PolicyModel {
    /// A policy from its card file; the ONNX file is the card's `onnx.file` beside it.
    ///
    /// # Errors
    /// [`PolicyError::Card`] for an unreadable card, a missing ONNX file or a hash mismatch.
    pub fn load(card_path: &Path) -> Result<PolicyModel, PolicyError> {
        let card = Card::load(card_path)?;
        let onnx_path = card.onnx_path(card_path);
        let label = card_path.display().to_string();
        let bytes = std::fs::read(&onnx_path)
            .map_err(|e| PolicyError::card(&label, format!("ONNX file {}: {e}", onnx_path.display())))?;
        PolicyModel::from_parts(card, bytes.into(), &label)
    }

    /// A policy from card text and ONNX bytes (the shipped policies are embedded this way).
    ///
    /// # Errors
    /// As [`PolicyModel::load`].
    pub fn from_bytes(card_text: &str, onnx: &[u8], label: &str) -> Result<PolicyModel, PolicyError> {
        PolicyModel::from_parts(Card::parse(card_text, label)?, onnx.into(), label)
    }

    fn from_parts(card: Card, onnx: Arc<[u8]>, label: &str) -> Result<PolicyModel, PolicyError> {
        if let Some(want) = &card.onnx.sha256 {
            let got = sha256_hex(&onnx);
            if &got != want {
                return Err(PolicyError::card(
                    label,
                    format!(
                        "ONNX file {} has SHA-256 {}…, the card says {}…",
                        card.onnx.file,
                        &got[..12],
                        want.get(..12).unwrap_or(want)
                    ),
                ));
            }
        }
        Ok(PolicyModel { card: Arc::new(card), label: label.into(), onnx })
    }

    /// The card.
    pub fn card(&self) -> &Card {
        &self.card
    }

    /// Where it came from (file or shipped name).
    pub fn label(&self) -> &str {
        &self.label
    }

    /// Checks the card against the robot (see [`Card::check_robot`]) and the ONNX model's
    /// shapes against the card, by opening one session.
    ///
    /// # Errors
    /// [`PolicyError::Card`] for a mismatch; runtime errors as [`PolicyModel::session`].
    pub fn check(&self, robot: &Robot) -> Result<(), PolicyError> {
        self.card.check_robot(robot, &self.label)?;
        self.session().map(|_| ())
    }

    /// Opens an ONNX Runtime session (one thread, full graph optimisation) and checks the
    /// model's input and output against the card.
    ///
    /// # Errors
    /// [`PolicyError::RuntimeMissing`]/[`PolicyError::Runtime`] when ONNX Runtime is unavailable,
    /// [`PolicyError::Onnx`] when the bytes do not load, [`PolicyError::Card`] on a shape mismatch.
    pub fn session(&self) -> Result<Policy, PolicyError> {
        let env = environment()?;
        let onnx_err = |e: &dyn std::fmt::Display| PolicyError::onnx(&self.label, e);
        let session = Session::builder(env)
            .map_err(|e| onnx_err(&e))?
            .with_intra_threads(1)
            .map_err(|e| onnx_err(&e))?
            .with_optimization_level(GraphOptimizationLevel::Level3)
            .map_err(|e| onnx_err(&e))?
            .commit_from_memory(&self.onnx)
            .map_err(|e| onnx_err(&e))?;
        let c = &self.card.onnx;
        let check = |what: &str, outlets: &[ort::value::Outlet], name: &str, dim: usize| -> Result<(), PolicyError> {
            let [o] = outlets else {
                return Err(PolicyError::card(
                    &self.label,
                    format!("the ONNX model has {} {what}s, expected one", outlets.len()),
                ));
            };
            let (ok_shape, found) = match o.dtype() {
                ValueType::Tensor { ty, shape, .. } => {
                    let dims: Vec<String> =
                        shape.iter().map(|d| if *d < 0 { "batch".to_owned() } else { d.to_string() }).collect();
                    let ok = *ty == TensorElementType::Float32 && shape.len() == 2 && shape[1] == dim as i64;
                    (ok, format!("{ty} [{}]", dims.join(", ")))
                }
                _ => (false, "not a tensor".to_owned()),
            };
            if o.name() != name || !ok_shape {
                return Err(PolicyError::card(
                    &self.label,
                    format!(
                        "the ONNX model's {what} {:?} is {found}; the card says {name:?} float32 [batch, {dim}] \
                         (is the ONNX file another robot's or another policy's?)",
                        o.name(),
                    ),
                ));
            }
            Ok(())
        };
        check("input", session.inputs(), &c.input, c.input_dim)?;
        check("output", session.outputs(), &c.output, c.output_dim)?;
        Ok(Policy { model: self.clone(), session, out: Vec::new() })
    }
}

/// One inference session of a [`PolicyModel`].
pub struct Policy {
    model: PolicyModel,
    session: Session,
    out: Vec<f32>,
}

impl std::fmt::Debug for Policy {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Policy").field("model", &self.model.label).finish()
    }
}

impl Policy {
    /// The policy's card.
    pub fn card(&self) -> &Card {
        &self.model.card
    }

    /// The model it runs.
    pub fn model(&self) -> &PolicyModel {
        &self.model
    }

    /// What the output is.
    pub fn kind(&self) -> PolicyKind {
        self.model.card.kind
    }

    /// Runs `rows` inputs (row-major, `input_dim` each); returns `rows * output_dim` outputs.
    ///
    /// # Errors
    /// [`PolicyError::Onnx`] if ONNX Runtime fails or the input has the wrong length.
    pub fn run(&mut self, input: &[f32], rows: usize) -> Result<&[f32], PolicyError> {
        let c = &self.model.card.onnx;
        if input.len() != rows * c.input_dim || rows == 0 {
            return Err(PolicyError::onnx(
                &self.model.label,
                format!("{} inputs for {rows} rows of {}", input.len(), c.input_dim),
            ));
        }
        let label = &self.model.label;
        let tensor =
            TensorRef::from_array_view(([rows, c.input_dim], input)).map_err(|e| PolicyError::onnx(label, e))?;
        let outputs = self.session.run(ort::inputs![tensor]).map_err(|e| PolicyError::onnx(label, e))?;
        let (_, data) = outputs[0].try_extract_tensor::<f32>().map_err(|e| PolicyError::onnx(label, e))?;
        if data.len() != rows * c.output_dim {
            return Err(PolicyError::onnx(
                label,
                format!("{} outputs for {rows} rows of {}", data.len(), c.output_dim),
            ));
        }
        self.out.clear();
        self.out.extend_from_slice(data);
        Ok(&self.out)
    }
}
