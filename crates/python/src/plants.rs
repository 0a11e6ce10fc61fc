//! The plants of `fqi-plants` as generative models on numpy arrays: `CarOnHill` (the paper's
//! mountain car, batched through `MountainCar::step_batch`) and `Acrobot` (one `Plant::step` per
//! state). Statuses are the codes of `fqi_transitions::Status`: 0 continuing, 1 goal, 2 failure.

use fqi_plants::{Acrobot as RustAcrobot, MountainCar, Plant, Status, Step};
use nalgebra::SVector;
use numpy::{
    IntoPyArray, PyArray1, PyArray2, PyArrayMethods, PyReadonlyArray1, PyReadonlyArray2,
    PyUntypedArrayMethods,
};
use pyo3::prelude::*;

use crate::guard::{check_actions, check_cols, check_finite, no_panic, value_error};

pub(crate) fn register(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_class::<CarOnHill>()?;
    m.add_class::<Acrobot>()?;
    Ok(())
}

/// The status code of a step (the `.fqt` file's codes).
fn code(status: Status) -> i8 {
    match status {
        Status::Continuing => 0,
        Status::Goal => 1,
        Status::Failure => 2,
    }
}

/// The arrays of a batch of steps.
type Stepped<'py> = (
    Bound<'py, PyArray2<f64>>,
    Bound<'py, PyArray1<f64>>,
    Bound<'py, PyArray1<i8>>,
);

/// Checks a batch and returns its states as fixed-size vectors and its actions as indices.
fn batch<const D: usize>(
    states: &PyReadonlyArray2<'_, f64>,
    actions: &PyReadonlyArray1<'_, i64>,
    n_actions: usize,
) -> PyResult<(Vec<SVector<f64, D>>, Vec<usize>)> {
    let n = check_cols("states", states.shape(), D)?;
    let flat = states.as_slice().map_err(value_error)?;
    check_finite("states", flat, D)?;
    let actions = check_actions(
        "actions",
        actions.as_slice().map_err(value_error)?,
        n,
        n_actions,
    )?;
    let states = flat
        .chunks_exact(D)
        .map(SVector::<f64, D>::from_column_slice)
        .collect();
    Ok((states, actions))
}

/// The numpy arrays of a batch of steps, filled in one pass.
fn arrays<'py, const D: usize>(py: Python<'py>, steps: &[Step<D>]) -> PyResult<Stepped<'py>> {
    let mut next = Vec::with_capacity(steps.len() * D);
    let mut rewards = Vec::with_capacity(steps.len());
    let mut statuses = Vec::with_capacity(steps.len());
    for s in steps {
        next.extend_from_slice(s.next_state.as_slice());
        rewards.push(s.reward);
        statuses.push(code(s.status));
    }
    Ok((
        next.into_pyarray(py).reshape([steps.len(), D])?,
        rewards.into_pyarray(py),
        statuses.into_pyarray(py),
    ))
}

/// One step from a single state given as a sequence (the environments' fast path).
fn step_one<const D: usize, P: Plant<D>>(
    plant: &P,
    state: [f64; D],
    action: i64,
) -> PyResult<([f64; D], f64, i8)> {
    check_finite("state", &state, 1)?;
    let a = check_actions("action", &[action], 1, plant.n_actions())?[0];
    let step = plant.step(&SVector::<f64, D>::from(state), a);
    Ok((step.next_state.into(), step.reward, code(step.status)))
}

/// The tile-coding box of a plant as (lo, hi, wraps) per dimension.
fn state_box<const D: usize, P: Plant<D>>(plant: &P) -> Vec<(f64, f64, bool)> {
    plant
        .state_box()
        .iter()
        .map(|b| (b.lo, b.hi, b.wraps))
        .collect()
}

/// The methods both plants share.
macro_rules! plant_methods {
    ($ty:ident, $d:literal, $paper:expr) => {
        #[pymethods]
        impl $ty {
            /// The plant with the paper's parameters.
            #[new]
            fn new() -> Self {
                $ty { plant: $paper }
            }

            /// The plant's name in transition files (`mountain-car`, `acrobot`).
            #[getter]
            fn name(&self) -> &'static str {
                self.plant.name()
            }

            /// The names of the state's components.
            #[getter]
            fn state_names(&self) -> Vec<&'static str> {
                self.plant.state_names().to_vec()
            }

            /// The physical value of each action (force or torque).
            #[getter]
            fn action_values(&self) -> Vec<f64> {
                self.plant.action_values().to_vec()
            }

            /// The number of actions.
            #[getter]
            fn n_actions(&self) -> usize {
                self.plant.n_actions()
            }

            /// The tile-coding box: (lo, hi, wraps) per dimension.
            #[getter]
            fn state_box(&self) -> Vec<(f64, f64, bool)> {
                state_box(&self.plant)
            }

            /// Whether `state` is a goal state.
            fn is_goal(&self, state: [f64; $d]) -> PyResult<bool> {
                check_finite("state", &state, 1)?;
                Ok(self.plant.is_goal(&SVector::<f64, $d>::from(state)))
            }

            /// One step: (next state, reward, status code).
            fn step_one(&self, state: [f64; $d], action: i64) -> PyResult<([f64; $d], f64, i8)> {
                step_one(&self.plant, state, action)
            }

            /// A batch of steps: states (n, d) float64, actions (n,) int64; returns next states
            /// (n, d), rewards (n,) and status codes (n,) int8.
            fn step<'py>(
                &self,
                py: Python<'py>,
                states: PyReadonlyArray2<'py, f64>,
                actions: PyReadonlyArray1<'py, i64>,
            ) -> PyResult<Stepped<'py>> {
                let (states, actions) = batch::<$d>(&states, &actions, self.plant.n_actions())?;
                let steps = py.detach(|| no_panic(|| Ok(self.step_batch(&states, &actions))))?;
                arrays(py, &steps)
            }
        }
    };
}

/// The car on the hill (model.md §1.3) with the paper's parameters.
#[pyclass(module = "fqi_cmac._core", frozen)]
pub(crate) struct CarOnHill {
    pub(crate) plant: MountainCar,
}

impl CarOnHill {
    pub(crate) fn step_batch(&self, states: &[SVector<f64, 2>], actions: &[usize]) -> Vec<Step<2>> {
        let mut out = vec![
            Step {
                next_state: SVector::zeros(),
                reward: 0.0,
                status: Status::Continuing,
            };
            states.len()
        ];
        self.plant.step_batch(states, actions, &mut out);
        out
    }
}

plant_methods!(CarOnHill, 2, MountainCar::paper());

/// The acrobot (model.md §1.4) with the paper's parameters.
#[pyclass(module = "fqi_cmac._core", frozen)]
pub(crate) struct Acrobot {
    plant: RustAcrobot,
}

impl Acrobot {
    fn step_batch(&self, states: &[SVector<f64, 4>], actions: &[usize]) -> Vec<Step<4>> {
        states
            .iter()
            .zip(actions)
            .map(|(s, &a)| self.plant.step(s, a))
            .collect()
    }
}

plant_methods!(Acrobot, 4, RustAcrobot::paper());
