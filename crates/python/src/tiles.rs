//! `fqi_tiles::Layout` as the Python `TileCoder`: built from the serde form of `LayoutParams`
//! (the Python layer writes it as JSON), validated by `LayoutParams::check`.

use fqi_tiles::{Layout, LayoutParams};
use numpy::{
    IntoPyArray, PyArray2, PyArrayMethods, PyReadonlyArray1, PyReadonlyArray2,
    PyUntypedArrayMethods,
};
use pyo3::prelude::*;

use crate::guard::{check_actions, check_cols, check_finite, no_panic, value_error};

pub(crate) fn register(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_class::<TileCoder>()
}

/// A validated tile-coding layout.
#[pyclass(module = "fqi_cmac._core", frozen)]
pub(crate) struct TileCoder {
    pub(crate) layout: Layout,
}

/// Checks `states` against the layout and returns them flat.
pub(crate) fn states<'a>(
    layout: &Layout,
    states: &'a PyReadonlyArray2<'_, f64>,
) -> PyResult<&'a [f64]> {
    check_cols("states", states.shape(), layout.dim())?;
    let flat = states.as_slice().map_err(value_error)?;
    check_finite("states", flat, layout.dim())?;
    Ok(flat)
}

/// The active features of `(state, action)` rows, checked, as `u32` indices (n × n_grids).
pub(crate) fn encode(
    layout: &Layout,
    states_arr: &PyReadonlyArray2<'_, f64>,
    actions: &PyReadonlyArray1<'_, i64>,
) -> PyResult<Vec<u32>> {
    let flat = states(layout, states_arr)?;
    let n = flat.len() / layout.dim();
    let actions: Vec<u32> = check_actions(
        "actions",
        actions.as_slice().map_err(value_error)?,
        n,
        layout.n_actions(),
    )?
    .into_iter()
    .map(|a| a as u32)
    .collect();
    no_panic(|| Ok(layout.encode_batch(flat, &actions)))
}

#[pymethods]
impl TileCoder {
    /// A layout from the JSON of `fqi_tiles::LayoutParams`.
    #[new]
    fn new(params_json: &str) -> PyResult<Self> {
        let params: LayoutParams = serde_json::from_str(params_json)
            .map_err(|e| value_error(format!("invalid tile coder parameters: {e}")))?;
        let layout = params.check().map_err(value_error)?;
        Ok(TileCoder { layout })
    }

    /// The parameters as the JSON of `fqi_tiles::LayoutParams`.
    fn params_json(&self) -> PyResult<String> {
        serde_json::to_string(self.layout.params()).map_err(value_error)
    }

    /// The number of features (the size of a weight vector).
    #[getter]
    fn n_features(&self) -> usize {
        self.layout.n_features()
    }

    /// The number of grids m: features active per input.
    #[getter]
    fn n_grids(&self) -> usize {
        self.layout.n_grids()
    }

    /// The number of discrete actions.
    #[getter]
    fn n_actions(&self) -> usize {
        self.layout.n_actions()
    }

    /// The state dimension.
    #[getter]
    fn dim(&self) -> usize {
        self.layout.dim()
    }

    /// The active features of each (state, action) row: (n, n_grids) int64.
    fn encode<'py>(
        &self,
        py: Python<'py>,
        states: PyReadonlyArray2<'py, f64>,
        actions: PyReadonlyArray1<'py, i64>,
    ) -> PyResult<Bound<'py, PyArray2<i64>>> {
        let n = check_cols("states", states.shape(), self.layout.dim())?;
        let features = encode(&self.layout, &states, &actions)?;
        let wide: Vec<i64> = features.into_iter().map(i64::from).collect();
        wide.into_pyarray(py).reshape([n, self.layout.n_grids()])
    }

    /// The base features (those of action 0) of each state: (n, n_grids) int64; action a's
    /// features are base + a.
    fn encode_base<'py>(
        &self,
        py: Python<'py>,
        states: PyReadonlyArray2<'py, f64>,
    ) -> PyResult<Bound<'py, PyArray2<i64>>> {
        let flat = self::states(&self.layout, &states)?;
        let n = flat.len() / self.layout.dim();
        let bases = no_panic(|| Ok(self.layout.encode_base_batch(flat)))?;
        let wide: Vec<i64> = bases.into_iter().map(i64::from).collect();
        wide.into_pyarray(py).reshape([n, self.layout.n_grids()])
    }
}
