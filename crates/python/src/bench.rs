//! Timings taken inside Rust, for the benchmark script (`bench/bench.py`) to compare the Python
//! calls with: the same work without the Python boundary. Not part of the package's API.

use std::time::Instant;

use fqi_cmac::FeatureMatrix;
use nalgebra::SVector;
use numpy::{PyReadonlyArray1, PyReadonlyArray2, PyUntypedArrayMethods};
use pyo3::prelude::*;

use crate::guard::{check_actions, check_cols, check_finite, value_error};
use crate::learners::Learner;
use crate::plants::CarOnHill;
use crate::tiles;

pub(crate) fn register(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_function(wrap_pyfunction!(rust_step_batch_seconds, m)?)?;
    m.add_function(wrap_pyfunction!(rust_fit_seconds, m)?)?;
    Ok(())
}

/// The seconds of `repeats` batched car-on-the-hill steps of `states` under `actions`, stepped
/// from Rust vectors prepared beforehand.
#[pyfunction]
#[pyo3(name = "_rust_step_batch_seconds")]
fn rust_step_batch_seconds(
    py: Python<'_>,
    plant: &CarOnHill,
    states: PyReadonlyArray2<'_, f64>,
    actions: PyReadonlyArray1<'_, i64>,
    repeats: usize,
) -> PyResult<f64> {
    let n = check_cols("states", states.shape(), 2)?;
    let flat = states.as_slice().map_err(value_error)?;
    check_finite("states", flat, 2)?;
    let actions = check_actions("actions", actions.as_slice().map_err(value_error)?, n, 2)?;
    let states: Vec<SVector<f64, 2>> = flat
        .chunks_exact(2)
        .map(SVector::<f64, 2>::from_column_slice)
        .collect();
    Ok(py.detach(|| {
        let started = Instant::now();
        for _ in 0..repeats {
            std::hint::black_box(plant.step_batch(std::hint::black_box(&states), &actions));
        }
        started.elapsed().as_secs_f64()
    }))
}

/// The seconds of one `learner.fit(states, actions, targets)` done in Rust: the encoding of the
/// patterns and the fit, the work of the Python method without its boundary.
#[pyfunction]
#[pyo3(name = "_rust_fit_seconds")]
fn rust_fit_seconds(
    py: Python<'_>,
    mut learner: PyRefMut<'_, Learner>,
    states: PyReadonlyArray2<'_, f64>,
    actions: PyReadonlyArray1<'_, i64>,
    targets: PyReadonlyArray1<'_, f64>,
) -> PyResult<f64> {
    let flat = tiles::states(&learner.layout, &states)?.to_vec();
    let n = flat.len() / learner.layout.dim();
    let actions: Vec<u32> = check_actions(
        "actions",
        actions.as_slice().map_err(value_error)?,
        n,
        learner.layout.n_actions(),
    )?
    .into_iter()
    .map(|a| a as u32)
    .collect();
    let targets = targets.as_slice().map_err(value_error)?.to_vec();
    let Learner { learner, layout } = &mut *learner;
    py.detach(|| {
        let started = Instant::now();
        let features = layout.encode_batch(&flat, &actions);
        let inputs = FeatureMatrix::from_vec(features, layout.n_grids()).map_err(value_error)?;
        learner.fit(&inputs, &targets).map_err(value_error)?;
        Ok(started.elapsed().as_secs_f64())
    })
}
