//! Evaluation of the greedy policy on the run's fixed test starts (model.md §5.4), with the
//! previous evaluation's trajectories replayed: a plant's step is pure, so where the greedy action
//! at a stored state is the stored action, the stored next state is the one the plant would give,
//! and the records are those of stepping every episode, bit for bit.

use fqi_plants::{Plant, Status};
use nalgebra::SVector;

use crate::approximator::ActionValues;
use crate::result::EvaluationRecord;
use crate::score::{blank_step, scored_episodes};
use crate::seeds;

/// Most bytes of stored steps per run (next state and action). A mountain-car evaluation needs
/// 6 MB at most (1,000 episodes of 300 steps), an acrobot one 36 MB, of which this stores what
/// the episodes, which advance together, step first (about their first 233 steps each).
pub(crate) const REPLAY_BUDGET_BYTES: usize = 8 << 20;

/// One test episode's stored steps: the action of step t + 1 and its next state s_{t+1}.
#[derive(Debug, Clone, Default)]
struct Trace<const D: usize> {
    actions: Vec<u32>,
    next: Vec<SVector<f64, D>>,
    /// The status after the last stored step (terminal only there).
    last: Option<Status>,
}

/// The trajectories of a run's last evaluation, one per test start that is not a goal state.
#[derive(Debug, Clone)]
pub(crate) struct Replay<const D: usize> {
    traces: Vec<Trace<D>>,
    /// Steps stored in all traces together.
    stored: usize,
    /// Most steps stored, from [`REPLAY_BUDGET_BYTES`].
    capacity: usize,
    /// The test steps so far.
    steps: TestSteps,
}

/// The test steps of a run's evaluations, by how they were taken.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct TestSteps {
    /// Steps taken by the plant.
    pub stepped: u64,
    /// Steps replayed from the previous evaluation's trajectories.
    pub replayed: u64,
}

impl<const D: usize> Replay<D> {
    /// An empty store for `budget_bytes` of steps.
    pub(crate) fn new(budget_bytes: usize) -> Self {
        let per_step = std::mem::size_of::<SVector<f64, D>>() + std::mem::size_of::<u32>();
        Self {
            traces: Vec::new(),
            stored: 0,
            capacity: budget_bytes / per_step,
            steps: TestSteps::default(),
        }
    }

    /// The test steps of the evaluations so far.
    pub(crate) fn counts(&self) -> TestSteps {
        self.steps
    }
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

/// Runs the greedy policy of `q` (ties to the lowest action) from every start with the test step
/// limit, all episodes together so that the plant can step them in lanes (model.md §8 P5),
/// replaying the steps of `replay` where the policy agrees with them and storing what it steps.
///
/// `replay` must come from evaluations of the same plant from the same `starts`.
pub(crate) fn evaluate<const D: usize, P: Plant<D>, Q: ActionValues>(
    plant: &P,
    q: &Q,
    starts: &[SVector<f64, D>],
    max_steps: usize,
    n: u32,
    replay: &mut Replay<D>,
) -> EvaluationRecord {
    let goal_starts = starts.iter().filter(|s| plant.is_goal(s)).count() as u64;
    // The successes (goal starts included, in 0 steps) and the steps of the successful episodes.
    let (mut successes, mut steps) = (goal_starts, 0u64);
    // The running episodes: their current state and lane (index into the traces).
    let mut states: Vec<SVector<f64, D>> = starts
        .iter()
        .filter(|s| !plant.is_goal(s))
        .copied()
        .collect();
    let mut lanes: Vec<usize> = (0..states.len()).collect();
    let k = lanes.len();
    if replay.traces.len() != k {
        replay.traces = vec![Trace::default(); k];
        replay.stored = 0;
    }
    // Per running episode, this step's outcome; the episodes to step, with their positions.
    let mut outcome: Vec<(SVector<f64, D>, Status)> = Vec::with_capacity(k);
    let mut to_step: Vec<usize> = Vec::with_capacity(k);
    let mut batch_states: Vec<SVector<f64, D>> = Vec::with_capacity(k);
    let mut batch_actions: Vec<usize> = Vec::with_capacity(k);
    let mut actions = vec![0usize; k];
    let mut stepped = vec![blank_step::<D>(); k];
    for t in 1..=max_steps {
        if lanes.is_empty() {
            break;
        }
        outcome.clear();
        to_step.clear();
        batch_states.clear();
        batch_actions.clear();
        q.greedy_actions(&states, &mut actions[..states.len()]);
        for (j, ((&lane, s), &action)) in lanes.iter().zip(&states).zip(&actions).enumerate() {
            // Step t is stored at index t − 1. A trace is cut where its episode parts from it
            // and grows only by the episode's own steps, so one that holds step t agrees with
            // the episode so far: where its action is this one, so is its next state.
            let trace = &mut replay.traces[lane];
            if trace.actions.get(t - 1) == Some(&(action as u32)) {
                let status = match trace.last {
                    Some(last) if trace.actions.len() == t => last,
                    _ => Status::Continuing,
                };
                outcome.push((trace.next[t - 1], status));
                continue;
            }
            if trace.actions.len() >= t {
                replay.stored -= trace.actions.len() - (t - 1);
                trace.actions.truncate(t - 1);
                trace.next.truncate(t - 1);
                trace.last = None;
            }
            to_step.push(j);
            batch_states.push(*s);
            batch_actions.push(action);
            // A placeholder, filled in from the batch below.
            outcome.push((*s, Status::Continuing));
        }
        let k = to_step.len();
        if k > 0 {
            plant.step_batch(&batch_states, &batch_actions, &mut stepped[..k]);
        }
        replay.steps.stepped += k as u64;
        replay.steps.replayed += (outcome.len() - k) as u64;
        for ((&j, step), &action) in to_step.iter().zip(&stepped[..k]).zip(&batch_actions) {
            outcome[j] = (step.next_state, step.status);
            // Stored while the budget lasts, and only onto a trace that holds every earlier step.
            let trace = &mut replay.traces[lanes[j]];
            if trace.actions.len() == t - 1 && replay.stored < replay.capacity {
                trace.actions.push(action as u32);
                trace.next.push(step.next_state);
                trace.last = Some(step.status);
                replay.stored += 1;
            }
        }
        let mut kept = 0;
        for j in 0..outcome.len() {
            match outcome[j] {
                (_, Status::Goal) => {
                    successes += 1;
                    steps += t as u64;
                }
                (_, Status::Failure) => {}
                (next, Status::Continuing) => {
                    lanes[kept] = lanes[j];
                    states[kept] = next;
                    kept += 1;
                }
            }
        }
        lanes.truncate(kept);
        states.truncate(kept);
    }
    evaluation_record(n, starts.len(), goal_starts, successes, steps, max_steps)
}

/// The record of an evaluation with a score (model.md §5.12): every episode stepped (no replay),
/// with its discounted return; the counts as [`evaluate`]'s, and J, the mean return.
pub(crate) fn evaluate_scored<const D: usize, P: Plant<D>, Q: ActionValues>(
    plant: &P,
    q: &Q,
    starts: &[SVector<f64, D>],
    discount: f64,
    max_steps: usize,
    n: u32,
) -> EvaluationRecord {
    let episodes = scored_episodes(plant, q, starts, discount, max_steps);
    let goal_starts = starts.iter().filter(|s| plant.is_goal(s)).count() as u64;
    // The successes, the steps of the successful episodes and the sum of the returns.
    let (mut successes, mut steps, mut sum) = (0u64, 0u64, 0.0);
    for e in &episodes {
        sum += e.discounted_return;
        if e.status == Status::Goal {
            successes += 1;
            steps += e.steps as u64;
        }
    }
    let record = evaluation_record(n, starts.len(), goal_starts, successes, steps, max_steps);
    EvaluationRecord {
        mean_discounted_return: Some(sum / starts.len() as f64),
        ..record
    }
}

/// The records of the evaluation points from iteration `diverged_at` on, after a divergence
/// (model.md §5.5): every multiple of `eval_every` and the last iteration `n_iterations`, each
/// with success 0 (goal starts aside), no mean steps over successes and mean capped steps at the
/// limit.
pub(crate) fn records_after_divergence<const D: usize, P: Plant<D>>(
    plant: &P,
    starts: &[SVector<f64, D>],
    max_steps: usize,
    (diverged_at, eval_every, n_iterations): (u32, u32, u32),
) -> Vec<EvaluationRecord> {
    let mut points: Vec<u32> = (diverged_at.div_ceil(eval_every)..=n_iterations / eval_every)
        .map(|k| k * eval_every)
        .collect();
    if n_iterations % eval_every != 0 {
        points.push(n_iterations);
    }
    let goal_starts = starts.iter().filter(|s| plant.is_goal(s)).count() as u64;
    points
        .into_iter()
        .map(|p| evaluation_record(p, starts.len(), goal_starts, 0, 0, max_steps))
        .collect()
}

/// An evaluation's record from its counts: `goal_starts` of the `n_episodes` test starts are goal
/// states (successes in 0 steps, included in `successes`), and every other episode counts
/// `max_steps` steps in the capped means.
pub(crate) fn evaluation_record(
    n: u32,
    n_episodes: usize,
    goal_starts: u64,
    successes: u64,
    steps_success: u64,
    max_steps: usize,
) -> EvaluationRecord {
    let mean = |sum: u64, count: u64| {
        if count == 0 {
            f64::NAN
        } else {
            sum as f64 / count as f64
        }
    };
    let total = n_episodes as u64;
    let steps_capped = steps_success + (total - successes) * max_steps as u64;
    // A goal start adds a success and 0 steps: the other starts' means leave both out.
    let successes_non_goal = successes.saturating_sub(goal_starts);
    EvaluationRecord {
        n,
        success_rate: successes as f64 / total as f64,
        mean_steps_success: mean(steps_success, successes),
        mean_steps_capped: steps_capped as f64 / total as f64,
        goal_starts: Some(goal_starts as u32),
        mean_steps_success_non_goal: mean(steps_success, successes_non_goal),
        mean_steps_capped_non_goal: mean(steps_capped, total - goal_starts.min(total)),
        mean_discounted_return: None,
    }
}

#[cfg(test)]
mod tests {
    use fqi_cmac::{Learner, LearnerParams, QFunction};
    use fqi_plants::{Acrobot, AcrobotParams, MountainCar, MountainCarParams};
    use fqi_tiles::{Layout, LayoutParams};
    use rand::{Rng, SeedableRng};
    use rand_chacha::ChaCha8Rng;

    use super::*;
    use crate::Cmac;

    /// The LMS CMAC on `layout` with weights `w` (its readout is the sum of the active weights).
    fn cmac(layout: &Layout, w: &[f64]) -> Cmac {
        let params = LearnerParams::cmac().check().unwrap();
        let mut learner = Learner::for_layout(&params, layout).unwrap();
        learner.q_function_mut().weights_mut().copy_from_slice(w);
        Cmac::new(layout.clone(), learner).unwrap()
    }

    /// The record of an evaluation that steps one episode at a time with `Plant::step`, from the
    /// definition (model.md §5), sharing no code with [`evaluate`].
    fn one_at_a_time<const D: usize, P: Plant<D>>(
        plant: &P,
        layout: &Layout,
        q: &QFunction,
        starts: &[SVector<f64, D>],
        max_steps: usize,
    ) -> (u64, u64, u64) {
        let mut bases = vec![0u32; layout.n_grids()];
        let (mut goals, mut successes, mut steps) = (0u64, 0u64, 0u64);
        for start in starts {
            if plant.is_goal(start) {
                goals += 1;
                successes += 1;
                continue;
            }
            let mut s = *start;
            for t in 1..=max_steps {
                layout.encode_base(s.as_slice(), &mut bases);
                let step = plant.step(&s, q.greedy_action(&bases));
                match step.status {
                    Status::Goal => {
                        successes += 1;
                        steps += t as u64;
                        break;
                    }
                    Status::Failure => break,
                    Status::Continuing => s = step.next_state,
                }
            }
        }
        (goals, successes, steps)
    }

    fn expected(
        n: u32,
        k: usize,
        max_steps: usize,
        (goals, successes, steps): (u64, u64, u64),
    ) -> EvaluationRecord {
        evaluation_record(n, k, goals, successes, steps, max_steps)
    }

    fn assert_same(a: &EvaluationRecord, b: &EvaluationRecord) {
        assert_eq!(a.n, b.n);
        assert_eq!(a.success_rate.to_bits(), b.success_rate.to_bits());
        assert_eq!(
            a.mean_steps_success.to_bits(),
            b.mean_steps_success.to_bits()
        );
        assert_eq!(a.mean_steps_capped.to_bits(), b.mean_steps_capped.to_bits());
        assert_eq!(a.goal_starts, b.goal_starts);
        assert_eq!(
            a.mean_steps_success_non_goal.to_bits(),
            b.mean_steps_success_non_goal.to_bits()
        );
        assert_eq!(
            a.mean_steps_capped_non_goal.to_bits(),
            b.mean_steps_capped_non_goal.to_bits()
        );
    }

    /// Evaluates `q` with `replay` and checks the record against one-at-a-time stepping.
    #[allow(clippy::too_many_arguments)]
    fn check_evaluation<const D: usize, P: Plant<D>>(
        plant: &P,
        q: &Cmac,
        starts: &[SVector<f64, D>],
        max_steps: usize,
        n: u32,
        replay: &mut Replay<D>,
    ) {
        let got = evaluate(plant, q, starts, max_steps, n, replay);
        let reference = one_at_a_time(plant, q.layout(), q.q_function(), starts, max_steps);
        assert_same(&got, &expected(n, starts.len(), max_steps, reference));
    }

    /// Mountain-car weights whose greedy policy pushes in the direction of motion (it reaches
    /// the goal from most starts), from the cells that a lattice of states falls in.
    fn pumping_weights(layout: &Layout) -> Vec<f64> {
        let mut w = vec![0.0; layout.n_features()];
        let mut bases = vec![0u32; layout.n_grids()];
        for i in 0..=80 {
            for j in 0..=80 {
                let (x, v) = (-2.0 + 0.05 * f64::from(i), -5.0 + 0.125 * f64::from(j));
                layout.encode_base(&[x, v], &mut bases);
                for &b in &bases {
                    w[b as usize] -= v;
                    w[b as usize + 1] += v;
                }
            }
        }
        w
    }

    /// A run of policies as an FQI run makes them: the pumping policy, then more and more noise
    /// on a few weights (the policy changes in some cells from one evaluation to the next), the
    /// same weights twice, and fully random weights (episodes that run to the limit).
    fn policy_sequence(layout: &Layout, rng: &mut ChaCha8Rng) -> Vec<Vec<f64>> {
        let base = pumping_weights(layout);
        let mut out = vec![base.clone(), base.clone()];
        let top = base.iter().fold(0.0f64, |m, v| m.max(v.abs()));
        let mut w = base;
        for scale in [0.1, 0.3, 1.0, 1.0, 3.0] {
            for _ in 0..w.len() / 20 {
                let i = rng.random_range(0..w.len());
                w[i] += scale * top * (rng.random::<f64>() - 0.5);
            }
            out.push(w.clone());
        }
        out.push(w.clone());
        out.push((0..w.len()).map(|_| rng.random::<f64>() - 0.5).collect());
        out.push(out[0].clone());
        out
    }

    fn mountain_car_setup(n_starts: usize) -> (MountainCar, Layout, Vec<SVector<f64, 2>>) {
        let plant = MountainCar::new(MountainCarParams::paper()).unwrap();
        let layout = LayoutParams::mountain_car().check().unwrap();
        let mut rng = ChaCha8Rng::seed_from_u64(5);
        let mut starts: Vec<SVector<f64, 2>> = (0..n_starts)
            .map(|_| plant.sample_start(&mut rng))
            .collect();
        // A start in the goal counts as a success at step 0 and has no trace.
        starts.insert(3, SVector::<f64, 2>::new(1.5, 0.0));
        (plant, layout, starts)
    }

    /// Evaluates each policy of the sequence with one replay store and checks every record
    /// against one-at-a-time stepping; returns the (stepped, replayed) counts per evaluation.
    fn check_sequence(budget_bytes: usize, n_starts: usize) -> Vec<(u64, u64)> {
        let (plant, layout, starts) = mountain_car_setup(n_starts);
        let mut rng = ChaCha8Rng::seed_from_u64(11);
        let mut replay = Replay::<2>::new(budget_bytes);
        let mut counts = Vec::new();
        let mut before = (0, 0);
        for (i, w) in policy_sequence(&layout, &mut rng).into_iter().enumerate() {
            let n = 10 * (i as u32 + 1);
            check_evaluation(&plant, &cmac(&layout, &w), &starts, 300, n, &mut replay);
            let now = replay.counts();
            counts.push((now.stepped - before.0, now.replayed - before.1));
            before = (now.stepped, now.replayed);
        }
        counts
    }

    /// The goal starts' count and the means over the other starts, against a list of episode
    /// lengths stepped one at a time here.
    #[test]
    fn goal_starts_are_counted_and_left_out_of_the_non_goal_means() {
        let (plant, layout, mut starts) = mountain_car_setup(60);
        // A second goal start (x ≥ 1), beside the one the setup inserts.
        starts.push(SVector::<f64, 2>::new(1.25, 0.5));
        let approximator = cmac(&layout, &pumping_weights(&layout));
        let q = approximator.q_function();
        let max_steps = 300;
        let mut bases = vec![0u32; layout.n_grids()];
        let got = evaluate(
            &plant,
            &approximator,
            &starts,
            max_steps,
            10,
            &mut Replay::<2>::new(0),
        );
        // Per start that is not a goal state: Some(steps) on success, None otherwise.
        let mut lengths: Vec<Option<usize>> = Vec::new();
        for start in starts.iter().filter(|s| !plant.is_goal(s)) {
            let mut s = *start;
            let mut length = None;
            for t in 1..=max_steps {
                layout.encode_base(s.as_slice(), &mut bases);
                let step = plant.step(&s, q.greedy_action(&bases));
                match step.status {
                    Status::Goal => {
                        length = Some(t);
                        break;
                    }
                    Status::Failure => break,
                    Status::Continuing => s = step.next_state,
                }
            }
            lengths.push(length);
        }
        assert_eq!(lengths.len(), starts.len() - 2);
        let successes: Vec<f64> = lengths.iter().flatten().map(|&t| t as f64).collect();
        assert!(!successes.is_empty() && successes.len() < lengths.len());
        let capped: f64 = lengths.iter().map(|l| l.unwrap_or(max_steps) as f64).sum();
        let sum: f64 = successes.iter().sum();
        assert_eq!(got.goal_starts, Some(2));
        approx::assert_relative_eq!(
            got.mean_steps_success_non_goal,
            sum / successes.len() as f64,
            max_relative = 1e-12
        );
        approx::assert_relative_eq!(
            got.mean_steps_capped_non_goal,
            capped / lengths.len() as f64,
            max_relative = 1e-12
        );
        // The paper's means count the two goal starts as successes in 0 steps.
        approx::assert_relative_eq!(
            got.mean_steps_success,
            sum / (successes.len() + 2) as f64,
            max_relative = 1e-12
        );
        approx::assert_relative_eq!(
            got.mean_steps_capped,
            capped / starts.len() as f64,
            max_relative = 1e-12
        );
    }

    #[test]
    fn replayed_evaluations_equal_one_at_a_time_stepping() {
        let counts = check_sequence(REPLAY_BUDGET_BYTES, 300);
        // The first evaluation steps everything; the same policy again steps nothing.
        assert_eq!(counts[0].1, 0);
        assert!(counts[0].0 > 0);
        assert_eq!(counts[1], (0, counts[0].0));
        // Small changes of the policy replay part of the previous trajectories.
        assert!(
            counts[2..7].iter().any(|c| c.0 > 0 && c.1 > 0),
            "{counts:?}"
        );
        // Unchanged weights after a change replay everything again.
        assert_eq!(counts[7].0, 0);
        // The random policy's episodes run longer than the pumping policy's.
        let total = |c: (u64, u64)| c.0 + c.1;
        assert!(total(counts[8]) > total(counts[0]), "{counts:?}");
    }

    #[test]
    fn no_budget_steps_everything_and_a_small_budget_gives_the_same_records() {
        let unlimited = check_sequence(REPLAY_BUDGET_BYTES, 120);
        let none = check_sequence(0, 120);
        let small = check_sequence(3_000 * 20, 120);
        for ((u, n), s) in unlimited.iter().zip(&none).zip(&small) {
            // Every evaluation steps the same number of steps in all.
            assert_eq!(u.0 + u.1, n.0 + n.1);
            assert_eq!(u.0 + u.1, s.0 + s.1);
            assert_eq!(n.1, 0);
            assert!(s.0 >= u.0);
        }
        assert!(small.iter().any(|s| s.1 > 0), "{small:?}");
    }

    #[test]
    fn acrobot_evaluations_replay_one_at_a_time_stepping() {
        let plant = Acrobot::new(AcrobotParams::paper()).unwrap();
        let layout = LayoutParams::acrobot().check().unwrap();
        let mut rng = ChaCha8Rng::seed_from_u64(3);
        let starts: Vec<SVector<f64, 4>> = (0..40).map(|_| plant.sample_start(&mut rng)).collect();
        let mut replay = Replay::<4>::new(REPLAY_BUDGET_BYTES);
        let mut w: Vec<f64> = (0..layout.n_features())
            .map(|_| rng.random::<f64>())
            .collect();
        let mut before = 0;
        for i in 0..4u32 {
            check_evaluation(&plant, &cmac(&layout, &w), &starts, 400, i, &mut replay);
            if i == 1 {
                assert_eq!(
                    replay.counts().stepped,
                    before,
                    "the same weights step nothing"
                );
            }
            before = replay.counts().stepped;
            if i >= 1 {
                for _ in 0..2_000 {
                    let j = rng.random_range(0..w.len());
                    w[j] = rng.random::<f64>();
                }
            }
        }
    }
}
