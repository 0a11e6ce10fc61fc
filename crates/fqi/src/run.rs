//! The loop of the paper's Fig. 1 (model.md §5): fitted Q iteration with ε-greedy exploration,
//! generic over the [`Approximator`].
//!
//! Per round: explore with the current Q̂_N (F grows), then the inference loop: N ← N + 1, the
//! targets of Q̂_{N−1}, the fit of Q̂_N (after a reset with `weight_reset`), the Bellman residual
//! BR_N and, at the evaluation points, the evaluation of Q̂_N's greedy policy. A non-finite target
//! or parameter ends the run as diverged (model.md §5.5). Q̂_N's values on F (for BR_N) and the
//! targets of iteration N + 1 come from the same parameters, so `Inference` asks for them
//! together (one fused pass for the CMACs with large weights).

use std::collections::BTreeMap;
use std::path::Path;
use std::time::Instant;

use fqi_cmac::QFunction;
use fqi_plants::{Acrobot, MountainCar, Plant};
use fqi_tiles::Layout;
use fqi_transitions::TransitionSet;
use nalgebra::SVector;
use rayon::prelude::*;

use crate::approximator::{Approximator, bellman_residual};
use crate::check::{Experiment, ValidRunConfig, check_plant_fits};
use crate::cmac::{Cmac, EncodedTransitions};
use crate::config::PlantConfig;
use crate::error::FqiError;
use crate::evaluate::{
    REPLAY_BUDGET_BYTES, Replay, TestSteps, evaluate, evaluate_scored, evaluation_starts,
    records_after_divergence,
};
use crate::explore::explore_episode;
use crate::result::{IterationRecord, RunResult};
use crate::score::grid_states;
use crate::seeds;
use crate::transitions::Transitions;
use crate::trees::TreeEnsembles;

/// One run to compute, with how many bytes of test steps to replay and a cancellation check.
struct Job<'a> {
    config: &'a ValidRunConfig,
    run: u32,
    experiment: &'a str,
    replay_budget: usize,
    cancel: &'a dyn Fn() -> bool,
    started: Instant,
}

impl<'a> Job<'a> {
    /// Run `run` of `config`, with the whole replay budget.
    fn new(
        config: &'a ValidRunConfig,
        run: u32,
        experiment: &'a str,
        cancel: &'a dyn Fn() -> bool,
    ) -> Self {
        Job {
            config,
            run,
            experiment,
            replay_budget: REPLAY_BUDGET_BYTES,
            cancel,
            started: Instant::now(),
        }
    }

    fn check_cancel(&self) -> Result<(), FqiError> {
        if (self.cancel)() {
            return Err(FqiError::Cancelled);
        }
        Ok(())
    }
}

/// The inference loop's readings of Q̂ on F, kept from one fit to the next: the targets of the
/// coming iteration N (from Q̂_{N−1}) and Q̂_{N−1}'s values on F (the residual's reference).
#[derive(Default)]
struct Inference {
    discount: f64,
    targets: Vec<f64>,
    previous: Vec<f64>,
    current: Vec<f64>,
}

impl Inference {
    /// After a round's exploration: Q̂_{N−1} on the grown F, and the targets of the round's first
    /// iteration.
    fn start_round<A: Approximator>(
        &mut self,
        q: &A,
        data: &Transitions<A::Encoding>,
    ) -> Result<(), FqiError> {
        let n = data.len();
        for v in [&mut self.targets, &mut self.previous, &mut self.current] {
            v.resize(n, 0.0);
        }
        q.targets_and_values(data, self.discount, &mut self.targets, &mut self.previous)
    }

    /// After the fit of Q̂_N: its values on F and BR_N = (1/|F|) Σ_l (Q̂_N(x^l) − Q̂_{N−1}(x^l))²
    /// (0 for an empty F); if `next` (another iteration of the round follows), also the targets
    /// of iteration N + 1, from the same parameters.
    fn after_fit<A: Approximator>(
        &mut self,
        q: &A,
        data: &Transitions<A::Encoding>,
        next: bool,
    ) -> Result<f64, FqiError> {
        if next {
            q.targets_and_values(data, self.discount, &mut self.targets, &mut self.current)?;
        } else {
            q.values(data, &mut self.current)?;
        }
        let residual = bellman_residual(&self.current, &self.previous);
        std::mem::swap(&mut self.previous, &mut self.current);
        Ok(residual)
    }
}

/// The paper's Fig. 1 on one plant and approximator: `data` holds F's initial contents (empty,
/// or a transition file's in offline mode) and receives the explored transitions, `starts` are
/// the test starts, and `out` receives the records (explored with the stream of `out.seed`).
fn fig1<const D: usize, P: Plant<D>, A: Approximator>(
    plant: &P,
    q: &mut A,
    data: &mut Transitions<A::Encoding>,
    starts: &[SVector<f64, D>],
    job: &Job<'_>,
    out: &mut RunResult,
) -> Result<TestSteps, FqiError> {
    let (config, counts) = (job.config.config(), job.config.counts());
    let (epsilon, weight_reset) = (config.fqi.epsilon, config.learner.weight_reset);
    let rng = &mut seeds::rng_from_seed(out.seed);
    let mut replay = Replay::<D>::new(job.replay_budget);
    let (discount, limit) = (config.fqi.discount, counts.max_steps_test.get());
    let scored = counts.score_grid.is_some();
    let mut inference = Inference {
        discount,
        ..Inference::default()
    };
    let mut n = 0u32;
    'rounds: for _ in 0..counts.rounds.get() {
        // Exploration with the current Q̂_N: F ← F ∪ F_new.
        for _ in 0..counts.episodes_per_round {
            job.check_cancel()?;
            explore_episode(plant, q, epsilon, counts.max_steps_learn.get(), rng, data)?;
        }
        let (set, encoding) = data.set_and_encoding();
        q.encode(set, encoding)?;
        out.rounds.push(data.round_record(scored));

        // The inference loop.
        inference.start_round(q, data)?;
        for m in 1..=counts.iterations_per_round.get() {
            job.check_cancel()?;
            n += 1;
            // TF: the inputs (s^l, u^l) with the targets of Q̂_{N−1}; from it, Q̂_N.
            let targets = &inference.targets;
            let finite = targets.iter().all(|y| y.is_finite()) && {
                if weight_reset {
                    q.reset();
                }
                q.fit(data, targets)?
            };
            if !finite {
                out.diverged_at = Some(n);
                out.iterations.push(IterationRecord {
                    n,
                    bellman_residual: f64::NAN,
                });
                break 'rounds;
            }
            let next = m < counts.iterations_per_round.get();
            let bellman_residual = inference.after_fit(q, data, next)?;
            out.iterations.push(IterationRecord {
                n,
                bellman_residual,
            });
            let point = n.is_multiple_of(counts.eval_every.get()) || n == counts.iterations.get();
            if point && !starts.is_empty() {
                job.check_cancel()?;
                let record = if scored {
                    evaluate_scored(plant, &*q, starts, discount, limit, n)
                } else {
                    evaluate(plant, &*q, starts, limit, n, &mut replay)
                };
                out.evaluations.push(record);
            }
        }
    }
    if let (Some(at), false) = (out.diverged_at, starts.is_empty()) {
        let schedule = (at, counts.eval_every.get(), counts.iterations.get());
        out.evaluations
            .extend(records_after_divergence(plant, starts, limit, schedule));
    }
    Ok(replay.counts())
}

/// One run's result and the transition set it collected, for a built-in learner.
#[derive(Debug, Clone)]
pub struct RunOutcome {
    /// The result, as written to `run-<k>.json`.
    pub result: RunResult,
    /// F at the end of the run, with its features.
    pub transitions: EncodedTransitions,
    /// The last Q-function (Q̂_N after the last fit; the diverged one if the run diverged).
    pub q_function: QFunction,
    /// The run's tile layout.
    pub layout: Layout,
    /// The test steps of the run's evaluations, stepped or replayed (the same records).
    pub test_steps: TestSteps,
}

/// One run's result and the transition set it collected, for any configured learner, a CMAC
/// or a tree ensemble ([`run_configured`]).
#[derive(Debug, Clone)]
pub struct RunData {
    /// The result, as written to `run-<k>.json`.
    pub result: RunResult,
    /// F at the end of the run.
    pub transitions: TransitionSet,
    /// The test steps of the run's evaluations, stepped or replayed (the same records).
    pub test_steps: TestSteps,
}

impl<A: Approximator> From<Outcome<A>> for RunData {
    fn from(outcome: Outcome<A>) -> Self {
        RunData {
            result: outcome.result,
            transitions: outcome.transitions.into_transition_set(),
            test_steps: outcome.test_steps,
        }
    }
}

impl From<RunOutcome> for RunData {
    fn from(outcome: RunOutcome) -> Self {
        RunData {
            result: outcome.result,
            transitions: outcome.transitions.into_transition_set(),
            test_steps: outcome.test_steps,
        }
    }
}

/// One run's result with an approximator of any kind ([`fitted_q_iteration_on`]).
#[derive(Debug, Clone)]
pub struct Outcome<A: Approximator> {
    /// The result, as written to `run-<k>.json`.
    pub result: RunResult,
    /// F at the end of the run, with the approximator's encoding.
    pub transitions: Transitions<A::Encoding>,
    /// The approximator after the last fit (Q̂_N; the diverged one if the run diverged).
    pub approximator: A,
    /// The test steps of the run's evaluations, stepped or replayed.
    pub test_steps: TestSteps,
}

/// Fitted Q iteration (the paper's Fig. 1 with the evaluation of model.md §5) on a built-in plant
/// with the configured CMAC learner: run `run` of `config` in experiment `experiment`.
///
/// Deterministic: the result depends only on the configuration and `run` (bit for bit), never on
/// the thread it runs on. A run whose weights or targets become non-finite records the iteration
/// in `diverged_at` and stops; this is a result, not an error.
///
/// # Errors
/// [`FqiError::CustomPlant`] for a `custom` plant (use [`fitted_q_iteration_on`]);
/// [`FqiError::OutOfRange`] for a tree learner (use [`run_configured`]); errors of the layout or
/// the learner that `check()` could not foresee.
pub fn fitted_q_iteration(
    config: &ValidRunConfig,
    run: u32,
    experiment: &str,
) -> Result<RunOutcome, FqiError> {
    run_built_in(&Job::new(config, run, experiment, &|| false))
}

/// [`fitted_q_iteration`] that asks `cancel` before every exploration episode, iteration and
/// evaluation whether to stop, so that a caller can interrupt a long run (the Python bindings
/// poll for Ctrl-C this way). A run that is not cancelled gives the same result bit for bit.
///
/// # Errors
/// [`FqiError::Cancelled`] as soon as `cancel` returns `true`; otherwise as
/// [`fitted_q_iteration`].
pub fn fitted_q_iteration_cancellable(
    config: &ValidRunConfig,
    run: u32,
    experiment: &str,
    cancel: &dyn Fn() -> bool,
) -> Result<RunOutcome, FqiError> {
    run_built_in(&Job::new(config, run, experiment, cancel))
}

/// Fitted Q iteration with the configured learner of any kind, a CMAC or a tree ensemble, on
/// the configured built-in plant: run `run` of `config` in experiment `experiment`, asking
/// `cancel` as [`fitted_q_iteration_cancellable`] does. A CMAC run gives the result of
/// [`fitted_q_iteration`] bit for bit; it is what [`run_experiment`] computes.
///
/// # Errors
/// As [`fitted_q_iteration_cancellable`], for any learner.
pub fn run_configured(
    config: &ValidRunConfig,
    run: u32,
    experiment: &str,
    cancel: &dyn Fn() -> bool,
) -> Result<RunData, FqiError> {
    let job = Job::new(config, run, experiment, cancel);
    if config.config().learner.kind.cmac().is_some() {
        return run_built_in(&job).map(RunData::from);
    }
    fn trees<const D: usize, P: Plant<D>>(plant: &P, job: &Job<'_>) -> Result<RunData, FqiError> {
        let approximator = TreeEnsembles::for_run(job.config, plant, job.run)?;
        run_with(plant, approximator, job).map(RunData::from)
    }
    match &config.config().plant {
        PlantConfig::MountainCar(p) => trees(&MountainCar::new(*p)?, &job),
        PlantConfig::Acrobot(p) => trees(&Acrobot::new(*p)?, &job),
        PlantConfig::Custom(c) => Err(FqiError::CustomPlant(c.label.clone())),
    }
}

/// A run of the configured CMAC learner on the configured built-in plant.
fn run_built_in(job: &Job<'_>) -> Result<RunOutcome, FqiError> {
    match &job.config.config().plant {
        PlantConfig::MountainCar(p) => run_cmac(&MountainCar::new(*p)?, job),
        PlantConfig::Acrobot(p) => run_cmac(&Acrobot::new(*p)?, job),
        PlantConfig::Custom(c) => Err(FqiError::CustomPlant(c.label.clone())),
    }
}

/// Fitted Q iteration with any approximator on any plant, a built-in one or the caller's: run
/// `run` of `config` in experiment `experiment`, from `approximator` as Q̂₀ (the built-in learner
/// is `Cmac::for_run(config, &plant, run)?`). The configuration gives everything but the
/// approximator (model.md §5.10; a plant of the caller's is a `custom` plant with a label that
/// names it). The run is as deterministic as the approximator is.
///
/// # Errors
/// [`FqiError::TransitionsMismatch`] if an offline file does not fit the plant; the errors of the
/// approximator.
pub fn fitted_q_iteration_on<const D: usize, P: Plant<D>, A: Approximator>(
    plant: &P,
    approximator: A,
    config: &ValidRunConfig,
    run: u32,
    experiment: &str,
) -> Result<Outcome<A>, FqiError> {
    let job = Job::new(config, run, experiment, &|| false);
    run_with(plant, approximator, &job)
}

/// A run of the configured CMAC learner.
fn run_cmac<const D: usize, P: Plant<D>>(plant: &P, job: &Job<'_>) -> Result<RunOutcome, FqiError> {
    let cmac = Cmac::for_run(job.config, plant, job.run)?;
    let outcome = run_with(plant, cmac, job)?;
    let (layout, learner) = outcome.approximator.into_parts();
    Ok(RunOutcome {
        result: outcome.result,
        transitions: outcome.transitions,
        q_function: learner.into_q_function(),
        layout,
        test_steps: outcome.test_steps,
    })
}

/// F before the first round: empty, or the configuration's transition file (checked against
/// the plant), with the approximator's empty encoding.
fn initial_transitions<const D: usize, P: Plant<D>, A: Approximator>(
    plant: &P,
    q: &A,
    config: &ValidRunConfig,
) -> Result<Transitions<A::Encoding>, FqiError> {
    let Some(set) = config.offline_transitions() else {
        let mut set = TransitionSet::new(D, plant.n_actions())?;
        set.set_plant(plant.name(), plant_params(&config.config().plant))?;
        return Transitions::from_parts(set, q.new_encoding());
    };
    let path = config.transitions_path().unwrap_or(Path::new(""));
    check_plant_fits(set, path, plant.name(), D, plant.n_actions())?;
    Transitions::from_parts(set.clone(), q.new_encoding())
}

fn run_with<const D: usize, P: Plant<D>, A: Approximator>(
    plant: &P,
    mut q: A,
    job: &Job<'_>,
) -> Result<Outcome<A>, FqiError> {
    let (config, run) = (job.config, job.run);
    let (master, key) = (config.config().seed.master, &config.config().seed.key);
    let starts = match config.counts().score_grid {
        Some(points) => {
            config.check_shape(D)?;
            grid_states(&plant.state_box(), points.get())
        }
        None => evaluation_starts(plant, master, key, config.counts().n_eval_episodes),
    };
    let mut result = RunResult {
        experiment: job.experiment.to_owned(),
        learner: config.config().learner.name(),
        run,
        seed: seeds::exploration_seed(master, key, run),
        config: config.config().clone(),
        transitions_crc32: config.transitions_crc32().map(|c| format!("{c:08x}")),
        config_hash: config.config_hash(run),
        iterations: Vec::new(),
        evaluations: Vec::new(),
        rounds: Vec::new(),
        diverged_at: None,
        wall_seconds: 0.0,
    };
    let mut data = initial_transitions(plant, &q, config)?;
    let metadata = data.set_mut().metadata_mut();
    metadata.insert("experiment".into(), job.experiment.to_owned());
    metadata.insert("learner".into(), result.learner.clone());
    metadata.insert("run".into(), run.to_string());
    metadata.insert("config_hash".into(), result.config_hash.clone());
    let test_steps = fig1(plant, &mut q, &mut data, &starts, job, &mut result)?;
    result.wall_seconds = job.started.elapsed().as_secs_f64();
    Ok(Outcome {
        result,
        transitions: data,
        approximator: q,
        test_steps,
    })
}

/// The numeric parameters of a plant, for a transition file's header: every number of its
/// configuration by field name (array elements as `name.i`, booleans as 0 or 1).
fn plant_params(plant: &PlantConfig) -> BTreeMap<String, f64> {
    use serde_json::Value;
    let Ok(Value::Object(fields)) = serde_json::to_value(plant) else {
        return BTreeMap::new();
    };
    let numbers = |(k, v): (String, Value)| -> Vec<(String, f64)> {
        match v {
            Value::Number(x) => vec![(k, x.as_f64().unwrap_or(f64::NAN))],
            Value::Bool(b) => vec![(k, f64::from(u8::from(b)))],
            Value::Array(items) => items
                .iter()
                .enumerate()
                .filter_map(|(i, x)| Some((format!("{k}.{i}"), x.as_f64()?)))
                .collect(),
            _ => Vec::new(),
        }
    };
    fields.into_iter().flat_map(numbers).collect()
}

/// The results of every run of an experiment, learners in the order of the configuration and
/// runs in order within each learner, computed in parallel on rayon's current pool (use
/// `rayon::ThreadPool::install` to choose the number of threads). The results are the same bit
/// for bit for any number of threads (except `wall_seconds`): runs are independent, each runs on
/// one thread, and they are collected in a fixed order. Transition sets and Q-functions are
/// dropped as each run ends, to bound memory; call [`fitted_q_iteration`] to keep them.
///
/// # Errors
/// The first error of a run, in that order.
pub fn run_experiment(experiment: &Experiment) -> Result<Vec<RunResult>, FqiError> {
    let jobs: Vec<(usize, u32)> = (0..experiment.run_configs().len())
        .flat_map(|l| (0..experiment.runs()).map(move |r| (l, r)))
        .collect();
    jobs.par_iter()
        .map(|&(l, r)| {
            let config = &experiment.run_configs()[l];
            run_configured(config, r, experiment.id(), &|| false).map(|o| o.result)
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::{ExperimentConfig, LearnerConfig, LearnerKind};

    fn json_without_time(r: &RunResult) -> String {
        let mut r = r.clone();
        r.wall_seconds = 0.0;
        serde_json::to_string(&r).unwrap()
    }

    /// Replaying the previous evaluation's trajectories changes no bit of a run: every learner on
    /// the mountain car (batched stepping, policies that change and that settle) and the acrobot.
    #[test]
    fn replayed_evaluations_give_the_results_of_stepping_every_test_step() {
        let mut mc = ExperimentConfig::mc_50();
        mc.fqi.episodes_per_round = 12;
        mc.fqi.iterations_per_round = 30;
        mc.fqi.eval_every = 10;
        mc.fqi.n_eval_episodes = 40;
        mc.learners = [LearnerKind::Cmac, LearnerKind::ACmac, LearnerKind::AeCmac]
            .map(LearnerConfig::paper)
            .to_vec();
        let mut configs = mc.check().unwrap().run_configs().to_vec();
        let mut acrobot = ExperimentConfig::acrobot();
        acrobot.fqi.rounds = 2;
        acrobot.fqi.episodes_per_round = 4;
        acrobot.fqi.iterations_per_round = 12;
        acrobot.fqi.eval_every = 3;
        acrobot.fqi.n_eval_episodes = 30;
        acrobot.fqi.max_steps_test = 300;
        configs.extend_from_slice(acrobot.check().unwrap().run_configs());
        let mut replayed_some = 0;
        for config in &configs {
            for run in 0..2 {
                let a = fitted_q_iteration(config, run, "replay").unwrap();
                // Every test step taken by the plant: no bytes to replay from.
                let job = Job::new(config, run, "replay", &|| false);
                let b = run_built_in(&Job {
                    replay_budget: 0,
                    ..job
                })
                .unwrap();
                assert_eq!(json_without_time(&a.result), json_without_time(&b.result));
                assert_eq!(b.test_steps.replayed, 0);
                let all = a.test_steps.stepped + a.test_steps.replayed;
                assert_eq!(all, b.test_steps.stepped);
                // Every test step is counted: the capped means times the episodes bound them.
                let n = f64::from(u32::try_from(config.counts().n_eval_episodes).unwrap());
                let capped: f64 = a
                    .result
                    .evaluations
                    .iter()
                    .map(|e| e.mean_steps_capped * n)
                    .sum();
                let at_most = f64::from(u32::try_from(all).unwrap());
                assert!(at_most <= capped + 0.5, "{all} steps, at most {capped}");
                replayed_some += usize::from(a.test_steps.replayed > 0);
            }
        }
        assert!(
            replayed_some >= configs.len(),
            "{replayed_some} of {} runs replayed",
            2 * configs.len()
        );
    }
}
