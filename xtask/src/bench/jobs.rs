//! The operations that the plant and tile-coding figures repeat (P5, the encoder).

use std::hint::black_box;

use fqi_plants::{Acrobot, MountainCar, Plant, Status, Step};
use nalgebra::{SVector, Vector2};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

use super::LANES;
use super::clock::Job;
use super::data::Problem;

/// States per call of the encoding jobs.
const ENCODED_STATES: usize = 4096;

/// `encode_base` of the first [`ENCODED_STATES`] states of `p` (consecutive episode states,
/// cache-resident like a state just stepped to), per state.
pub(super) fn encode_job(p: &Problem) -> Job<'_> {
    let mut out = vec![0u32; p.layout.n_grids()];
    let d = p.layout.dim();
    let states = &p.states[..ENCODED_STATES.min(p.len()) * d];
    Job::new(states.len() / d, move || {
        let mut sum = 0u32;
        for state in states.chunks_exact(d) {
            p.layout.encode_base(black_box(state), &mut out);
            sum = sum.wrapping_add(out[0]);
        }
        black_box(sum);
    })
}

/// Steps per call of the one-at-a-time plant jobs.
const CHAINED_STEPS: usize = 100_000;

/// Non-goal start states of `plant`, drawn from a ChaCha8 stream: the restarts of the chained
/// and batched episodes (a power of two of them, cycled).
pub(super) fn starts<P: Plant<D>, const D: usize>(plant: &P) -> Vec<SVector<f64, D>> {
    let mut rng = ChaCha8Rng::seed_from_u64(7);
    std::iter::repeat_with(|| plant.sample_start(&mut rng))
        .filter(|s| !plant.is_goal(s))
        .take(1024)
        .collect()
}

/// One episode after another: each step starts from the previous step's state; a terminal step
/// or the step limit restarts from the next start state.
pub(super) fn chained_job<'a, P: Plant<D> + 'a, const D: usize>(
    plant: P,
    max_steps: usize,
    policy: impl Fn(&SVector<f64, D>, usize) -> usize + 'a,
) -> Job<'a> {
    let starts = starts(&plant);
    let (mut state, mut k, mut t, mut restart) = (starts[0], 0usize, 0usize, 1usize);
    Job::new(CHAINED_STEPS, move || {
        for _ in 0..CHAINED_STEPS {
            let step = plant.step(black_box(&state), policy(&state, k));
            k = k.wrapping_add(1);
            t += 1;
            if step.status.is_terminal() || t == max_steps {
                state = starts[restart % starts.len()];
                restart += 1;
                t = 0;
            } else {
                state = step.next_state;
            }
        }
        black_box(&state);
    })
}

/// 4096 uniformly random actions below `n`, cycled by the acrobot's policy.
pub(super) fn random_actions(n: usize) -> Vec<usize> {
    let mut rng = ChaCha8Rng::seed_from_u64(11);
    (0..4096).map(|_| rng.random_range(0..n)).collect()
}

pub(super) fn acrobot_job() -> Job<'static> {
    let actions = random_actions(3);
    chained_job(Acrobot::paper(), 1000, move |_, k| {
        actions[k % actions.len()]
    })
}

/// The mountain car's energy-pumping policy: push along the velocity.
pub(super) fn pump(s: &Vector2<f64>) -> usize {
    usize::from(s[1] >= 0.0)
}

pub(super) fn mountain_car_job() -> Job<'static> {
    chained_job(MountainCar::paper(), 300, |s, _| pump(s))
}

/// [`LANES`] episodes at once through `step_batch`: after each batch, every lane takes its next state, or restarts when its episode is
/// over.
pub(super) fn mountain_car_batched_job() -> Job<'static> {
    const BATCHES: usize = 100;
    let plant = MountainCar::paper();
    let starts = starts(&plant);
    let mut states: Vec<Vector2<f64>> = starts.iter().cycle().take(LANES).copied().collect();
    let mut actions: Vec<usize> = states.iter().map(pump).collect();
    let mut t = vec![0usize; LANES];
    let mut restart = LANES;
    let mut next = vec![
        Step {
            next_state: Vector2::zeros(),
            reward: 0.0,
            status: Status::Continuing,
        };
        LANES
    ];
    Job::new(LANES * BATCHES, move || {
        for _ in 0..BATCHES {
            plant.step_batch(black_box(&states), &actions, &mut next);
            for i in 0..LANES {
                t[i] += 1;
                if next[i].status.is_terminal() || t[i] == 300 {
                    states[i] = starts[restart % starts.len()];
                    restart += 1;
                    t[i] = 0;
                } else {
                    states[i] = next[i].next_state;
                }
                actions[i] = pump(&states[i]);
            }
        }
        black_box(&states);
    })
}
