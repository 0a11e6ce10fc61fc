//! Fitted Q iteration: `fqi::fitted_q_iteration` on an experiment configuration (a preset, or
//! the TOML or JSON of `fqi::ExperimentConfig`), and the paper's inference loop on a given
//! transition set (offline, pure batch) with a `Learner`.

use fqi::{EncodedTransitions, ExperimentConfig, RunOutcome as RustOutcome};
use pyo3::prelude::*;

use crate::guard::{fqi_error, interruptible, value_error};
use crate::learners::{Learner, QFunction};
use crate::tiles::TileCoder;
use crate::transitions::TransitionSet;

pub(crate) fn register(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_class::<RunOutcome>()?;
    m.add_function(wrap_pyfunction!(preset_names, m)?)?;
    m.add_function(wrap_pyfunction!(preset_toml, m)?)?;
    m.add_function(wrap_pyfunction!(fitted_q_iteration, m)?)?;
    m.add_function(wrap_pyfunction!(fitted_q_iteration_offline, m)?)?;
    Ok(())
}

/// The names of the paper's experiments.
#[pyfunction]
fn preset_names() -> Vec<&'static str> {
    fqi::PRESET_NAMES.to_vec()
}

/// A preset as the TOML that `cargo xtask preset NAME` prints.
#[pyfunction]
fn preset_toml(name: &str) -> PyResult<String> {
    ExperimentConfig::preset(name)
        .and_then(|e| e.to_toml())
        .map_err(fqi_error)
}

/// One run of an experiment: `text` is the configuration in `format` ("preset": a preset's
/// name; "toml"; "json"), `learner` the learner's name (`None`: the configuration's first).
#[pyfunction]
#[pyo3(signature = (text, format, run, learner=None))]
fn fitted_q_iteration(
    py: Python<'_>,
    text: &str,
    format: &str,
    run: i64,
    learner: Option<&str>,
) -> PyResult<RunOutcome> {
    let config = match format {
        "preset" => ExperimentConfig::preset(text).map_err(fqi_error)?,
        "toml" => ExperimentConfig::from_toml(text).map_err(fqi_error)?,
        "json" => serde_json::from_str(text)
            .map_err(|e| value_error(format!("invalid configuration: {e}")))?,
        other => {
            return Err(value_error(format!(
                "format should be preset, toml or json, but is {other}"
            )));
        }
    };
    let experiment = config.check().map_err(fqi_error)?;
    let runs = experiment.runs();
    let run = u32::try_from(run)
        .ok()
        .filter(|&r| r < runs)
        .ok_or_else(|| value_error(format!("run should be in [0, {runs}), but is {run}")))?;
    let configs = experiment.run_configs();
    let names: Vec<String> = configs.iter().map(|c| c.config().learner.name()).collect();
    let index = match learner {
        None => 0,
        Some(name) => names.iter().position(|n| n == name).ok_or_else(|| {
            value_error(format!(
                "learner should be one of the configuration's learners ({}), but is {name}",
                names.join(", ")
            ))
        })?,
    };
    let config = &configs[index];
    let id = experiment.id();
    let outcome = interruptible(py, |cancel| {
        fqi::fitted_q_iteration_cancellable(config, run, id, cancel).map_err(fqi_error)
    })?;
    Ok(RunOutcome { outcome })
}

/// The paper's inference loop on a fixed transition set: `n_iterations` times, targets
/// y = r (terminal) or r + γ max_a Q̂(s′, a), then `learner.fit`. Returns the Bellman residual of
/// each iteration, (1/|F|) Σ (Q̂_N(x) − Q̂_{N−1}(x))² (NaN from a divergence on, which stops).
#[pyfunction]
fn fitted_q_iteration_offline(
    py: Python<'_>,
    mut learner: PyRefMut<'_, Learner>,
    transitions: PyRef<'_, TransitionSet>,
    n_iterations: i64,
    discount: f64,
) -> PyResult<Vec<f64>> {
    let n_iterations = usize::try_from(n_iterations).map_err(|_| {
        value_error(format!(
            "n_iterations should be at least 0, but is {n_iterations}"
        ))
    })?;
    if !(0.0..1.0).contains(&discount) {
        return Err(value_error(format!(
            "discount should be in [0, 1), but is {discount}"
        )));
    }
    let data = EncodedTransitions::from_set(transitions.set.clone(), &learner.layout)
        .map_err(fqi_error)?;
    let learner = &mut learner.learner;
    drop(transitions);
    interruptible(py, |cancel| {
        let (features, next) = (data.features(), data.next_bases());
        let (rewards, terminal) = (data.rewards(), data.terminal());
        let n = data.len();
        let (mut y, mut before, mut after) = (vec![0.0; n], vec![0.0; n], vec![0.0; n]);
        let mut residuals = Vec::with_capacity(n_iterations);
        learner
            .q_function()
            .values(features, &mut before)
            .map_err(value_error)?;
        for _ in 0..n_iterations {
            if cancel() {
                break;
            }
            let q = learner.q_function();
            q.targets(next, rewards, terminal, discount, &mut y)
                .map_err(value_error)?;
            let finite = y.iter().all(|v| v.is_finite())
                && learner.fit(features, &y).map_err(value_error)?.finite;
            if !finite {
                residuals.push(f64::NAN);
                break;
            }
            learner
                .q_function()
                .values(features, &mut after)
                .map_err(value_error)?;
            let sum: f64 = after
                .iter()
                .zip(&before)
                .map(|(a, b)| (a - b) * (a - b))
                .sum();
            residuals.push(if n == 0 { 0.0 } else { sum / n as f64 });
            std::mem::swap(&mut before, &mut after);
        }
        Ok(residuals)
    })
}

/// The outcome of one run: the result record, the final Q-function with its layout, and F.
#[pyclass(module = "fqi_cmac._core", frozen)]
pub(crate) struct RunOutcome {
    outcome: RustOutcome,
}

#[pymethods]
impl RunOutcome {
    /// The bytes of the command line's `run-<k>.json` (pretty JSON and a final newline).
    fn to_json(&self) -> PyResult<String> {
        let mut text = serde_json::to_string_pretty(&self.outcome.result).map_err(value_error)?;
        text.push('\n');
        Ok(text)
    }

    /// The final Q-function.
    #[getter]
    fn q_function(&self) -> QFunction {
        QFunction {
            q: self.outcome.q_function.clone(),
            layout: self.outcome.layout.clone(),
        }
    }

    /// The run's tile coder.
    #[getter]
    fn tile_coder(&self) -> TileCoder {
        TileCoder {
            layout: self.outcome.layout.clone(),
        }
    }

    /// The transitions F collected by the run.
    #[getter]
    fn transitions(&self) -> TransitionSet {
        TransitionSet {
            set: self.outcome.transitions.transition_set().clone(),
        }
    }
}
