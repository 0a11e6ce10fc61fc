//! The loop of the paper's Fig. 1 (model.md §5): ε-greedy exploration, targets, fits, the Bellman
//! residual, evaluation on fixed test starts and divergence handling.
//!
//! The passes over the weights per iteration N: the fit, then one fused pass (for weights above
//! [`FUSE_MIN_WEIGHT_BYTES`]; below, the two passes it replaces)
//! (`QFunction::targets_and_values`) that gives Q̂_N on F (the residual BR_N) and the targets of
//! iteration N + 1 from Q̂_N's weights, read right after the fit, before the next fit (where a
//! weight reset happens). A round's last iteration runs the value pass alone: the next round's
//! targets are on the grown F, and its first fused pass gives them with Q̂ on the grown F. The
//! numbers, divergence included, are those of separate passes: a non-finite target computed
//! ahead is found at the start of the iteration that uses it, as before.

use std::collections::BTreeMap;
use std::path::Path;
use std::time::Instant;

use fqi_cmac::{FeatureMatrix, Learner, LearnerParams, QFunction, RowLinks, ValidLearnerParams};
use fqi_plants::{Acrobot, BoxDimension, MountainCar, Plant, Status};
use fqi_tiles::{DimensionParams, Layout, LayoutParams};
use fqi_transitions::TransitionSet;
use nalgebra::SVector;
use rand::Rng;
use rand_chacha::ChaCha8Rng;
use rayon::prelude::*;

use crate::config::{Experiment, Offsets, Order, PlantConfig, RunConfig, ValidRunConfig};
use crate::error::FqiError;
use crate::evaluate::{REPLAY_BUDGET_BYTES, Replay, TestSteps, evaluate, evaluation_record};
use crate::result::{EvaluationRecord, IterationRecord, RoundRecord, RunResult};
use crate::seeds;

/// A transition set F with its features computed once (model.md §4, last points): the m active
/// features of every training input (s, u) and the m base features of every next state s′, next
/// to the transitions themselves (an `fqi_transitions::TransitionSet`, in collection order).
#[derive(Debug, Clone)]
pub struct EncodedTransitions {
    set: TransitionSet,
    n_episodes: usize,
    features: FeatureMatrix,
    next_bases: FeatureMatrix,
    terminal: Vec<bool>,
    scratch: Vec<u32>,
}

/// The status of a plant's step in the transition set's vocabulary.
fn stored_status(status: Status) -> fqi_transitions::Status {
    match status {
        Status::Continuing => fqi_transitions::Status::Continuing,
        Status::Goal => fqi_transitions::Status::Goal,
        Status::Failure => fqi_transitions::Status::Failure,
    }
}

impl EncodedTransitions {
    /// An empty set for states of dimension `dim`, `n_actions` actions and a layout of
    /// `n_grids` grids.
    ///
    /// # Errors
    /// [`FqiError::Transitions`] for a dimension or action count the set does not take,
    /// [`FqiError::Learner`] if `n_grids` is 0.
    pub fn new(dim: usize, n_actions: usize, n_grids: usize) -> Result<Self, FqiError> {
        Ok(EncodedTransitions {
            set: TransitionSet::new(dim, n_actions)?,
            n_episodes: 0,
            features: FeatureMatrix::new(n_grids)?,
            next_bases: FeatureMatrix::new(n_grids)?,
            terminal: Vec::new(),
            scratch: vec![0; n_grids],
        })
    }

    /// Encodes every transition of `set` with `layout` (offline mode). An open last episode is
    /// closed as truncated, so that new episodes start after it.
    ///
    /// # Errors
    /// [`FqiError::TransitionsMismatch`] if the set's state dimension or number of actions is not
    /// the layout's.
    pub fn from_set(mut set: TransitionSet, layout: &Layout) -> Result<Self, FqiError> {
        if set.state_dim() != layout.dim() || set.n_actions() != layout.n_actions() {
            return Err(FqiError::TransitionsMismatch {
                reason: format!(
                    "the set has state dimension {} and {} actions, the plant {} and {}",
                    set.state_dim(),
                    set.n_actions(),
                    layout.dim(),
                    layout.n_actions()
                ),
            });
        }
        if set.has_open_episode() {
            set.end_episode()?;
        }
        let m = layout.n_grids();
        let mut out = EncodedTransitions::new(set.state_dim(), set.n_actions(), m)?;
        let n = set.len();
        let mut features = vec![0u32; n * m];
        let mut next_bases = vec![0u32; n * m];
        for i in 0..n {
            let row = i * m..(i + 1) * m;
            layout.encode(
                set.state(i),
                set.actions()[i] as usize,
                &mut features[row.clone()],
            );
            layout.encode_base(set.next_state(i), &mut next_bases[row]);
        }
        out.features = FeatureMatrix::from_vec(features, m)?;
        out.next_bases = FeatureMatrix::from_vec(next_bases, m)?;
        out.terminal = set.terminal_flags().collect();
        out.n_episodes = set.episodes().len();
        out.set = set;
        Ok(out)
    }

    /// The number of transitions |F|.
    pub fn len(&self) -> usize {
        self.terminal.len()
    }

    /// Whether F is empty.
    pub fn is_empty(&self) -> bool {
        self.terminal.is_empty()
    }

    /// The number of episodes, counting those that started in a goal state and so hold no
    /// transition (the set itself stores only episodes with transitions).
    pub fn n_episodes(&self) -> usize {
        self.n_episodes
    }

    /// The transitions, in collection order.
    pub fn transition_set(&self) -> &TransitionSet {
        &self.set
    }

    /// Unwraps the transitions.
    pub fn into_transition_set(self) -> TransitionSet {
        self.set
    }

    /// The active features of every training input (s, u).
    pub fn features(&self) -> &FeatureMatrix {
        &self.features
    }

    /// The base features of every next state s′ (action a's are base + a).
    pub fn next_bases(&self) -> &FeatureMatrix {
        &self.next_bases
    }

    /// The reward of every transition.
    pub fn rewards(&self) -> &[f64] {
        self.set.rewards()
    }

    /// Whether each transition is terminal (its target is its reward alone).
    pub fn terminal(&self) -> &[bool] {
        &self.terminal
    }

    /// Counts a new episode (its transitions follow with [`push`](Self::push)).
    pub fn begin_episode(&mut self) {
        self.n_episodes += 1;
    }

    /// Ends the current episode by truncation (a step limit), if it holds transitions and has
    /// not ended in a terminal state.
    pub fn truncate_episode(&mut self) {
        if self.set.has_open_episode() {
            // Cannot fail: there is an open episode.
            let _ = self.set.end_episode();
        }
    }

    /// Appends one transition and computes its features with `layout`.
    ///
    /// # Errors
    /// [`FqiError::Transitions`] for a non-finite value or a dimension or action out of range
    /// (nothing is appended).
    pub fn push(
        &mut self,
        layout: &Layout,
        state: &[f64],
        action: usize,
        reward: f64,
        next_state: &[f64],
        status: Status,
    ) -> Result<(), FqiError> {
        self.set.push(
            state,
            action as u32,
            reward,
            next_state,
            stored_status(status),
        )?;
        self.terminal.push(status.is_terminal());
        // The layout's indices are below n_features ≤ u32::MAX (checked when it was built), so
        // the matrices accept them.
        layout.encode(state, action, &mut self.scratch);
        self.features.extend_from_slice(&self.scratch)?;
        layout.encode_base(next_state, &mut self.scratch);
        self.next_bases.extend_from_slice(&self.scratch)?;
        Ok(())
    }
}

/// The layout parameters of a run: the plant's box with the configured resolution and offsets.
pub(crate) fn layout_params(
    state_box: &[BoxDimension],
    n_actions: usize,
    config: &RunConfig,
) -> LayoutParams {
    let resolution = config.tiles.resolution as u32;
    let dims = state_box
        .iter()
        .map(|b| DimensionParams::new(b.lo, b.hi, resolution, b.wraps))
        .collect();
    let offsets = match config.tiles.offsets {
        Offsets::Displacement => fqi_tiles::Offsets::Displacement,
        Offsets::Uniform => fqi_tiles::Offsets::Uniform,
        Offsets::Random => fqi_tiles::Offsets::Random {
            seed: seeds::tiles_seed(config.seed.master, &config.seed.key),
        },
    };
    LayoutParams::new(config.tiles.n_grids as usize, dims, n_actions).with_offsets(offsets)
}

/// The learner parameters of run `run`: the configured learner with the experiment's
/// duplicates and order (a shuffle's seed from the learner stream of model.md §5).
pub(crate) fn learner_params(config: &RunConfig, run: u32) -> Result<ValidLearnerParams, FqiError> {
    let order = match config.fqi.order {
        Order::Sweeps => fqi_cmac::Order::Sweeps,
        Order::Consecutive => fqi_cmac::Order::Consecutive,
        Order::Shuffled => fqi_cmac::Order::Shuffled {
            seed: seeds::learner_seed(
                config.seed.master,
                &config.seed.key,
                &config.learner.name(),
                run,
            ),
        },
    };
    Ok(LearnerParams {
        kind: config.learner.kind,
        alpha: config.learner.alpha,
        n_duplicates: config.fqi.n_duplicates as u32,
        order,
        lms_step: config.learner.lms_step,
        weight_reset: config.learner.weight_reset,
    }
    .check()?)
}

/// The experiment's test start states: `n` draws from the plant's start distribution on the
/// evaluation stream of (master, key), common to every learner and run.
pub fn evaluation_starts<const D: usize, P: Plant<D>>(
    plant: &P,
    master: u64,
    key: &str,
    n: usize,
) -> Vec<SVector<f64, D>> {
    let mut rng = seeds::rng_from_seed(seeds::evaluation_seed(master, key));
    (0..n).map(|_| plant.sample_start(&mut rng)).collect()
}

/// Collects one ε-greedy episode into `data`: with probability ε a uniform action, else a greedy
/// one with ties broken uniformly at random; the coin is drawn at every step, so the stream is
/// used the same way for every ε.
#[allow(clippy::too_many_arguments)]
fn explore_episode<const D: usize, P: Plant<D>>(
    plant: &P,
    layout: &Layout,
    q: &QFunction,
    epsilon: f64,
    max_steps: usize,
    rng: &mut ChaCha8Rng,
    data: &mut EncodedTransitions,
    bases: &mut [u32],
) -> Result<(), FqiError> {
    let n_actions = plant.n_actions();
    let mut state: SVector<f64, D> = plant.sample_start(rng);
    data.begin_episode();
    if plant.is_goal(&state) {
        return Ok(());
    }
    for _ in 0..max_steps {
        let action = if rng.random::<f64>() < epsilon {
            rng.random_range(0..n_actions)
        } else {
            layout.encode_base(state.as_slice(), bases);
            q.greedy_action_random_ties(bases, rng)
        };
        let step = plant.step(&state, action);
        data.push(
            layout,
            state.as_slice(),
            action,
            step.reward,
            step.next_state.as_slice(),
            step.status,
        )?;
        if step.status.is_terminal() {
            return Ok(());
        }
        state = step.next_state;
    }
    data.truncate_episode();
    Ok(())
}

/// Mean squared difference of two prediction vectors (0 for an empty F).
fn bellman_residual(new: &[f64], old: &[f64]) -> f64 {
    if new.is_empty() {
        return 0.0;
    }
    let sum: f64 = new.iter().zip(old).map(|(a, b)| (a - b) * (a - b)).sum();
    sum / new.len() as f64
}

/// Below this many bytes of weights the loop runs the target and the value pass separately:
/// the weights then sit in L1/L2, both passes are compute-bound and the fused pass's bookkeeping
/// costs more than the reads it saves (mountain car, 19 KiB: the fused pass measured 5–18 %
/// slower than the two passes); above it the passes wait on cache misses and the fused pass saves
/// most of the value pass (acrobot, several MiB: 0.6–0.8× the two passes). The bits are the same
/// either way.
const FUSE_MIN_WEIGHT_BYTES: usize = 256 << 10;

/// The targets of the next iteration into `y` and Q̂ on F into `values`, from the same weights:
/// in one fused pass, or in the target pass and the value pass (the same bits).
fn targets_and_values(
    q: &QFunction,
    data: &EncodedTransitions,
    links: &RowLinks,
    fuse: bool,
    discount: f64,
    y: &mut [f64],
    values: &mut [f64],
) -> Result<(), FqiError> {
    let (features, next_bases) = (&data.features, &data.next_bases);
    let (rewards, terminal) = (data.set.rewards(), data.terminal.as_slice());
    if fuse {
        q.targets_and_values(
            features, next_bases, links, rewards, terminal, discount, y, values,
        )?;
    } else {
        q.targets(next_bases, rewards, terminal, discount, y)?;
        q.values(features, values)?;
    }
    Ok(())
}

/// What the loop produces.
pub(crate) struct LoopOutput {
    pub(crate) iterations: Vec<IterationRecord>,
    pub(crate) evaluations: Vec<EvaluationRecord>,
    pub(crate) rounds: Vec<RoundRecord>,
    pub(crate) diverged_at: Option<u32>,
    pub(crate) test_steps: TestSteps,
}

/// The paper's Fig. 1 on one plant, layout and learner; `data` holds F's initial contents (empty,
/// or a transition file's in offline mode) and receives the explored transitions.
#[allow(clippy::too_many_arguments)]
fn fqi_loop<const D: usize, P: Plant<D>>(
    plant: &P,
    layout: &Layout,
    learner: &mut Learner,
    config: &RunConfig,
    eval_starts: &[SVector<f64, D>],
    rng: &mut ChaCha8Rng,
    data: &mut EncodedTransitions,
    replay_budget: usize,
    cancel: &dyn Fn() -> bool,
) -> Result<LoopOutput, FqiError> {
    let s = &config.fqi;
    let (rounds, iterations) = (s.rounds as usize, s.iterations_per_round as usize);
    let eval_every = s.eval_every as usize;
    let total = rounds * iterations;
    let mut bases = vec![0u32; layout.n_grids()];
    let mut out = LoopOutput {
        iterations: Vec::with_capacity(total),
        evaluations: Vec::new(),
        rounds: Vec::with_capacity(rounds),
        diverged_at: None,
        test_steps: TestSteps::default(),
    };
    let (mut pred, mut pred_new, mut y) = (Vec::new(), Vec::new(), Vec::new());
    let mut n = 0usize;
    let fuse = layout.n_features() * std::mem::size_of::<f64>() > FUSE_MIN_WEIGHT_BYTES;
    let mut replay = Replay::<D>::new(replay_budget);
    'rounds: for _ in 0..rounds {
        for _ in 0..s.episodes_per_round {
            if cancel() {
                return Err(FqiError::Cancelled);
            }
            explore_episode(
                plant,
                layout,
                learner.q_function(),
                s.epsilon,
                s.max_steps_learn as usize,
                rng,
                data,
                &mut bases,
            )?;
        }
        out.rounds.push(RoundRecord {
            episodes: data.n_episodes() as u64,
            transitions: data.len() as u64,
        });
        let len = data.len();
        pred.resize(len, 0.0);
        pred_new.resize(len, 0.0);
        y.resize(len, 0.0);
        // F grows only here, so the links hold for the whole round. One fused pass gives the
        // values of the current Q̂ on F (the residual's reference) and the targets of the round's
        // first iteration; after each fit but the round's last, another gives the fit's values
        // and the next iteration's targets from the same weights (read before any weight reset,
        // which happens inside the next fit), with the bits of separate passes.
        let links = RowLinks::new(&data.features, &data.next_bases, layout.n_actions())?;
        targets_and_values(
            learner.q_function(),
            data,
            &links,
            fuse,
            s.discount,
            &mut y,
            &mut pred,
        )?;
        for i in 0..iterations {
            if cancel() {
                return Err(FqiError::Cancelled);
            }
            n += 1;
            // y holds the targets of iteration n, from Q̂_{n−1}.
            let mut finite = y.iter().all(|v| v.is_finite());
            if finite {
                finite = learner.fit(&data.features, &y)?.finite;
            }
            if !finite {
                out.diverged_at = Some(n as u32);
                out.iterations.push(IterationRecord {
                    n: n as u32,
                    bellman_residual: f64::NAN,
                });
                break 'rounds;
            }
            if i + 1 < iterations {
                let q = learner.q_function();
                targets_and_values(q, data, &links, fuse, s.discount, &mut y, &mut pred_new)?;
            } else {
                // The next round's targets are on the grown F.
                learner.q_function().values(&data.features, &mut pred_new)?;
            }
            out.iterations.push(IterationRecord {
                n: n as u32,
                bellman_residual: bellman_residual(&pred_new, &pred),
            });
            std::mem::swap(&mut pred, &mut pred_new);
            if (n.is_multiple_of(eval_every) || n == total) && !eval_starts.is_empty() {
                if cancel() {
                    return Err(FqiError::Cancelled);
                }
                out.evaluations.push(evaluate(
                    plant,
                    layout,
                    learner.q_function(),
                    eval_starts,
                    s.max_steps_test as usize,
                    n as u32,
                    &mut bases,
                    &mut replay,
                ));
            }
        }
    }
    out.test_steps = replay.counts();
    if let (Some(at), false) = (out.diverged_at, eval_starts.is_empty()) {
        let at = at as usize;
        let limit = s.max_steps_test as usize;
        let mut points: Vec<usize> = (at.div_ceil(eval_every)..=total / eval_every)
            .map(|k| k * eval_every)
            .collect();
        if total % eval_every != 0 {
            points.push(total);
        }
        let k = eval_starts.len();
        let goal_starts = eval_starts.iter().filter(|s| plant.is_goal(s)).count() as u64;
        for p in points {
            out.evaluations.push(evaluation_record(
                p as u32,
                k,
                goal_starts,
                0,
                0,
                (k * limit) as u64,
            ));
        }
    }
    Ok(out)
}

/// One run's result and the transition set it collected.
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
    /// The test steps of the run's evaluations: stepped by the plant, or replayed from the
    /// previous evaluation's trajectories (they give the same records).
    pub test_steps: TestSteps,
}

/// Fitted Q iteration (the paper's Fig. 1 with the evaluation of model.md §5) on a built-in plant:
/// run `run` of `config` in experiment `experiment`.
///
/// Deterministic: the result depends only on the configuration and `run` (bit for bit), never on
/// the thread it runs on. A run whose weights or targets become non-finite records the iteration
/// in `diverged_at` and stops; this is a result, not an error.
///
/// # Errors
/// [`FqiError::CustomPlant`] for a `custom` plant (use [`fitted_q_iteration_on`]); errors of the
/// layout or the learner that `check()` could not foresee.
pub fn fitted_q_iteration(
    config: &ValidRunConfig,
    run: u32,
    experiment: &str,
) -> Result<RunOutcome, FqiError> {
    fitted_q_iteration_replaying(config, run, experiment, REPLAY_BUDGET_BYTES, &|| false)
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
    fitted_q_iteration_replaying(config, run, experiment, REPLAY_BUDGET_BYTES, cancel)
}

/// [`fitted_q_iteration`] with every test step taken by the plant (no replay of the previous
/// evaluation's trajectories): the same result, for benchmarks and tests that compare the two.
#[doc(hidden)]
pub fn fitted_q_iteration_without_replay(
    config: &ValidRunConfig,
    run: u32,
    experiment: &str,
) -> Result<RunOutcome, FqiError> {
    fitted_q_iteration_replaying(config, run, experiment, 0, &|| false)
}

fn fitted_q_iteration_replaying(
    config: &ValidRunConfig,
    run: u32,
    experiment: &str,
    replay_budget: usize,
    cancel: &dyn Fn() -> bool,
) -> Result<RunOutcome, FqiError> {
    match &config.plant {
        PlantConfig::MountainCar(p) => run_on(
            &MountainCar::new(*p)?,
            config,
            run,
            experiment,
            replay_budget,
            cancel,
        ),
        PlantConfig::Acrobot(p) => run_on(
            &Acrobot::new(*p)?,
            config,
            run,
            experiment,
            replay_budget,
            cancel,
        ),
        PlantConfig::Custom(c) => Err(FqiError::CustomPlant(c.label.clone())),
    }
}

/// [`fitted_q_iteration`] on a plant of the caller's (the configuration's `plant` is recorded in
/// the result as given; use a `custom` plant with a label that names yours).
///
/// # Errors
/// [`FqiError::Tiles`] if the layout does not fit the plant's state box; errors of the learner.
pub fn fitted_q_iteration_on<const D: usize, P: Plant<D>>(
    plant: &P,
    config: &ValidRunConfig,
    run: u32,
    experiment: &str,
) -> Result<RunOutcome, FqiError> {
    run_on(plant, config, run, experiment, REPLAY_BUDGET_BYTES, &|| {
        false
    })
}

fn run_on<const D: usize, P: Plant<D>>(
    plant: &P,
    config: &ValidRunConfig,
    run: u32,
    experiment: &str,
    replay_budget: usize,
    cancel: &dyn Fn() -> bool,
) -> Result<RunOutcome, FqiError> {
    let started = Instant::now();
    let layout = layout_params(&plant.state_box(), plant.n_actions(), config).check()?;
    let params = learner_params(config, run)?;
    let mut learner = Learner::for_layout(&params, &layout)?;
    let starts = evaluation_starts(
        plant,
        config.seed.master,
        &config.seed.key,
        config.fqi.n_eval_episodes as usize,
    );
    let seed = seeds::exploration_seed(config.seed.master, &config.seed.key, run);
    let mut rng = seeds::rng_from_seed(seed);
    let mut data = match config.offline_transitions() {
        None => EncodedTransitions::new(D, layout.n_actions(), layout.n_grids())?,
        Some(set) => {
            let path = config.transitions_path().unwrap_or(Path::new(""));
            if !set.plant().is_empty() && set.plant() != plant.name() {
                return Err(FqiError::TransitionsMismatch {
                    reason: format!(
                        "{} holds transitions of the plant `{}`, not `{}`",
                        path.display(),
                        set.plant(),
                        plant.name()
                    ),
                });
            }
            EncodedTransitions::from_set(set.clone(), &layout).map_err(|e| match e {
                FqiError::TransitionsMismatch { reason } => FqiError::TransitionsMismatch {
                    reason: format!("{}: {reason}", path.display()),
                },
                e => e,
            })?
        }
    };
    if config.transitions.is_none() {
        data.set
            .set_plant(plant.name(), plant_params(&config.plant))?;
    }
    let metadata = data.set.metadata_mut();
    metadata.insert("experiment".into(), experiment.to_owned());
    metadata.insert("learner".into(), config.learner.name());
    metadata.insert("run".into(), run.to_string());
    metadata.insert("config_hash".into(), config.config_hash(run));
    let out = fqi_loop(
        plant,
        &layout,
        &mut learner,
        config,
        &starts,
        &mut rng,
        &mut data,
        replay_budget,
        cancel,
    )?;
    let result = RunResult {
        experiment: experiment.to_owned(),
        learner: config.learner.name(),
        run,
        seed,
        config: config.config().clone(),
        transitions_crc32: config.transitions_crc32().map(|c| format!("{c:08x}")),
        config_hash: config.config_hash(run),
        iterations: out.iterations,
        evaluations: out.evaluations,
        rounds: out.rounds,
        diverged_at: out.diverged_at,
        wall_seconds: started.elapsed().as_secs_f64(),
    };
    Ok(RunOutcome {
        result,
        transitions: data,
        q_function: learner.into_q_function(),
        layout,
        test_steps: out.test_steps,
    })
}

/// The numeric parameters of a plant, for a transition file's header: every number of its
/// configuration by field name (array elements as `name.i`, booleans as 0 or 1).
fn plant_params(plant: &PlantConfig) -> BTreeMap<String, f64> {
    let mut map = BTreeMap::new();
    if let Ok(serde_json::Value::Object(fields)) = serde_json::to_value(plant) {
        for (k, v) in fields {
            match v {
                serde_json::Value::Number(x) => {
                    map.insert(k, x.as_f64().unwrap_or(f64::NAN));
                }
                serde_json::Value::Bool(b) => {
                    map.insert(k, f64::from(u8::from(b)));
                }
                serde_json::Value::Array(items) => {
                    for (i, x) in items.iter().enumerate() {
                        if let Some(x) = x.as_f64() {
                            map.insert(format!("{k}.{i}"), x);
                        }
                    }
                }
                _ => {}
            }
        }
    }
    map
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
            fitted_q_iteration(&experiment.run_configs()[l], r, experiment.id()).map(|o| o.result)
        })
        .collect()
}
