//! The loop of the paper's Fig. 1, with exploration, targets, the Bellman residual, evaluation
//! and divergence handling (SPEC §5), generic over the plant, the encoder and the learner.

use fqi_plants::{Plant, Status};
use nalgebra::SVector;
use rand::Rng;
use rand_chacha::ChaCha8Rng;

use crate::backend::{Encoder, Learner};
use crate::result::{EvaluationRecord, IterationRecord, RoundRecord};

/// The transitions collected so far, with their features computed once.
#[derive(Debug, Clone, Default)]
pub(crate) struct Data {
    /// Active features per input.
    pub(crate) m: usize,
    /// State dimension.
    pub(crate) dim: usize,
    /// Row-major states (|F| × dim).
    pub(crate) states: Vec<f64>,
    /// Action index per transition.
    pub(crate) actions: Vec<u32>,
    /// Reward per transition.
    pub(crate) rewards: Vec<f64>,
    /// Row-major next states (|F| × dim).
    pub(crate) next_states: Vec<f64>,
    /// Status per transition (truncation is not a status: a truncated transition continues).
    pub(crate) statuses: Vec<Status>,
    /// Index of the first transition of each episode.
    pub(crate) episode_starts: Vec<usize>,
    /// Features of (s, u): |F| × m.
    pub(crate) features: Vec<u32>,
    /// Base features of s′: |F| × m.
    pub(crate) next_bases: Vec<u32>,
}

impl Data {
    pub(crate) fn new(dim: usize, m: usize) -> Self {
        Data {
            m,
            dim,
            ..Data::default()
        }
    }

    pub(crate) fn len(&self) -> usize {
        self.actions.len()
    }

    pub(crate) fn n_episodes(&self) -> usize {
        self.episode_starts.len()
    }

    pub(crate) fn begin_episode(&mut self) {
        self.episode_starts.push(self.len());
    }

    /// Appends one transition and computes its features.
    pub(crate) fn push<E: Encoder>(
        &mut self,
        encoder: &E,
        state: &[f64],
        action: usize,
        reward: f64,
        next_state: &[f64],
        status: Status,
    ) {
        let m = self.m;
        self.states.extend_from_slice(state);
        self.actions.push(action as u32);
        self.rewards.push(reward);
        self.next_states.extend_from_slice(next_state);
        self.statuses.push(status);
        let at = self.features.len();
        self.features.resize(at + m, 0);
        encoder.encode_base(state, &mut self.features[at..]);
        for f in &mut self.features[at..] {
            *f += action as u32;
        }
        self.next_bases.resize(at + m, 0);
        encoder.encode_base(next_state, &mut self.next_bases[at..]);
    }
}

/// Reusable buffers for choosing actions.
pub(crate) struct Scratch {
    bases: Vec<u32>,
    q: Vec<f64>,
    ties: Vec<usize>,
}

impl Scratch {
    pub(crate) fn new(m: usize, n_actions: usize) -> Self {
        Scratch {
            bases: vec![0; m],
            q: vec![0.0; n_actions],
            ties: Vec::with_capacity(n_actions),
        }
    }
}

/// The ε-greedy action: with probability ε uniform, else greedy with ties broken uniformly.
fn explore_action<E: Encoder, L: Learner>(
    encoder: &E,
    learner: &L,
    state: &[f64],
    epsilon: f64,
    rng: &mut ChaCha8Rng,
    scratch: &mut Scratch,
) -> usize {
    let n_actions = scratch.q.len();
    // The coin is drawn even when ε = 1, so that the stream's use does not depend on ε's value
    // beyond the outcomes.
    if rng.random::<f64>() < epsilon {
        return rng.random_range(0..n_actions);
    }
    encoder.encode_base(state, &mut scratch.bases);
    learner.state_values(&scratch.bases, &mut scratch.q);
    let best = scratch.q.iter().copied().fold(f64::NEG_INFINITY, f64::max);
    scratch.ties.clear();
    scratch
        .ties
        .extend((0..n_actions).filter(|&a| scratch.q[a] == best));
    match scratch.ties.len() {
        // All values NaN: no greedy action exists; fall back to a uniform one.
        0 => rng.random_range(0..n_actions),
        1 => scratch.ties[0],
        k => scratch.ties[rng.random_range(0..k)],
    }
}

/// The greedy action with ties to the lowest action index (evaluation).
pub(crate) fn greedy_action<E: Encoder, L: Learner>(
    encoder: &E,
    learner: &L,
    state: &[f64],
    scratch: &mut Scratch,
) -> usize {
    encoder.encode_base(state, &mut scratch.bases);
    learner.state_values(&scratch.bases, &mut scratch.q);
    let mut best = 0;
    for a in 1..scratch.q.len() {
        if scratch.q[a] > scratch.q[best] {
            best = a;
        }
    }
    best
}

/// Collects one ε-greedy episode into `data`.
#[allow(clippy::too_many_arguments)]
pub(crate) fn explore_episode<const D: usize, P: Plant<D>, E: Encoder, L: Learner>(
    plant: &P,
    encoder: &E,
    learner: &L,
    epsilon: f64,
    max_steps: usize,
    rng: &mut ChaCha8Rng,
    data: &mut Data,
    scratch: &mut Scratch,
) {
    let mut state: SVector<f64, D> = plant.sample_start(rng);
    data.begin_episode();
    if plant.is_goal(&state) {
        return;
    }
    for _ in 0..max_steps {
        let action = explore_action(encoder, learner, state.as_slice(), epsilon, rng, scratch);
        let step = plant.step(&state, action);
        data.push(
            encoder,
            state.as_slice(),
            action,
            step.reward,
            step.next_state.as_slice(),
            step.status,
        );
        if step.status.is_terminal() {
            return;
        }
        state = step.next_state;
    }
}

/// Runs the greedy policy from every start and summarises (SPEC §5).
pub(crate) fn evaluate<const D: usize, P: Plant<D>, E: Encoder, L: Learner>(
    plant: &P,
    encoder: &E,
    learner: &L,
    starts: &[SVector<f64, D>],
    max_steps: usize,
    n: u32,
    scratch: &mut Scratch,
) -> EvaluationRecord {
    let mut successes = 0u64;
    let mut steps_success = 0u64;
    let mut steps_capped = 0u64;
    for start in starts {
        let mut state = *start;
        let mut outcome = None;
        if plant.is_goal(&state) {
            outcome = Some(0);
        } else {
            for t in 1..=max_steps {
                let action = greedy_action(encoder, learner, state.as_slice(), scratch);
                let step = plant.step(&state, action);
                match step.status {
                    Status::Goal => {
                        outcome = Some(t as u64);
                        break;
                    }
                    Status::Failure => break,
                    Status::Continuing => state = step.next_state,
                }
            }
        }
        match outcome {
            Some(t) => {
                successes += 1;
                steps_success += t;
                steps_capped += t;
            }
            None => steps_capped += max_steps as u64,
        }
    }
    evaluation_record(n, starts.len(), successes, steps_success, steps_capped)
}

fn evaluation_record(
    n: u32,
    n_episodes: usize,
    successes: u64,
    steps_success: u64,
    steps_capped: u64,
) -> EvaluationRecord {
    let total = n_episodes as f64;
    EvaluationRecord {
        n,
        success_rate: if n_episodes == 0 {
            0.0
        } else {
            successes as f64 / total
        },
        mean_steps_success: if successes == 0 {
            f64::NAN
        } else {
            steps_success as f64 / successes as f64
        },
        mean_steps_capped: if n_episodes == 0 {
            f64::NAN
        } else {
            steps_capped as f64 / total
        },
    }
}

/// The record of an evaluation point after divergence: no success, every episode at the limit.
pub(crate) fn diverged_evaluation(n: u32, n_episodes: usize, max_steps: usize) -> EvaluationRecord {
    evaluation_record(n, n_episodes, 0, 0, (n_episodes * max_steps) as u64)
}

/// What the loop needs besides the parts.
pub(crate) struct Schedule {
    pub(crate) rounds: usize,
    pub(crate) episodes_per_round: usize,
    pub(crate) iterations_per_round: usize,
    pub(crate) epsilon: f64,
    pub(crate) discount: f64,
    pub(crate) eval_every: usize,
    pub(crate) max_steps_learn: usize,
    pub(crate) max_steps_test: usize,
}

/// What the loop produces.
pub(crate) struct LoopOutput {
    pub(crate) iterations: Vec<IterationRecord>,
    pub(crate) evaluations: Vec<EvaluationRecord>,
    pub(crate) rounds: Vec<RoundRecord>,
    pub(crate) diverged_at: Option<u32>,
    pub(crate) data: Data,
}

/// Targets of iteration N from Q̂_{N−1}: y = r for terminal transitions, else r + γ max Q̂(s′, ·).
pub(crate) fn targets<L: Learner>(
    learner: &L,
    data: &Data,
    discount: f64,
    next_max: &mut Vec<f64>,
    out: &mut Vec<f64>,
) {
    let n = data.len();
    next_max.resize(n, 0.0);
    out.resize(n, 0.0);
    learner.max_values(&data.next_bases, next_max);
    for l in 0..n {
        out[l] = if data.statuses[l].is_terminal() {
            data.rewards[l]
        } else {
            data.rewards[l] + discount * next_max[l]
        };
    }
}

/// Mean squared difference of two prediction vectors (0 for an empty F).
pub(crate) fn bellman_residual(new: &[f64], old: &[f64]) -> f64 {
    if new.is_empty() {
        return 0.0;
    }
    let sum: f64 = new.iter().zip(old).map(|(a, b)| (a - b) * (a - b)).sum();
    sum / new.len() as f64
}

/// The paper's Fig. 1 on a plant, an encoder and a learner; `data` holds F's initial contents
/// (empty, or a transition file's in offline mode).
#[allow(clippy::too_many_arguments)]
pub(crate) fn fqi_loop<const D: usize, P: Plant<D>, E: Encoder, L: Learner>(
    plant: &P,
    encoder: &E,
    learner: &mut L,
    schedule: &Schedule,
    eval_starts: &[SVector<f64, D>],
    rng: &mut ChaCha8Rng,
    mut data: Data,
) -> LoopOutput {
    let m = encoder.n_grids();
    let mut scratch = Scratch::new(m, plant.n_actions());
    let total = schedule.rounds * schedule.iterations_per_round;
    let mut out = LoopOutput {
        iterations: Vec::with_capacity(total),
        evaluations: Vec::new(),
        rounds: Vec::with_capacity(schedule.rounds),
        diverged_at: None,
        data: Data::default(),
    };
    let (mut pred, mut pred_new, mut next_max, mut y) =
        (Vec::new(), Vec::new(), Vec::new(), Vec::new());
    let mut n = 0usize;
    'rounds: for _ in 0..schedule.rounds {
        for _ in 0..schedule.episodes_per_round {
            explore_episode(
                plant,
                encoder,
                &*learner,
                schedule.epsilon,
                schedule.max_steps_learn,
                rng,
                &mut data,
                &mut scratch,
            );
        }
        out.rounds.push(RoundRecord {
            episodes: data.n_episodes() as u64,
            transitions: data.len() as u64,
        });
        pred.resize(data.len(), 0.0);
        learner.values(&data.features, &mut pred);
        for _ in 0..schedule.iterations_per_round {
            n += 1;
            targets(&*learner, &data, schedule.discount, &mut next_max, &mut y);
            let mut finite = y.iter().all(|v| v.is_finite());
            if finite {
                learner.fit(&data.features, &y);
                pred_new.resize(data.len(), 0.0);
                learner.values(&data.features, &mut pred_new);
                // Every weight that a fit changes is active for some training input, so a
                // non-finite weight shows in that input's value.
                finite = pred_new.iter().all(|v| v.is_finite());
            }
            if !finite {
                out.diverged_at = Some(n as u32);
                out.iterations.push(IterationRecord {
                    n: n as u32,
                    bellman_residual: f64::NAN,
                });
                break 'rounds;
            }
            out.iterations.push(IterationRecord {
                n: n as u32,
                bellman_residual: bellman_residual(&pred_new, &pred),
            });
            std::mem::swap(&mut pred, &mut pred_new);
            let eval_point = n % schedule.eval_every == 0 || n == total;
            if eval_point && !eval_starts.is_empty() {
                out.evaluations.push(evaluate(
                    plant,
                    encoder,
                    &*learner,
                    eval_starts,
                    schedule.max_steps_test,
                    n as u32,
                    &mut scratch,
                ));
            }
        }
    }
    if let Some(at) = out.diverged_at {
        if !eval_starts.is_empty() {
            let at = at as usize;
            let mut points: Vec<usize> = (at.div_ceil(schedule.eval_every)
                ..=total / schedule.eval_every)
                .map(|k| k * schedule.eval_every)
                .filter(|&p| p >= at && p > 0)
                .collect();
            if total % schedule.eval_every != 0 {
                points.push(total);
            }
            for p in points {
                out.evaluations.push(diverged_evaluation(
                    p as u32,
                    eval_starts.len(),
                    schedule.max_steps_test,
                ));
            }
        }
    }
    out.data = data;
    out
}
