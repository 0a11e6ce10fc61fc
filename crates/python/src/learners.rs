//! `fqi_cmac::Learner` (CMAC, A-CMAC, AE-CMAC, exact-mean) and `fqi_cmac::QFunction` on states:
//! each call encodes the states with the learner's `fqi_tiles::Layout`, then runs the learner's
//! batched passes with their default settings.

use fqi_cmac::{FeatureMatrix, LearnerParams, QFunction as RustQFunction};
use fqi_tiles::Layout;
use numpy::{IntoPyArray, PyArray1, PyArray2, PyArrayMethods, PyReadonlyArray1, PyReadonlyArray2};
use pyo3::prelude::*;

use crate::guard::{check_finite, no_panic, on_worker, value_error};
use crate::tiles::{self, TileCoder};

pub(crate) fn register(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_class::<Learner>()?;
    m.add_class::<QFunction>()?;
    Ok(())
}

/// Q̂(s, a) for every state and action: (n, n_actions) row-major.
pub(crate) fn predict(layout: &Layout, q: &RustQFunction, states: &[f64]) -> PyResult<Vec<f64>> {
    let bases = layout.encode_base_batch(states);
    let (m, k) = (layout.n_grids(), layout.n_actions());
    let mut out = vec![0.0; bases.len() / m * k];
    for (row, values) in bases.chunks_exact(m).zip(out.chunks_exact_mut(k)) {
        q.action_values(row, values);
    }
    Ok(out)
}

/// The greedy action of every state (ties to the lowest index).
pub(crate) fn greedy(layout: &Layout, q: &RustQFunction, states: &[f64]) -> PyResult<Vec<i64>> {
    let bases = FeatureMatrix::from_vec(layout.encode_base_batch(states), layout.n_grids())
        .map_err(value_error)?;
    let mut out = vec![0u32; bases.n_rows()];
    q.greedy_actions(&bases, &mut out).map_err(value_error)?;
    Ok(out.into_iter().map(i64::from).collect())
}

/// `predict` as an (n, n_actions) array.
fn predict_array<'py>(
    py: Python<'py>,
    layout: &Layout,
    q: &RustQFunction,
    states: &PyReadonlyArray2<'py, f64>,
) -> PyResult<Bound<'py, PyArray2<f64>>> {
    let flat = tiles::states(layout, states)?;
    let n = flat.len() / layout.dim();
    let values = py.detach(|| no_panic(|| predict(layout, q, flat)))?;
    values.into_pyarray(py).reshape([n, layout.n_actions()])
}

/// `greedy` as an (n,) array.
fn greedy_array<'py>(
    py: Python<'py>,
    layout: &Layout,
    q: &RustQFunction,
    states: &PyReadonlyArray2<'py, f64>,
) -> PyResult<Bound<'py, PyArray1<i64>>> {
    let flat = tiles::states(layout, states)?;
    let actions = py.detach(|| no_panic(|| greedy(layout, q, flat)))?;
    Ok(actions.into_pyarray(py))
}

/// Presented patterns (rows × duplicates) from which a fit runs on a worker thread, so that
/// Ctrl-C interrupts it: about 0.03 s of fitting and more.
const LONG_FIT_PATTERNS: u64 = 1 << 20;

/// One of the four CMAC learners over a tile coder's features.
#[pyclass(module = "fqi_cmac._core")]
pub(crate) struct Learner {
    pub(crate) learner: fqi_cmac::Learner,
    pub(crate) layout: Layout,
}

#[pymethods]
impl Learner {
    /// A learner from the JSON of `fqi_cmac::LearnerParams`, with all weights 0.
    #[new]
    fn new(tile_coder: &TileCoder, params_json: &str) -> PyResult<Self> {
        let params: LearnerParams = serde_json::from_str(params_json)
            .map_err(|e| value_error(format!("invalid learner parameters: {e}")))?;
        let params = params.check().map_err(value_error)?;
        let layout = tile_coder.layout.clone();
        let learner = fqi_cmac::Learner::for_layout(&params, &layout).map_err(value_error)?;
        Ok(Learner { learner, layout })
    }

    /// The parameters as the JSON of `fqi_cmac::LearnerParams`.
    fn params_json(&self) -> PyResult<String> {
        serde_json::to_string(self.learner.params().params()).map_err(value_error)
    }

    /// The tile coder.
    #[getter]
    fn tile_coder(&self) -> TileCoder {
        TileCoder {
            layout: self.layout.clone(),
        }
    }

    /// Fits Q̂ to the patterns ((state, action), target), each presented `n_duplicates` times;
    /// returns (patterns presented, learning rate used, whether every weight is finite).
    fn fit(
        &mut self,
        py: Python<'_>,
        states: PyReadonlyArray2<'_, f64>,
        actions: PyReadonlyArray1<'_, i64>,
        targets: PyReadonlyArray1<'_, f64>,
    ) -> PyResult<(u64, Option<f64>, bool)> {
        let features = tiles::encode(&self.layout, &states, &actions)?;
        let targets = targets.as_slice().map_err(value_error)?;
        let n = features.len() / self.layout.n_grids();
        if targets.len() != n {
            return Err(value_error(format!(
                "targets should have one entry per state ({n}), but has {}",
                targets.len()
            )));
        }
        check_finite("targets", targets, 1)?;
        let m = self.layout.n_grids();
        let inputs = FeatureMatrix::from_vec(features, m).map_err(value_error)?;
        let presented = n as u64 * u64::from(self.learner.params().n_duplicates);
        if presented < LONG_FIT_PATTERNS {
            let learner = &mut self.learner;
            return py.detach(|| {
                no_panic(|| {
                    let report = learner.fit(&inputs, targets).map_err(value_error)?;
                    Ok((report.n_patterns, report.alpha, report.finite))
                })
            });
        }
        // A long fit runs on a copy on a worker thread, so that Ctrl-C ends the call at once
        // and leaves this learner as it was; the copy replaces it when the fit is done.
        let mut learner = self.learner.clone();
        let targets = targets.to_vec();
        let (learner, report) = on_worker(py, move || {
            let report = learner.fit(&inputs, &targets).map_err(value_error)?;
            Ok((learner, report))
        })?;
        self.learner = learner;
        Ok((report.n_patterns, report.alpha, report.finite))
    }

    /// Q̂(s, a) for every state and action: (n, n_actions).
    fn predict<'py>(
        &self,
        py: Python<'py>,
        states: PyReadonlyArray2<'py, f64>,
    ) -> PyResult<Bound<'py, PyArray2<f64>>> {
        predict_array(py, &self.layout, self.learner.q_function(), &states)
    }

    /// The greedy action of every state (ties to the lowest index): (n,) int64.
    fn greedy<'py>(
        &self,
        py: Python<'py>,
        states: PyReadonlyArray2<'py, f64>,
    ) -> PyResult<Bound<'py, PyArray1<i64>>> {
        greedy_array(py, &self.layout, self.learner.q_function(), &states)
    }

    /// A copy of the weights.
    #[getter]
    fn weights<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        self.learner
            .q_function()
            .weights()
            .to_vec()
            .into_pyarray(py)
    }

    /// Zero weights and a fresh "never updated" state.
    fn reset(&mut self) {
        self.learner.reset();
    }

    /// A snapshot of the current Q-function.
    fn q_function(&self) -> QFunction {
        QFunction {
            q: self.learner.q_function().clone(),
            layout: self.layout.clone(),
        }
    }
}

/// A Q-function with its layout: the result of a learner or of a run.
#[pyclass(module = "fqi_cmac._core", frozen)]
pub(crate) struct QFunction {
    pub(crate) q: RustQFunction,
    pub(crate) layout: Layout,
}

#[pymethods]
impl QFunction {
    /// Q̂(s, a) for every state and action: (n, n_actions).
    fn predict<'py>(
        &self,
        py: Python<'py>,
        states: PyReadonlyArray2<'py, f64>,
    ) -> PyResult<Bound<'py, PyArray2<f64>>> {
        predict_array(py, &self.layout, &self.q, &states)
    }

    /// The greedy action of every state (ties to the lowest index): (n,) int64.
    fn greedy<'py>(
        &self,
        py: Python<'py>,
        states: PyReadonlyArray2<'py, f64>,
    ) -> PyResult<Bound<'py, PyArray1<i64>>> {
        greedy_array(py, &self.layout, &self.q, &states)
    }

    /// The greedy action of one state (ties to the lowest index).
    fn greedy_one(&self, state: Vec<f64>) -> PyResult<usize> {
        if state.len() != self.layout.dim() {
            return Err(value_error(format!(
                "state should have {} values, but has {}",
                self.layout.dim(),
                state.len()
            )));
        }
        check_finite("state", &state, 1)?;
        let mut bases = vec![0u32; self.layout.n_grids()];
        self.layout.encode_base(&state, &mut bases);
        Ok(self.q.greedy_action(&bases))
    }

    /// A copy of the weights.
    #[getter]
    fn weights<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        self.q.weights().to_vec().into_pyarray(py)
    }

    /// The tile coder.
    #[getter]
    fn tile_coder(&self) -> TileCoder {
        TileCoder {
            layout: self.layout.clone(),
        }
    }
}
