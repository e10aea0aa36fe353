//! The planners reachable by name: from run configurations (`planner = { kind = "dirt", … }`),
//! the command line (`--planner`, `--set`, `--list-params`), Python (`planner=`, the tunables as
//! keyword arguments, `tread.planners()`) and experiment files.
//!
//! Each entry is a [`Registered`] planner: its name, summary, declared tunables
//! ([`tread_plan::tunables!`]) and how it is built. Its tunables are read from a run
//! configuration's table by the planner's own deserialiser (a name it does not declare is
//! refused) and checked against their declared ranges; a tunable left out takes its declared
//! default. Adding a planner: its file (`planners/greedy.rs` is one, written outside
//! `tread-plan` with its public kit) and its line in [`PLANNERS`].

use std::marker::PhantomData;

use serde::Deserialize as _;
use tread_plan::{Build, Dirt, Expansion, Param, Planner, Registered, Rrt, Sst, Tunables};

use crate::error::Error;

mod greedy;

pub use greedy::{Greedy, GreedyParams};

/// Every planner reachable by name, in the order listings show them.
pub static PLANNERS: &[&dyn PlannerEntry] = &[
    &Entry::<Dirt<Box<dyn Expansion>>>::NEW,
    &Entry::<Rrt<Box<dyn Expansion>>>::NEW,
    &Entry::<Sst<Box<dyn Expansion>>>::NEW,
    &Entry::<Greedy>::NEW,
];

/// The tunable every planner takes from the registry: the trees of a [`tread_plan::Portfolio`]
/// (1: the planner alone). The planner's own tunables are the same for every tree.
pub const TREES: &str = "trees";

/// The [`TREES`] tunable as listings show it.
fn trees_param() -> Param {
    Param {
        name: TREES,
        doc: format!(
            "Trees grown at once, each by this planner and a thread each while threads last, sharing their best costs every {} iterations (a portfolio); the cheapest tree's solution is the run's. The result depends on it, never on the threads. Unset in a run: 2 where round is 32 by default and the optimiser is off, else 1.",
            tread_plan::Portfolio::EXCHANGE_EVERY
        ),
        kind: "integer",
        default: "1".into(),
        range: Some(format!("[1, {}]", tread_plan::MAX_TREES)),
    }
}

/// The trees `set` asks for ([`TREES`]; 1 when it says nothing), checked.
///
/// # Errors
/// [`Error::Config`] (`planner.trees`) for a value that is not an integer in
/// `[1, `[`tread_plan::MAX_TREES`]`]`.
pub fn trees(set: &toml::Table) -> Result<usize, Error> {
    let Some(v) = set.get(TREES) else { return Ok(1) };
    let limit = format!("it must be an integer in [1, {}]", tread_plan::MAX_TREES);
    match v.as_integer() {
        Some(n) if (1..=tread_plan::MAX_TREES as i64).contains(&n) => Ok(n as usize),
        _ => Err(Error::config(&format!("planner.{TREES}"), format!("is {v}; {limit}"))),
    }
}

/// `set` without [`TREES`]: what the planner itself is built from.
fn own(set: &toml::Table) -> toml::Table {
    let mut own = set.clone();
    own.remove(TREES);
    own
}

/// A registered planner as the registry holds it (what [`Entry`] makes of a [`Registered`]).
pub trait PlannerEntry: Sync {
    /// Its name.
    fn name(&self) -> &'static str;
    /// What it is, in one line.
    fn summary(&self) -> &'static str;
    /// Its declared tunables, then [`TREES`].
    fn params(&self) -> Vec<Param>;
    /// Every tunable's value for the settings `set`: those set, the rest their defaults.
    ///
    /// # Errors
    /// [`Error::Config`] naming the tunable: one the planner does not declare, of the wrong
    /// type, not finite or out of its range.
    fn resolve(&self, set: &toml::Table) -> Result<toml::Table, Error>;
    /// The planner with the settings `set` over `with` (one tree: [`TREES`] is the caller's,
    /// see [`crate::Setup::planner`]).
    ///
    /// # Errors
    /// As [`PlannerEntry::resolve`].
    fn build(&self, set: &toml::Table, with: Build) -> Result<Box<dyn Planner>, Error>;
}

/// The registry's entry for the planner `P`.
pub struct Entry<P>(PhantomData<fn() -> P>);

impl<P> Entry<P> {
    /// The entry.
    pub const NEW: Self = Entry(PhantomData);
}

impl<P: Registered> Entry<P> {
    fn params_of(set: &toml::Table) -> Result<P::Params, Error> {
        let params = P::Params::deserialize(toml::Value::Table(set.clone())).map_err(|e| {
            // named by the tunable that fails alone, when one does (a value of the wrong type)
            let culprit = set.iter().find_map(|(k, v)| {
                let one = toml::Table::from_iter([(k.clone(), v.clone())]);
                P::Params::deserialize(toml::Value::Table(one)).err().map(|e| (k, e))
            });
            match culprit {
                Some((k, e)) if P::Params::params().iter().any(|p| p.name == k) => {
                    Error::config(&format!("planner.{k}"), format!("is {v}: {}", e.message(), v = set[k]))
                }
                _ => Error::config("planner", format!("{}: {}", P::NAME, e.message())),
            }
        })?;
        params
            .check()
            .map_err(|e| Error::config(&format!("planner.{}", e.name), format!("is {}; {}", e.value, e.limit)))?;
        Ok(params)
    }
}

impl<P: Registered> PlannerEntry for Entry<P> {
    fn name(&self) -> &'static str {
        P::NAME
    }

    fn summary(&self) -> &'static str {
        P::SUMMARY
    }

    fn params(&self) -> Vec<Param> {
        let mut params = P::Params::params();
        params.push(trees_param());
        params
    }

    fn resolve(&self, set: &toml::Table) -> Result<toml::Table, Error> {
        let trees = trees(set)?;
        let params = Self::params_of(&own(set))?;
        let mut table =
            toml::Table::try_from(&params).map_err(|e| Error::config("planner", format!("{}: {e}", P::NAME)))?;
        table.insert(TREES.into(), toml::Value::Integer(trees as i64));
        Ok(table)
    }

    fn build(&self, set: &toml::Table, with: Build) -> Result<Box<dyn Planner>, Error> {
        trees(set)?;
        Ok(Box::new(P::build(Self::params_of(&own(set))?, with)))
    }
}

/// The registered planner named `name`.
///
/// # Errors
/// [`Error::Config`] for a name no planner has, listing the names.
pub fn planner(name: &str) -> Result<&'static dyn PlannerEntry, Error> {
    PLANNERS.iter().copied().find(|p| p.name() == name).ok_or_else(|| {
        let names: Vec<&str> = PLANNERS.iter().map(|p| p.name()).collect();
        Error::config("planner", format!("is {}, not {name:?}", one_of(&names)))
    })
}

/// `a, b, c or d`.
fn one_of(names: &[&str]) -> String {
    match names.split_last() {
        Some((last, rest)) if !rest.is_empty() => format!("{} or {last}", rest.join(", ")),
        Some((last, _)) => (*last).to_owned(),
        None => String::new(),
    }
}

/// The registered planners' names.
pub fn names() -> Vec<&'static str> {
    PLANNERS.iter().map(|p| p.name()).collect()
}

/// A value for a tunable as text (`--set NAME=VALUE`): a TOML value (`8`, `0.5`, `true`,
/// `"text"`), or else the text itself.
pub fn parse_value(text: &str) -> toml::Value {
    toml::from_str::<toml::Table>(&format!("v = {text}"))
        .ok()
        .and_then(|mut t| t.remove("v"))
        .unwrap_or_else(|| toml::Value::String(text.to_owned()))
}
