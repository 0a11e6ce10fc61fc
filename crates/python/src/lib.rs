//! The native module `fqi_cmac._core` of the Python package `fqi_cmac`.
//!
//! Every binding of one Rust crate lives in one module here, and calls only that crate's
//! high-level public API (plants' `step` and the mountain car's batched step, `fqi_tiles::Layout`
//! encoders, `fqi_cmac::Learner` and `QFunction` with their default settings,
//! `fqi::fitted_q_iteration`), so that an API change upstream touches few lines:
//!
//! - `plants`: the generative models `CarOnHill` and `Acrobot`;
//! - `tiles`: `TileCoder` over `fqi_tiles::Layout`;
//! - `learners`: `Learner` (the four CMAC learners) and `QFunction`;
//! - `transitions`: `TransitionSet` and the `.fqt` file;
//! - `run`: fitted Q iteration from a configuration, and offline on a transition set;
//! - `bench`: the in-process Rust timings that the benchmark script compares against.
//!
//! The Python layer (`python/fqi_cmac/`) converts array-likes to contiguous numpy arrays of the
//! right dtype; this module checks shapes, ranges and finiteness and names the argument in the
//! error. Long calls release the GIL; fitted Q iteration polls for Ctrl-C (`guard`). Rust
//! errors become `ValueError` (or `OSError` for I/O) with the Rust message, and a panic becomes a
//! `RuntimeError` instead of crossing into Python.

mod bench;
mod guard;
mod learners;
mod plants;
mod run;
mod tiles;
mod transitions;

use pyo3::prelude::*;

/// The module: one registration call per Rust area.
#[pymodule]
fn _core(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add("__version__", env!("CARGO_PKG_VERSION"))?;
    plants::register(m)?;
    tiles::register(m)?;
    learners::register(m)?;
    transitions::register(m)?;
    run::register(m)?;
    bench::register(m)?;
    Ok(())
}
