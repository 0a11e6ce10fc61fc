//! `fqi_transitions::TransitionSet` to and from numpy columns, and the `.fqt` file.

use std::collections::BTreeMap;

use fqi_transitions::{EpisodeEnd, Status, TransitionSet as RustSet};
use numpy::{
    IntoPyArray, PyArray1, PyArray2, PyArrayMethods, PyReadonlyArray1, PyReadonlyArray2,
    PyUntypedArrayMethods,
};
use pyo3::prelude::*;

use crate::guard::{check_actions, check_cols, transitions_error, value_error};

pub(crate) fn register(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_class::<TransitionSet>()
}

/// The numpy columns of a set: states, actions, rewards, next states, statuses, truncated.
type Columns<'py> = (
    Bound<'py, PyArray2<f64>>,
    Bound<'py, PyArray1<i64>>,
    Bound<'py, PyArray1<f64>>,
    Bound<'py, PyArray2<f64>>,
    Bound<'py, PyArray1<i8>>,
    Bound<'py, PyArray1<bool>>,
);

/// A transition set: transitions (s, u, r, s′, status) in episodes, in collection order.
#[pyclass(module = "fqi_cmac._core", frozen)]
pub(crate) struct TransitionSet {
    pub(crate) set: RustSet,
}

#[pymethods]
impl TransitionSet {
    /// A set from columns. `truncated[i]` ends an episode after transition i without a terminal
    /// status (a time limit); a goal or failure status (codes 1, 2) ends one anyway. An episode
    /// still open after the last transition stays open.
    #[staticmethod]
    #[allow(clippy::too_many_arguments)]
    fn from_columns(
        n_actions: usize,
        states: PyReadonlyArray2<'_, f64>,
        actions: PyReadonlyArray1<'_, i64>,
        rewards: PyReadonlyArray1<'_, f64>,
        next_states: PyReadonlyArray2<'_, f64>,
        statuses: PyReadonlyArray1<'_, i64>,
        truncated: PyReadonlyArray1<'_, bool>,
        plant: &str,
        metadata: BTreeMap<String, String>,
    ) -> PyResult<Self> {
        let shape = states.shape();
        if shape.len() != 2 {
            return Err(value_error(format!(
                "states should be a 2-d array, but has {} dimensions",
                shape.len()
            )));
        }
        let (n, d) = (shape[0], shape[1]);
        let mut set = RustSet::new(d, n_actions).map_err(transitions_error)?;
        check_cols("next_states", next_states.shape(), d)?;
        let actions = check_actions(
            "actions",
            actions.as_slice().map_err(value_error)?,
            n,
            n_actions,
        )?;
        let columns = [
            ("rewards", rewards.shape()[0]),
            ("next_states", next_states.shape()[0]),
            ("statuses", statuses.shape()[0]),
            ("truncated", truncated.shape()[0]),
        ];
        for (name, len) in columns {
            if len != n {
                return Err(value_error(format!(
                    "{name} should have one entry per transition ({n}), but has {len}"
                )));
            }
        }
        let (s, ns) = (
            states.as_slice().map_err(value_error)?,
            next_states.as_slice().map_err(value_error)?,
        );
        let (r, st, tr) = (
            rewards.as_slice().map_err(value_error)?,
            statuses.as_slice().map_err(value_error)?,
            truncated.as_slice().map_err(value_error)?,
        );
        for i in 0..n {
            let status = match st[i] {
                0 => Status::Continuing,
                1 => Status::Goal,
                2 => Status::Failure,
                c => {
                    return Err(value_error(format!(
                        "statuses[{i}] should be 0 (continuing), 1 (goal) or 2 (failure), but is {c}"
                    )));
                }
            };
            set.push(
                &s[i * d..(i + 1) * d],
                actions[i] as u32,
                r[i],
                &ns[i * d..(i + 1) * d],
                status,
            )
            .map_err(transitions_error)?;
            if tr[i] {
                if status.is_terminal() {
                    return Err(value_error(format!(
                        "truncated[{i}] should be false: transition {i} is terminal (status {})",
                        st[i]
                    )));
                }
                set.end_episode().map_err(transitions_error)?;
            }
        }
        if !plant.is_empty() {
            set.set_plant(plant, BTreeMap::new())
                .map_err(transitions_error)?;
        }
        set.metadata_mut().extend(metadata);
        Ok(TransitionSet { set })
    }

    /// The columns (states, actions, rewards, next states, statuses, truncated).
    fn columns<'py>(&self, py: Python<'py>) -> PyResult<Columns<'py>> {
        let (n, d) = (self.set.len(), self.set.state_dim());
        let mut truncated = vec![false; n];
        for e in self.set.episodes() {
            if e.end == EpisodeEnd::Truncated {
                truncated[e.start + e.len - 1] = true;
            }
        }
        let actions: Vec<i64> = self.set.actions().iter().map(|&a| i64::from(a)).collect();
        let statuses: Vec<i8> = self.set.statuses().iter().map(|&s| s as i8).collect();
        Ok((
            self.set
                .states()
                .to_vec()
                .into_pyarray(py)
                .reshape([n, d])?,
            actions.into_pyarray(py),
            self.set.rewards().to_vec().into_pyarray(py),
            self.set
                .next_states()
                .to_vec()
                .into_pyarray(py)
                .reshape([n, d])?,
            statuses.into_pyarray(py),
            truncated.into_pyarray(py),
        ))
    }

    /// Reads a `.fqt` file (validated; a damaged file raises `ValueError`, an unreadable one
    /// `OSError`).
    #[staticmethod]
    fn load(py: Python<'_>, path: std::path::PathBuf) -> PyResult<Self> {
        let set = py
            .detach(|| RustSet::load(&path))
            .map_err(transitions_error)?;
        Ok(TransitionSet { set })
    }

    /// Writes the set to a `.fqt` file, atomically.
    fn save(&self, py: Python<'_>, path: std::path::PathBuf) -> PyResult<()> {
        py.detach(|| self.set.save(&path))
            .map_err(transitions_error)
    }

    /// The set as CSV text, the column row first (model.md §2.2).
    fn to_csv(&self) -> PyResult<String> {
        self.set.to_csv_string().map_err(transitions_error)
    }

    /// The text of the CSV's sidecar file: plant, parameters, number of actions, metadata.
    fn to_csv_meta(&self) -> String {
        self.set.csv_meta_string()
    }

    /// A set from CSV text and, if given, the text of its sidecar.
    #[staticmethod]
    #[pyo3(signature = (text, meta = None))]
    fn from_csv(text: &str, meta: Option<&str>) -> PyResult<Self> {
        let set = match meta {
            Some(meta) => RustSet::parse_csv_with_meta(text, meta),
            None => RustSet::parse_csv(text),
        }
        .map_err(transitions_error)?;
        Ok(TransitionSet { set })
    }

    fn __len__(&self) -> usize {
        self.set.len()
    }

    /// The state dimension.
    #[getter]
    fn state_dim(&self) -> usize {
        self.set.state_dim()
    }

    /// The number of actions.
    #[getter]
    fn n_actions(&self) -> usize {
        self.set.n_actions()
    }

    /// The number of episodes.
    #[getter]
    fn n_episodes(&self) -> usize {
        self.set.episodes().len()
    }

    /// The plant's name, or "".
    #[getter]
    fn plant(&self) -> String {
        self.set.plant().to_owned()
    }

    /// The free-form metadata.
    #[getter]
    fn metadata(&self) -> BTreeMap<String, String> {
        self.set.metadata().clone()
    }

    fn __eq__(&self, other: &TransitionSet) -> bool {
        self.set == other.set
    }
}
