//! The batched mountain car step: blocks of lanes that stay in vector registers, grouped by the
//! branch of the hill they start on and by whether they may reach its kink within the step,
//! every lane doing the operations of [`Plant::step`] in its order (hence the same bits).

use nalgebra::Vector2;

use super::{Integrator, MountainCar, accel, accel_left, accel_right};
use crate::plant::{Plant, Step};

/// The number of episodes a block integrates together (on AVX2, eight vectors of four lanes:
/// more independent lanes hide more of the latency of each RK4 stage's chain of operations;
/// `docs/performance.md` compares the block sizes).
pub(super) const LANES: usize = 32;

/// The number of states that are grouped by branch at a time.
const CHUNK: usize = 512;

/// [`Plant::step_batch`] of the mountain car: on AVX2 when the CPU has it (detected at run
/// time), else on the baseline instruction set; one at a time with [`Integrator::PlainRk4`],
/// whose stages may each lie on a different branch, which the lanes do not model.
///
/// # Panics
/// If the three slices differ in length or an action index is out of range.
pub(super) fn step_batch(
    car: &MountainCar,
    states: &[Vector2<f64>],
    actions: &[usize],
    next: &mut [Step<2>],
) {
    check_batch(car, states, actions, next);
    if car.params.integrator == Integrator::PlainRk4 {
        for ((s, &a), out) in states.iter().zip(actions).zip(next.iter_mut()) {
            *out = car.step(s, a);
        }
        return;
    }
    #[cfg(target_arch = "x86_64")]
    if std::arch::is_x86_feature_detected!("avx2") {
        // SAFETY: the CPU supports AVX2, as checked just above.
        unsafe { step_batch_avx2(car, states, actions, next) };
        return;
    }
    step_batch_portable(car, states, actions, next);
}

/// The blocks on the baseline instruction set, the path of machines without AVX2.
fn step_batch_portable(
    car: &MountainCar,
    states: &[Vector2<f64>],
    actions: &[usize],
    next: &mut [Step<2>],
) {
    // SAFETY: the array kernel runs on any CPU.
    unsafe { blocks::<Arrays, LANES>(car, states, actions, next) };
}

fn check_batch(car: &MountainCar, states: &[Vector2<f64>], actions: &[usize], next: &[Step<2>]) {
    assert_eq!(
        states.len(),
        actions.len(),
        "states and actions differ in length"
    );
    assert_eq!(states.len(), next.len(), "states and next differ in length");
    assert!(
        actions.iter().all(|&a| a < car.params.forces.len()),
        "an action index is out of range"
    );
}

/// The blocks compiled for AVX2 (four lanes per instruction instead of two).
///
/// Division, square root, multiplication and addition are correctly rounded whatever the
/// instruction set, and no operation is fused, so the results are the same bits as the baseline
/// build's.
///
/// # Safety
/// The CPU must support AVX2.
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2")]
unsafe fn step_batch_avx2(
    car: &MountainCar,
    states: &[Vector2<f64>],
    actions: &[usize],
    next: &mut [Step<2>],
) {
    // SAFETY: the CPU supports AVX2 (this function's precondition), the kernel's only one.
    unsafe { blocks::<super::avx2::Avx2, LANES>(car, states, actions, next) };
}

/// The blocks of `B` lanes: each chunk's states are grouped by branch and by [`may_cross`]
/// first, and a block whose lanes all start a sub-step on one branch evaluates that branch
/// alone.
///
/// # Safety
/// The CPU must support the instruction set of the kernel `Kr` ([`Arrays`] runs anywhere).
#[inline(always)]
unsafe fn blocks<Kr: Kernel<B>, const B: usize>(
    car: &MountainCar,
    states: &[Vector2<f64>],
    actions: &[usize],
    next: &mut [Step<2>],
) {
    let p = &car.params;
    let chunks = states
        .chunks(CHUNK)
        .zip(actions.chunks(CHUNK))
        .zip(next.chunks_mut(CHUNK));
    for ((s, a), out) in chunks {
        let n = s.len();
        // The order in which the lanes are filled (CHUNK ≤ 2^16): from the front the starts on
        // the left branch that cannot reach x = 0 within the step, then those that may, then
        // those on the right branch that may, then the rest. A lane that crosses makes its
        // block mixed for the rest of the step, so the lanes that may cross share blocks.
        let mut class = [0u8; CHUNK];
        let mut counts = [0usize; 4];
        for (c, (st, &ai)) in class.iter_mut().zip(s.iter().zip(a)) {
            let near = may_cross(p, st[0], st[1], p.forces[ai] / p.mass);
            *c = match (st[0] > 0.0, near) {
                (false, false) => 0,
                (false, true) => 1,
                (true, true) => 2,
                (true, false) => 3,
            };
            counts[usize::from(*c)] += 1;
        }
        let mut next_slot = [0, counts[0], counts[0] + counts[1], n - counts[3]];
        let mut order = [0u16; CHUNK];
        for (i, &c) in class[..n].iter().enumerate() {
            let slot = &mut next_slot[usize::from(c)];
            order[*slot] = i as u16;
            *slot += 1;
        }
        for block in order[..n].chunks(B) {
            // A short block is padded with copies of its first lane, whose results are
            // dropped: lanes are independent.
            let first = block[0] as usize;
            let mut x = [s[first][0]; B];
            let mut v = [s[first][1]; B];
            let mut fm = [p.forces[a[first]] / p.mass; B];
            for (j, &i) in block.iter().enumerate() {
                let i = i as usize;
                x[j] = s[i][0];
                v[j] = s[i][1];
                fm[j] = p.forces[a[i]] / p.mass;
            }
            // SAFETY: as this function's.
            unsafe { lanes::<Kr, B>(car, &mut x, &mut v, &fm) };
            for (j, &i) in block.iter().enumerate() {
                let status = car.status_of(x[j], v[j]);
                out[i as usize] = Step {
                    next_state: Vector2::new(x[j], v[j]),
                    reward: p.rewards.of(status),
                    status,
                };
            }
        }
    }
}

/// Whether a car at (x, ẋ) under `fm` (force per mass) may reach x = 0 within one control
/// step: its distance to x = 0 is at most the step's travel towards it at its velocity plus
/// half a bound of the acceleration (|F|/m + g + ẋ², the magnitudes of the field's terms)
/// times dt². Only the grouping of lanes depends on it, never a result.
#[inline(always)]
fn may_cross(p: &super::MountainCarParams, x: f64, xdot: f64, fm: f64) -> bool {
    let towards = if x > 0.0 { -xdot } else { xdot };
    let dt = p.dt;
    let reach = towards.max(0.0) * dt + 0.5 * (fm.abs() + p.gravity + xdot * xdot) * dt * dt;
    x.abs() <= reach
}

/// All sub-steps of one control step for a block of lanes.
///
/// # Safety
/// The CPU must support the instruction set of the kernel `Kr`.
#[inline(always)]
unsafe fn lanes<Kr: Kernel<B>, const B: usize>(
    car: &MountainCar,
    x: &mut [f64; B],
    v: &mut [f64; B],
    fm: &[f64; B],
) {
    let g = car.params.gravity;
    let h = car.params.dt / car.params.n_substeps as f64;
    for _ in 0..car.params.n_substeps {
        let n_right = x.iter().filter(|&&x0| x0 > 0.0).count();
        // The branch of a lane is that of its sub-step's start (the right one for x > 0):
        // with every lane on one branch, the other branch's field is not computed.
        // SAFETY: as this function's.
        let (mut nx, mut nv) = unsafe {
            if n_right == 0 {
                Kr::rk4::<LEFT>(x, v, x, fm, g, h)
            } else if n_right == B {
                Kr::rk4::<RIGHT>(x, v, x, fm, g, h)
            } else {
                Kr::rk4::<MIXED>(x, v, x, fm, g, h)
            }
        };
        let mut redo = false;
        for i in 0..B {
            redo |= crosses(x[i], nx[i]);
        }
        if redo {
            for i in 0..B {
                if crosses(x[i], nx[i]) {
                    let s = car.substep(&Vector2::new(x[i], v[i]), h, fm[i]);
                    nx[i] = s[0];
                    nv[i] = s[1];
                }
            }
        }
        *x = nx;
        *v = nv;
    }
}

/// One RK4 sub-step for a block of `B` lanes on one instruction set (see [`rk4_lanes`] for the
/// arguments).
pub(super) trait Kernel<const B: usize> {
    /// # Safety
    /// The CPU must support the kernel's instruction set.
    unsafe fn rk4<const MODE: u8>(
        x: &[f64; B],
        v: &[f64; B],
        x0: &[f64; B],
        fm: &[f64; B],
        g: f64,
        h: f64,
    ) -> ([f64; B], [f64; B]);
}

/// The kernel of plain arrays, which the compiler vectorises for the baseline instruction set.
struct Arrays;

impl<const B: usize> Kernel<B> for Arrays {
    #[inline(always)]
    unsafe fn rk4<const MODE: u8>(
        x: &[f64; B],
        v: &[f64; B],
        x0: &[f64; B],
        fm: &[f64; B],
        g: f64,
        h: f64,
    ) -> ([f64; B], [f64; B]) {
        rk4_lanes::<B, MODE>(x, v, x0, fm, g, h)
    }
}

/// Which field a block of lanes evaluates: every lane on the left branch, every lane on the
/// right one, or each on its own (both computed, selected per lane).
pub(super) const LEFT: u8 = 0;
/// See [`LEFT`].
pub(super) const RIGHT: u8 = 1;
/// See [`LEFT`].
pub(super) const MIXED: u8 = 2;

/// One RK4 sub-step of length `h` for a block of lanes from (x, v), each lane on the branch of
/// `x0` (the right one for x0 > 0) as `MODE` says: the stages of `rk4_step` term for term, the
/// weighted sum of the stages accumulated as they come, in its order ((k1 + 2k2) + 2k3) + k4.
#[inline(always)]
fn rk4_lanes<const B: usize, const MODE: u8>(
    x: &[f64; B],
    v: &[f64; B],
    x0: &[f64; B],
    fm: &[f64; B],
    g: f64,
    h: f64,
) -> ([f64; B], [f64; B]) {
    let h2 = h / 2.0;
    let h6 = h / 6.0;
    // The state's derivative is (v, a): k1 = (v, k1a), k2 = (sv after stage 1, k2a), ...
    let k1a = field::<B, MODE>(x, v, x0, fm, g);
    let mut ax = *v;
    let mut av = k1a;
    let mut sx = [0.0; B];
    let mut sv = [0.0; B];
    for i in 0..B {
        sx[i] = x[i] + v[i] * h2;
        sv[i] = v[i] + k1a[i] * h2;
    }
    let k2a = field::<B, MODE>(&sx, &sv, x0, fm, g);
    for i in 0..B {
        ax[i] += sv[i] * 2.0;
        av[i] += k2a[i] * 2.0;
        sx[i] = x[i] + sv[i] * h2;
        sv[i] = v[i] + k2a[i] * h2;
    }
    let k3a = field::<B, MODE>(&sx, &sv, x0, fm, g);
    for i in 0..B {
        ax[i] += sv[i] * 2.0;
        av[i] += k3a[i] * 2.0;
        sx[i] = x[i] + sv[i] * h;
        sv[i] = v[i] + k3a[i] * h;
    }
    let k4a = field::<B, MODE>(&sx, &sv, x0, fm, g);
    let mut nx = [0.0; B];
    let mut nv = [0.0; B];
    for i in 0..B {
        nx[i] = x[i] + (ax[i] + sv[i]) * h6;
        nv[i] = v[i] + (av[i] + k4a[i]) * h6;
    }
    (nx, nv)
}

/// ẍ for a block of lanes at (x, v), each on the branch of its sub-step's start `x0` (the right
/// one for x0 > 0): with `MODE` [`MIXED`] computed on both branches and selected per lane
/// without branching, else on the one branch that every lane lies on.
#[inline(always)]
fn field<const B: usize, const MODE: u8>(
    x: &[f64; B],
    v: &[f64; B],
    x0: &[f64; B],
    fm: &[f64; B],
    g: f64,
) -> [f64; B] {
    let mut a = [0.0; B];
    for i in 0..B {
        let (num, den) = match MODE {
            LEFT => accel_left(x[i], v[i], fm[i], g),
            RIGHT => accel_right(x[i], v[i], fm[i], g),
            _ => {
                let (nl, dl) = accel_left(x[i], v[i], fm[i], g);
                let (nr, dr) = accel_right(x[i], v[i], fm[i], g);
                // A bitwise select (all ones on the right branch): exact, and vectorisable.
                let mask = 0u64.wrapping_sub(u64::from(x0[i] > 0.0));
                (
                    f64::from_bits((nr.to_bits() & mask) | (nl.to_bits() & !mask)),
                    f64::from_bits((dr.to_bits() & mask) | (dl.to_bits() & !mask)),
                )
            }
        };
        a[i] = accel(num, den);
    }
    a
}

/// Whether a lane's sub-step from `x` to `x_end` must be redone by the scalar split: it starts
/// on x = 0 or ends on the other branch (exactly the cases in which `substep` splits).
#[inline(always)]
fn crosses(x: f64, x_end: f64) -> bool {
    x == 0.0 || (x < 0.0 && x_end >= 0.0) || (x > 0.0 && x_end < 0.0)
}
#[cfg(test)]
mod tests {
    use rand::{Rng, SeedableRng};
    use rand_chacha::ChaCha8Rng;

    use super::*;
    use crate::Status;

    /// Steps `states` one at a time and through every instruction set's path of the CPU (the
    /// portable one always), asserts that they agree bit for bit, and returns the steps.
    #[track_caller]
    fn check(car: &MountainCar, states: &[Vector2<f64>], actions: &[usize]) -> Vec<Step<2>> {
        let expected: Vec<Step<2>> = states
            .iter()
            .zip(actions)
            .map(|(s, &a)| car.step(s, a))
            .collect();
        let mut paths: Vec<(&str, Vec<Step<2>>)> = Vec::new();
        let mut portable = expected.clone();
        step_batch_portable(car, states, actions, &mut portable);
        paths.push(("portable", portable));
        #[cfg(target_arch = "x86_64")]
        if std::arch::is_x86_feature_detected!("avx2") {
            let mut avx2 = expected.clone();
            // SAFETY: the CPU supports AVX2, as checked just above.
            unsafe { step_batch_avx2(car, states, actions, &mut avx2) };
            paths.push(("avx2", avx2));
        }
        let bits = |s: &Step<2>| {
            let x = &s.next_state;
            (x[0].to_bits(), x[1].to_bits(), s.status, s.reward.to_bits())
        };
        for (name, got) in &paths {
            for (k, (e, b)) in expected.iter().zip(got).enumerate() {
                assert_eq!(bits(e), bits(b), "{name}, lane {k} from {:?}", states[k]);
            }
        }
        expected
    }

    #[test]
    fn every_path_is_bit_identical_to_one_at_a_time_stepping_along_episodes() {
        let car = MountainCar::paper();
        let mut rng = ChaCha8Rng::seed_from_u64(12);
        // A third of the draws start close to the kink, where sub-steps cross it.
        let draw = |rng: &mut ChaCha8Rng| {
            let (x, v) = (rng.random_range(-2.0..2.0), rng.random_range(-5.0..5.0));
            if rng.random::<f64>() < 0.3 {
                Vector2::new(x * 0.01, v * 0.2)
            } else {
                Vector2::new(x, v)
            }
        };
        // 1003 lanes: full chunks and blocks, and a remainder of three.
        let mut states: Vec<Vector2<f64>> = (0..1003).map(|_| draw(&mut rng)).collect();
        let mut crossings = 0;
        for _ in 0..30 {
            let actions: Vec<usize> = states.iter().map(|_| rng.random_range(0..2)).collect();
            let steps = check(&car, &states, &actions);
            for (s, e) in states.iter_mut().zip(&steps) {
                crossings += usize::from((s[0] < 0.0) != (e.next_state[0] < 0.0));
                // Episodes that end restart from fresh states.
                *s = if e.status == Status::Continuing {
                    e.next_state
                } else {
                    draw(&mut rng)
                };
            }
        }
        assert!(crossings > 100, "only {crossings} steps crossed x = 0");
    }

    #[test]
    fn every_path_on_every_batch_shape_is_bit_identical() {
        // Batches that are empty, shorter than a block, a block and one more, a chunk and one
        // more; states all left of the kink (blocks of the left's field alone), all right of it,
        // and on both sides (mixed blocks, and crossings).
        let car = MountainCar::paper();
        for n in [0, 1, 5, 31, 32, 33, 100, 512, 513, 1100] {
            for xs in [-1.2..-0.3, 0.3..0.9, -1.2..0.9] {
                let mut rng = ChaCha8Rng::seed_from_u64(n as u64);
                let states: Vec<Vector2<f64>> = (0..n)
                    .map(|_| {
                        Vector2::new(rng.random_range(xs.clone()), rng.random_range(-2.0..2.0))
                    })
                    .collect();
                let actions: Vec<usize> = (0..n).map(|_| rng.random_range(0..2)).collect();
                check(&car, &states, &actions);
            }
        }
    }
}
