//! # tread-python
//!
//! The native module `tread._tread` of the Python package `tread` (in `python/tread`): robots,
//! worlds, planning runs, propagation and rerun recordings from Python, over the `tread` facade
//! (the same [`tread::RunConfig`], [`tread::Setup`], [`tread::propagate`] and
//! [`tread_rerun::Recorder::log_run`] the command line uses, never a second implementation).
//!
//! Planning releases the GIL. While it runs, the planner's thread takes the GIL back every
//! 50 ms to let Python handle signals: a Ctrl-C sets the planner's cancel flag, the run returns
//! what it found, and `KeyboardInterrupt` is raised with that result as its `result` attribute.
//! Every array handed to Python is a fresh numpy array (copied out of the tree or trajectory).

mod convert;
mod errors;
mod objects;
mod run;

use pyo3::prelude::*;

/// The native module.
#[pymodule]
fn _tread(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_class::<objects::PyRobot>()?;
    m.add_class::<objects::PyWorld>()?;
    m.add_class::<objects::PyField>()?;
    m.add_class::<objects::PyPlan>()?;
    m.add_class::<objects::PyPropagation>()?;
    m.add_class::<run::PyResult_>()?;
    m.add_class::<run::PyTree>()?;
    m.add_function(wrap_pyfunction!(run::plan, m)?)?;
    m.add_function(wrap_pyfunction!(run::planners, m)?)?;
    m.add_function(wrap_pyfunction!(run::record, m)?)?;
    m.add_function(wrap_pyfunction!(run::check_dynobench, m)?)?;
    m.add_function(wrap_pyfunction!(objects::propagate, m)?)?;
    m.add("__version__", env!("CARGO_PKG_VERSION"))?;
    Ok(())
}
