//! Tunables declared with their planner (OMPL's `declareParam`), and planners reachable by name.
//!
//! A planner's tunables are one struct, written once with [`tunables!`](crate::tunables): each
//! field with its one-line doc, its default and (for numbers) its range. The macro gives the
//! struct its [`Default`] and [`Tunables`]: the list of what is declared ([`Param`]: name, doc,
//! kind, default, range) and the range check ([`Tunables::check`]). The struct carries serde, so
//! every front end (run configurations, the command line's `--set`, Python's keyword arguments,
//! experiment files) fills it by the same deserialiser, and lists it from the same declaration.
//!
//! A planner that can be named implements [`Registered`]: its name, a summary, its tunables and
//! how it is built from them ([`Build`]). The facade's registry lists them; adding a planner is
//! its own file and one line there.

use crate::expansion::Expansion;
use crate::Planner;

pub use serde;

/// One declared tunable, as front ends list it (`tread plan --list-params`, `tread.planners()`).
#[derive(Debug, Clone, PartialEq, Eq, serde::Serialize)]
pub struct Param {
    /// Its name (the struct field's, as run configurations write it).
    pub name: &'static str,
    /// Its documentation, on one line.
    pub doc: String,
    /// What it takes: `integer`, `number`, `bool`, or `number or auto` (an optional number whose
    /// absence the planner fills from the problem).
    pub kind: &'static str,
    /// Its default, as a user writes it (`auto` for an unset optional number).
    pub default: String,
    /// The values it takes (`[1, 1024]`), for numbers with a declared range.
    pub range: Option<String>,
}

/// A tunable out of its range, or not a finite number.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
#[error("{name} is {value}; {limit}")]
pub struct ParamError {
    /// The tunable.
    pub name: &'static str,
    /// The value given.
    pub value: String,
    /// What it may be.
    pub limit: String,
}

/// A planner's tunables: a serde struct declared with [`tunables!`](crate::tunables).
pub trait Tunables: serde::Serialize + serde::de::DeserializeOwned + Default + Clone + std::fmt::Debug {
    /// The declared tunables, in their declaration's order.
    fn params() -> Vec<Param>;

    /// Checks every tunable: finite, and within its declared range.
    ///
    /// # Errors
    /// The first tunable that is not, with its value and its range.
    fn check(&self) -> Result<(), ParamError>;
}

/// A type a tunable may have.
pub trait TunableValue {
    /// The type of its range's ends.
    type Bound: TunableValue;
    /// What it takes, for the listing ([`Param::kind`]).
    const KIND: &'static str;
    /// The value as a user writes it.
    fn show(&self) -> String;
    /// Whether it is a finite value (numbers), or unset.
    fn finite(&self) -> bool;
    /// Whether it lies in `[lo, hi]` (an unset optional value does).
    fn within(&self, lo: &Self::Bound, hi: &Self::Bound) -> bool;
}

macro_rules! tunable_integer {
    ($($t:ty),*) => {$(
        impl TunableValue for $t {
            type Bound = $t;
            const KIND: &'static str = "integer";
            fn show(&self) -> String {
                self.to_string()
            }
            fn finite(&self) -> bool {
                true
            }
            fn within(&self, lo: &$t, hi: &$t) -> bool {
                lo <= self && self <= hi
            }
        }
    )*};
}

tunable_integer!(usize, u32, u64);

impl TunableValue for f64 {
    type Bound = f64;
    const KIND: &'static str = "number";
    fn show(&self) -> String {
        self.to_string()
    }
    fn finite(&self) -> bool {
        self.is_finite()
    }
    fn within(&self, lo: &f64, hi: &f64) -> bool {
        lo <= self && self <= hi
    }
}

impl TunableValue for bool {
    type Bound = bool;
    const KIND: &'static str = "bool";
    fn show(&self) -> String {
        self.to_string()
    }
    fn finite(&self) -> bool {
        true
    }
    fn within(&self, _: &bool, _: &bool) -> bool {
        true
    }
}

impl TunableValue for Option<f64> {
    type Bound = f64;
    const KIND: &'static str = "number or auto";
    fn show(&self) -> String {
        self.map_or_else(|| "auto".to_owned(), |v| v.to_string())
    }
    fn finite(&self) -> bool {
        self.is_none_or(f64::is_finite)
    }
    fn within(&self, lo: &f64, hi: &f64) -> bool {
        self.is_none_or(|v| *lo <= v && v <= *hi)
    }
}

/// Checks one tunable (what [`tunables!`](crate::tunables) generates calls).
///
/// # Errors
/// A non-finite value, or one outside `range`.
pub fn check_value<T: TunableValue>(
    name: &'static str,
    value: &T,
    range: Option<(T::Bound, T::Bound)>,
) -> Result<(), ParamError> {
    if !value.finite() {
        return Err(ParamError { name, value: value.show(), limit: "a tunable is a finite number".into() });
    }
    match range {
        Some((lo, hi)) if !value.within(&lo, &hi) => {
            Err(ParamError { name, value: value.show(), limit: format!("{name} is in {}", show_range(&lo, &hi)) })
        }
        _ => Ok(()),
    }
}

/// A declared range as the listing shows it: `[lo, hi]`.
pub fn show_range<T: TunableValue>(lo: &T, hi: &T) -> String {
    format!("[{}, {}]", lo.show(), hi.show())
}

/// A field's doc comment on one line (what [`tunables!`](crate::tunables) lists).
pub fn one_line(lines: &[&str]) -> String {
    lines.iter().map(|l| l.trim()).filter(|l| !l.is_empty()).collect::<Vec<_>>().join(" ")
}

/// Declares a planner's tunables once: the struct (its fields public, each with its doc), its
/// [`Default`] from the declared defaults, and [`Tunables`] from the declaration. A number may
/// declare its range `in [lo, hi]`. Give the struct its derives and serde attributes (it needs
/// `Serialize`, `Deserialize`, `Clone`, `Debug`, and `#[serde(default, deny_unknown_fields)]` so
/// that a configuration sets only what it names and a misspelt name is refused).
///
/// ```
/// tread_plan::tunables! {
///     /// A planner's tunables.
///     #[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
///     #[serde(default, deny_unknown_fields)]
///     pub struct MyParams {
///         /// Plans per expansion.
///         pub width: usize = 3, in [1, 64];
///         /// Expand greedily.
///         pub greedy: bool = true;
///     }
/// }
/// use tread_plan::params::Tunables;
/// assert_eq!(MyParams::default().width, 3);
/// assert_eq!(MyParams::params()[0].range.as_deref(), Some("[1, 64]"));
/// assert!(MyParams { width: 0, ..MyParams::default() }.check().is_err());
/// ```
#[macro_export]
macro_rules! tunables {
    (
        $(#[$meta:meta])*
        $vis:vis struct $name:ident {
            $(
                $(#[doc = $doc:expr])*
                $fvis:vis $field:ident : $ty:ty = $default:expr $(, in [$lo:expr, $hi:expr])? ;
            )*
        }
    ) => {
        $(#[$meta])*
        $vis struct $name {
            $(
                $(#[doc = $doc])*
                $fvis $field: $ty,
            )*
        }

        impl ::std::default::Default for $name {
            fn default() -> Self {
                $name { $($field: $default),* }
            }
        }

        impl $crate::params::Tunables for $name {
            fn params() -> ::std::vec::Vec<$crate::params::Param> {
                let d = <$name as ::std::default::Default>::default();
                ::std::vec![$(
                    $crate::params::Param {
                        name: ::std::stringify!($field),
                        doc: $crate::params::one_line(&[$($doc),*]),
                        kind: <$ty as $crate::params::TunableValue>::KIND,
                        default: $crate::params::TunableValue::show(&d.$field),
                        range: $crate::tunables!(@range $ty $(, $lo, $hi)?),
                    }
                ),*]
            }

            fn check(&self) -> ::std::result::Result<(), $crate::params::ParamError> {
                $(
                    $crate::params::check_value::<$ty>(
                        ::std::stringify!($field),
                        &self.$field,
                        $crate::tunables!(@bounds $ty $(, $lo, $hi)?),
                    )?;
                )*
                ::std::result::Result::Ok(())
            }
        }
    };
    (@range $ty:ty) => { ::std::option::Option::None };
    (@range $ty:ty, $lo:expr, $hi:expr) => {
        ::std::option::Option::Some($crate::params::show_range::<<$ty as $crate::params::TunableValue>::Bound>(
            &$lo, &$hi,
        ))
    };
    (@bounds $ty:ty) => { ::std::option::Option::None };
    (@bounds $ty:ty, $lo:expr, $hi:expr) => { ::std::option::Option::Some(($lo, $hi)) };
}

/// What a planner is built from besides its tunables.
pub struct Build {
    /// The expansion it grows its tree with.
    pub expansion: Box<dyn Expansion>,
    /// Propagation threads (0: every core; see [`crate::Dirt::threads`]).
    pub threads: usize,
    /// The world's cell size (m): a scale for tunables whose default depends on the world
    /// (SST's radii).
    pub cell_m: f64,
}

/// A planner reachable by its name from every front end: the facade's registry lists it, run
/// configurations name it (`planner = { kind = "NAME", … }`), and its tunables are set by name.
pub trait Registered: Planner + Sized + 'static {
    /// Its tunables.
    type Params: Tunables;
    /// Its name (`dirt`), as configurations write it.
    const NAME: &'static str;
    /// What it is, in one line.
    const SUMMARY: &'static str;
    /// The planner with `params` (checked by [`Tunables::check`] before) over `with`.
    fn build(params: Self::Params, with: Build) -> Self;
}
