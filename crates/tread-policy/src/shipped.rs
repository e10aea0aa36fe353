//! The policies shipped with tread, embedded in the binary: SAC (RLC) and SLC for each built-in
//! robot, from `training/policies/` (each card names the command that retrains it).

use crate::{PolicyError, PolicyModel};

macro_rules! shipped {
    ($($robot:literal, $folder:literal;)*) => {
        /// `(robot, algorithm, card text, ONNX bytes)` of every shipped policy.
        pub const POLICIES: &[(&str, &str, &str, &[u8])] = &[$(
            ($robot, "sac", include_str!(concat!("../../../training/policies/", $folder, "/sac.card.json")),
                include_bytes!(concat!("../../../training/policies/", $folder, "/sac.onnx"))),
            ($robot, "slc", include_str!(concat!("../../../training/policies/", $folder, "/slc.card.json")),
                include_bytes!(concat!("../../../training/policies/", $folder, "/slc.onnx"))),
        )*];
    };
}

shipped! {
    "first-order", "diff_drive_first_order";
    "second-order", "diff_drive_second_order";
    "segway", "segway_rmp440le";
}

/// The shipped policy `algo` (`sac` or `slc`) of a built-in robot, if there is one.
///
/// # Errors
/// [`PolicyError::Card`] if the embedded card is malformed (a build defect).
pub fn policy(robot: &str, algo: &str) -> Option<Result<PolicyModel, PolicyError>> {
    POLICIES
        .iter()
        .find(|(r, a, _, _)| *r == robot && *a == algo)
        .map(|(r, a, card, onnx)| PolicyModel::from_bytes(card, onnx, &format!("shipped {r}/{a}")))
}

/// The shipped policy `algo` trained on this robot's model file (matched by its SHA-256), e.g.
/// the Segway's inside any scene that includes the Segway's file.
///
/// # Errors
/// As [`policy`].
pub fn for_robot(robot: &tread_systems::Robot, algo: &str) -> Option<Result<PolicyModel, PolicyError>> {
    POLICIES.iter().find_map(|(r, a, card, _)| {
        let matches = *a == algo && crate::Card::parse(card, r).is_ok_and(|c| c.robot.sha256 == robot.model_sha256);
        matches.then(|| policy(r, a).expect("listed"))
    })
}
