//! The mountain car (car on the hill) of Ernst, Geurts & Wehenkel (2005), SPEC §1.3.

use nalgebra::{SVector, Vector2};
use rand::Rng;
use serde::{Deserialize, Serialize};

use crate::error::{PlantsError, finite, non_negative, positive, substeps};
use crate::plant::{BoxDimension, Plant, Status, Step};
use crate::rk4::rk4_step;

/// The parameters of the [`MountainCar`], unchecked until [`MountainCarParams::check`] (or
/// [`MountainCar::new`]) accepts them.
///
/// The hill is fixed (SPEC §1.3): H(x) = x² + x for x < 0 and H(x) = x / √(1 + 5x²) for x ≥ 0.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct MountainCarParams {
    /// The car's mass m (paper: 1).
    pub mass: f64,
    /// The gravitational acceleration g (paper: 9.81), at least 0.
    pub gravity: f64,
    /// The forces of the actions, indexed by action (paper: −4 and +4).
    pub forces: [f64; 2],
    /// The control step in seconds (paper: 0.1).
    pub dt: f64,
    /// The number of equal RK4 sub-steps per control step, in 1..=[`MAX_SUBSTEPS`](crate::MAX_SUBSTEPS) (default 20, SPEC §1.3).
    pub n_substeps: usize,
    /// The position bound: |x| above it is a failure (paper: 2).
    pub x_limit: f64,
    /// The velocity bound: |ẋ| above it is a failure (paper: 5).
    pub velocity_limit: f64,
    /// The goal: x at or above it (paper: 1).
    pub goal_x: f64,
    /// The interval that start positions are drawn from uniformly, with ẋ = 0 (paper: [−0.5, 0.5]).
    pub start_x: [f64; 2],
    /// How each RK4 sub-step treats the jump of the dynamics at x = 0 (default
    /// [`Integrator::SplitAtZero`], SPEC §1.3). Left out of serialized parameters when it has its
    /// default, so configurations written before the field existed keep their bytes (and their
    /// configuration hashes).
    #[serde(default, skip_serializing_if = "Integrator::is_split_at_zero")]
    pub integrator: Integrator,
}

/// How the mountain car's RK4 sub-steps treat the jump of ẍ at x = 0 (H″ is 2 on the left
/// branch, 0 on the right).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum Integrator {
    /// Each sub-step is integrated on one branch's field and split where it crosses x = 0
    /// (SPEC §1.3: within 1e-6 of a tight-tolerance ODE solver with 20 sub-steps).
    #[default]
    SplitAtZero,
    /// Plain RK4 on the field with the jump: every stage evaluates the branch its own x lies
    /// on. Errs by up to 1e-2 per control step near x = 0 (20 sub-steps); kept for the
    /// ablation of the paper's unstated integrator, and for comparison.
    PlainRk4,
}

impl Integrator {
    /// Whether this is the default, [`Integrator::SplitAtZero`].
    pub fn is_split_at_zero(&self) -> bool {
        *self == Integrator::SplitAtZero
    }
}

impl MountainCarParams {
    /// The values of SPEC §1.3 (the paper's car on the hill, with 20 RK4 sub-steps per 0.1 s).
    pub fn paper() -> Self {
        Self {
            mass: 1.0,
            gravity: 9.81,
            forces: [-4.0, 4.0],
            dt: 0.1,
            n_substeps: 20,
            x_limit: 2.0,
            velocity_limit: 5.0,
            goal_x: 1.0,
            start_x: [-0.5, 0.5],
            integrator: Integrator::SplitAtZero,
        }
    }

    /// Validates the parameters.
    ///
    /// # Errors
    /// [`PlantsError::NonFinite`] for a NaN or infinite value, [`PlantsError::NonPositive`] for a
    /// mass, control step or bound that is not positive, [`PlantsError::Zero`] for zero
    /// sub-steps, [`PlantsError::OutOfRange`] for more than [`MAX_SUBSTEPS`](crate::MAX_SUBSTEPS)
    /// sub-steps, a negative gravity, a goal or a start interval outside the position
    /// bounds (or a start interval whose ends are swapped). Every error names the field.
    pub fn check(&self) -> Result<(), PlantsError> {
        positive("mass", self.mass)?;
        non_negative("gravity", self.gravity)?;
        finite("forces[0]", self.forces[0])?;
        finite("forces[1]", self.forces[1])?;
        positive("dt", self.dt)?;
        substeps("n_substeps", self.n_substeps)?;
        positive("x_limit", self.x_limit)?;
        positive("velocity_limit", self.velocity_limit)?;
        finite("goal_x", self.goal_x)?;
        let bounds = format!("(-{0}, {0}]", self.x_limit);
        if !(self.goal_x > -self.x_limit && self.goal_x <= self.x_limit) {
            return Err(PlantsError::OutOfRange {
                field: "goal_x",
                range: bounds,
                value: self.goal_x,
            });
        }
        let [lo, hi] = self.start_x;
        finite("start_x[0]", lo)?;
        finite("start_x[1]", hi)?;
        if !(lo >= -self.x_limit && lo <= self.x_limit) {
            return Err(PlantsError::OutOfRange {
                field: "start_x[0]",
                range: format!("[-{0}, {0}]", self.x_limit),
                value: lo,
            });
        }
        if !(hi >= lo && hi <= self.x_limit) {
            return Err(PlantsError::OutOfRange {
                field: "start_x[1]",
                range: format!("[{lo}, {}]", self.x_limit),
                value: hi,
            });
        }
        Ok(())
    }
}

/// Which branch of the hill a piece of trajectory is integrated on.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Side {
    /// x < 0: the parabola x² + x.
    Left,
    /// x ≥ 0: x / √(1 + 5x²).
    Right,
}

/// ẍ from a branch's numerator and denominator, as `num · (1/den)`: the reciprocal of the
/// denominator is computed while the numerator still waits for its square root, which shortens
/// the chain of dependent operations of the one-at-a-time step.
#[inline(always)]
fn accel(num: f64, den: f64) -> f64 {
    num * (1.0 / den)
}

/// ẍ on the left branch, extended smoothly to every x, as a numerator and a denominator:
/// with H′ = 2x + 1 and H″ = 2, ẍ = (F/m − g H′ − ẋ² H′ H″) / (1 + H′²), the three terms of SPEC
/// §1.3 over one denominator.
///
/// Both branches return (numerator, denominator) so that the lanes of
/// [`MountainCar::step_batch`] can select per lane and divide once; the scalar path divides the
/// same two numbers, which keeps the two paths bit-identical.
#[inline(always)]
fn accel_left(x: f64, xdot: f64, force_per_mass: f64, gravity: f64) -> (f64, f64) {
    let hp = 2.0 * x + 1.0;
    (
        force_per_mass - gravity * hp - xdot * xdot * hp * 2.0,
        1.0 + hp * hp,
    )
}

/// ẍ on the right branch, extended smoothly to every x, as a numerator and a denominator.
///
/// With s = 1 + 5x², H′ = s^(−3/2) and H″ = −15x s^(−5/2); multiplying the numerator and the
/// denominator of (F/m − g H′ − ẋ² H′ H″) / (1 + H′²) by s⁴ gives
/// ẍ = (F/m s⁴ − g s² √s + 15 x ẋ²) / (s⁴ + s): one square root and (after the caller's
/// division) one division, no `powf`.
#[inline(always)]
fn accel_right(x: f64, xdot: f64, force_per_mass: f64, gravity: f64) -> (f64, f64) {
    let s = 1.0 + 5.0 * x * x;
    let s2 = s * s;
    let s4 = s2 * s2;
    // The square root is the slowest link of the chain, so it enters last.
    (
        (force_per_mass * s4 + 15.0 * x * xdot * xdot) - gravity * s2 * s.sqrt(),
        s4 + s,
    )
}

/// The car on the hill: state (x, ẋ), actions F ∈ {−4, +4} (SPEC §1.3).
///
/// The right-hand side of the dynamics jumps at x = 0 (H″ is 2 on the left, 0 on the right). A
/// fixed-step RK4 that steps across the jump falls to low order, so each RK4 sub-step is
/// integrated on the field of one branch, extended smoothly across x = 0; when its end lands on
/// the other side, the crossing time is found by root finding (the Illinois variant of regula
/// falsi) on that branch's RK4 step, the piece up to the crossing is taken with that field and the
/// rest of the sub-step with the other branch's field. At x = 0 the branch is chosen by the
/// direction of motion (the sign of ẋ, or of ẍ when ẋ = 0).
///
/// After each step, in this order: failure if x < −2, x > 2 or |ẋ| > 5 (a non-finite state is
/// also a failure); else goal if x ≥ 1.
///
/// # References
/// - D. Ernst, P. Geurts and L. Wehenkel, "Tree-based batch mode reinforcement learning", JMLR 6,
///   2005, appendix (the car on the hill).
/// - A. W. Moore and C. G. Atkeson, "The parti-game algorithm for variable resolution
///   reinforcement learning in multidimensional state-spaces", Machine Learning 21, 1995.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct MountainCar {
    params: MountainCarParams,
}

/// The most pieces one sub-step is split into (each crossing of x = 0 adds one).
const MAX_PIECES: usize = 4;

impl MountainCar {
    /// The plant of SPEC §1.3 with the paper's values ([`MountainCarParams::paper`]).
    pub fn paper() -> Self {
        Self {
            params: MountainCarParams::paper(),
        }
    }

    /// A plant with the given parameters.
    ///
    /// # Errors
    /// Those of [`MountainCarParams::check`].
    pub fn new(params: MountainCarParams) -> Result<Self, PlantsError> {
        params.check()?;
        Ok(Self { params })
    }

    /// The validated parameters.
    pub fn params(&self) -> &MountainCarParams {
        &self.params
    }

    /// The hill's height H(x).
    pub fn height(x: f64) -> f64 {
        if x < 0.0 {
            x * x + x
        } else {
            x / (1.0 + 5.0 * x * x).sqrt()
        }
    }

    /// The time derivative (ẋ, ẍ) of the state under force `force`, on the branch that x lies
    /// on (x ≥ 0 is the right branch).
    pub fn derivative(&self, state: &Vector2<f64>, force: f64) -> Vector2<f64> {
        let side = if state[0] < 0.0 {
            Side::Left
        } else {
            Side::Right
        };
        self.field(side, force / self.params.mass)(state)
    }

    #[inline(always)]
    fn field(&self, side: Side, force_per_mass: f64) -> impl Fn(&Vector2<f64>) -> Vector2<f64> {
        let g = self.params.gravity;
        move |s: &Vector2<f64>| {
            let (num, den) = match side {
                Side::Left => accel_left(s[0], s[1], force_per_mass, g),
                Side::Right => accel_right(s[0], s[1], force_per_mass, g),
            };
            Vector2::new(s[1], accel(num, den))
        }
    }

    /// The branch that a piece starting at `s` moves on.
    #[inline(always)]
    fn side_of(&self, s: &Vector2<f64>, force_per_mass: f64) -> Side {
        let (x, xdot) = (s[0], s[1]);
        // The order of the tests sends NaN to the left branch, as the lanes of `step_batch` do.
        if x > 0.0 {
            Side::Right
        } else if x != 0.0 {
            Side::Left
        } else {
            // At x = 0, H′ = 1 on both branches; with ẋ = 0 the ẋ² H″ term vanishes too, so
            // either branch's ẍ gives the direction.
            let direction = if xdot != 0.0 {
                xdot
            } else {
                let (num, den) = accel_right(0.0, 0.0, force_per_mass, self.params.gravity);
                accel(num, den)
            };
            if direction < 0.0 {
                Side::Left
            } else {
                Side::Right
            }
        }
    }

    /// One RK4 sub-step of length `h`, split where it crosses x = 0.
    #[inline]
    pub(crate) fn substep(&self, s: &Vector2<f64>, h: f64, force_per_mass: f64) -> Vector2<f64> {
        let mut y = *s;
        let mut remaining = h;
        for piece in 0..MAX_PIECES {
            let side = self.side_of(&y, force_per_mass);
            let f = self.field(side, force_per_mass);
            let end = rk4_step(&f, &y, remaining);
            let crossed = match side {
                Side::Left => end[0] >= 0.0,
                Side::Right => end[0] < 0.0,
            };
            if !crossed || piece + 1 == MAX_PIECES || !end[0].is_finite() {
                return end;
            }
            let tau = crossing_time(&f, &y, remaining, end[0]);
            let mut at = rk4_step(&f, &y, tau);
            at[0] = 0.0;
            y = at;
            remaining -= tau;
            if remaining <= 0.0 {
                return y;
            }
        }
        y
    }

    /// The failure-then-goal test of SPEC §1.3 on a state reached by a step.
    #[inline(always)]
    pub(crate) fn status_of(&self, x: f64, xdot: f64) -> Status {
        let p = &self.params;
        // Written with negations so that NaN counts as a failure.
        if !(x >= -p.x_limit && x <= p.x_limit && xdot.abs() <= p.velocity_limit) {
            Status::Failure
        } else if x >= p.goal_x {
            Status::Goal
        } else {
            Status::Continuing
        }
    }

    /// Steps many episodes at once: `next[i]` is `self.step(&states[i], actions[i])`, bit for bit.
    ///
    /// The states are integrated in blocks of [`MountainCar::LANES`] lanes that
    /// stay in vector registers. Within each run of [`MountainCar::CHUNK`] states, those that
    /// start on the left branch (x ≤ 0, or NaN) are grouped before those on the right, so
    /// that most blocks lie on one branch: a sub-step whose lanes all start on one branch
    /// evaluates that branch's field alone (no square root on the left), a mixed one
    /// evaluates both and selects per lane without branching. The rare lane whose sub-step
    /// crosses x = 0 (or starts on it) is redone by the scalar split. Every path does the same
    /// floating-point operations in the same order for each lane, which is why the results
    /// are identical to one-at-a-time stepping. With [`Integrator::PlainRk4`] the states are
    /// stepped one at a time.
    ///
    /// On x86-64 the blocks run on AVX2 when the CPU has it (detected at run time), else on
    /// the baseline instruction set.
    ///
    /// # Panics
    /// If the three slices differ in length or an action index is out of range: callers size
    /// and validate them.
    pub fn step_batch(&self, states: &[Vector2<f64>], actions: &[usize], next: &mut [Step<2>]) {
        self.check_batch(states, actions, next);
        if self.params.integrator == Integrator::PlainRk4 {
            self.step_each(states, actions, next);
            return;
        }
        #[cfg(target_arch = "x86_64")]
        if std::arch::is_x86_feature_detected!("avx2") {
            // SAFETY: the CPU supports AVX2, as checked just above.
            unsafe { self.step_batch_avx2(states, actions, next) };
            return;
        }
        // SAFETY: the array kernel runs on any CPU.
        unsafe { self.step_batch_blocks::<Arrays, { Self::LANES }, true>(states, actions, next) };
    }

    /// [`MountainCar::step_batch`] on one instruction set whatever the CPU's best, so that
    /// tests check every path and benchmarks compare them: [`LanePath::Portable`] is the path
    /// of machines without AVX2. A path the CPU lacks falls back to the portable one.
    ///
    /// # Panics
    /// As [`MountainCar::step_batch`].
    #[doc(hidden)]
    pub fn step_batch_on(
        &self,
        path: LanePath,
        states: &[Vector2<f64>],
        actions: &[usize],
        next: &mut [Step<2>],
    ) {
        self.check_batch(states, actions, next);
        if self.params.integrator == Integrator::PlainRk4 {
            self.step_each(states, actions, next);
            return;
        }
        #[cfg(target_arch = "x86_64")]
        match path {
            LanePath::Avx2 if std::arch::is_x86_feature_detected!("avx2") => {
                // SAFETY: the CPU supports AVX2, as checked just above.
                unsafe { self.step_batch_avx2(states, actions, next) };
                return;
            }
            LanePath::Wide32Avx2 if std::arch::is_x86_feature_detected!("avx2") => {
                // SAFETY: the CPU supports AVX2, as checked just above.
                unsafe { self.step_batch_wide32_avx2(states, actions, next) };
                return;
            }
            _ => {}
        }
        // SAFETY: the array kernel runs on any CPU.
        unsafe {
            match path {
                LanePath::Wide32Avx2 => {
                    self.step_batch_blocks::<Arrays, 32, false>(states, actions, next)
                }
                _ => self.step_batch_blocks::<Arrays, { Self::LANES }, true>(states, actions, next),
            }
        }
    }

    /// [`MountainCar::step_batch`] on the baseline instruction set whatever the CPU
    /// ([`MountainCar::step_batch_on`] with [`LanePath::Portable`]).
    ///
    /// # Panics
    /// As [`MountainCar::step_batch`].
    #[doc(hidden)]
    pub fn step_batch_portable(
        &self,
        states: &[Vector2<f64>],
        actions: &[usize],
        next: &mut [Step<2>],
    ) {
        self.step_batch_on(LanePath::Portable, states, actions, next);
    }

    fn check_batch(&self, states: &[Vector2<f64>], actions: &[usize], next: &[Step<2>]) {
        assert_eq!(
            states.len(),
            actions.len(),
            "states and actions differ in length"
        );
        assert_eq!(states.len(), next.len(), "states and next differ in length");
        assert!(
            actions.iter().all(|&a| a < self.params.forces.len()),
            "an action index is out of range"
        );
    }

    /// One-at-a-time stepping of a batch: the path of [`Integrator::PlainRk4`], whose stages
    /// may each lie on a different branch, which the lanes do not model.
    fn step_each(&self, states: &[Vector2<f64>], actions: &[usize], next: &mut [Step<2>]) {
        for ((s, &a), out) in states.iter().zip(actions).zip(next.iter_mut()) {
            *out = self.step(s, a);
        }
    }

    /// [`MountainCar::step_batch`] compiled for AVX2 (four lanes per instruction instead of two).
    ///
    /// Division, square root, multiplication and addition are correctly rounded whatever the
    /// instruction set, and no operation is fused, so the results are the same bits as the
    /// baseline build's.
    ///
    /// # Safety
    /// The CPU must support AVX2.
    #[cfg(target_arch = "x86_64")]
    #[target_feature(enable = "avx2")]
    unsafe fn step_batch_avx2(
        &self,
        states: &[Vector2<f64>],
        actions: &[usize],
        next: &mut [Step<2>],
    ) {
        // SAFETY: as this function's.
        unsafe {
            self.step_batch_blocks::<simd::Avx2, { Self::LANES }, true>(states, actions, next)
        };
    }

    /// The batched step as it was before the blocks: 32 lanes, unsorted, both branches
    /// evaluated in every sub-step, on AVX2 (kept for the benchmark that compares the paths).
    ///
    /// # Safety
    /// The CPU must support AVX2.
    #[cfg(target_arch = "x86_64")]
    #[target_feature(enable = "avx2")]
    unsafe fn step_batch_wide32_avx2(
        &self,
        states: &[Vector2<f64>],
        actions: &[usize],
        next: &mut [Step<2>],
    ) {
        // SAFETY: the array kernel runs on any CPU.
        unsafe { self.step_batch_blocks::<Arrays, 32, false>(states, actions, next) };
    }

    /// The blocks of `B` lanes; with `SORT`, each chunk's states are grouped by branch first
    /// and a block whose lanes all start a sub-step on one branch evaluates that branch alone.
    ///
    /// # Safety
    /// The CPU must support the instruction set of the kernel `Kr` ([`Arrays`] runs anywhere).
    #[inline(always)]
    unsafe fn step_batch_blocks<Kr: Kernel<B>, const B: usize, const SORT: bool>(
        &self,
        states: &[Vector2<f64>],
        actions: &[usize],
        next: &mut [Step<2>],
    ) {
        let chunks = states
            .chunks(Self::CHUNK)
            .zip(actions.chunks(Self::CHUNK))
            .zip(next.chunks_mut(Self::CHUNK));
        for ((s, a), out) in chunks {
            let n = s.len();
            // The order in which the lanes are filled: left-branch starts from the front,
            // right-branch ones from the back (CHUNK ≤ 2^16).
            let mut order = [0u16; Self::CHUNK];
            if SORT {
                let (mut lo, mut hi) = (0, n);
                for (i, st) in s.iter().enumerate() {
                    if st[0] > 0.0 {
                        hi -= 1;
                        order[hi] = i as u16;
                    } else {
                        order[lo] = i as u16;
                        lo += 1;
                    }
                }
            } else {
                for (i, o) in order[..n].iter_mut().enumerate() {
                    *o = i as u16;
                }
            }
            for block in order[..n].chunks(B) {
                // A short block is padded with copies of its first lane, whose results are
                // dropped: lanes are independent.
                let first = block[0] as usize;
                let mut x = [s[first][0]; B];
                let mut v = [s[first][1]; B];
                let mut fm = [self.params.forces[a[first]] / self.params.mass; B];
                for (j, &i) in block.iter().enumerate() {
                    let i = i as usize;
                    x[j] = s[i][0];
                    v[j] = s[i][1];
                    fm[j] = self.params.forces[a[i]] / self.params.mass;
                }
                // SAFETY: as this function's.
                unsafe { self.lanes::<Kr, B, SORT>(&mut x, &mut v, &fm) };
                for (j, &i) in block.iter().enumerate() {
                    let status = self.status_of(x[j], v[j]);
                    out[i as usize] = Step {
                        next_state: Vector2::new(x[j], v[j]),
                        reward: status.reward(),
                        status,
                    };
                }
            }
        }
    }

    /// The number of episodes a block of [`MountainCar::step_batch`] integrates together (on
    /// AVX2, eight vectors of four lanes: the fastest of 8 to 64 lanes measured, as more
    /// independent lanes hide more of the latency of each RK4 stage's chain of operations).
    pub const LANES: usize = 32;

    /// The number of states that [`MountainCar::step_batch`] groups by branch at a time.
    pub const CHUNK: usize = 512;

    /// All sub-steps of one control step for a block of lanes.
    ///
    /// # Safety
    /// The CPU must support the instruction set of the kernel `Kr`.
    #[inline(always)]
    unsafe fn lanes<Kr: Kernel<B>, const B: usize, const UNIFORM: bool>(
        &self,
        x: &mut [f64; B],
        v: &mut [f64; B],
        fm: &[f64; B],
    ) {
        let g = self.params.gravity;
        let h = self.params.dt / self.params.n_substeps as f64;
        for _ in 0..self.params.n_substeps {
            let n_right = if UNIFORM {
                x.iter().filter(|&&x0| x0 > 0.0).count()
            } else {
                1
            };
            // The branch of a lane is that of its sub-step's start (the right one for x > 0):
            // with every lane on one branch, the other branch's field is not computed.
            // SAFETY: as this function's.
            let (mut nx, mut nv) = unsafe {
                if UNIFORM && n_right == 0 {
                    Kr::rk4::<LEFT>(x, v, x, fm, g, h)
                } else if UNIFORM && n_right == B {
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
                        let s = self.substep(&Vector2::new(x[i], v[i]), h, fm[i]);
                        nx[i] = s[0];
                        nv[i] = s[1];
                    }
                }
            }
            *x = nx;
            *v = nv;
        }
    }
}

/// The instruction set of a batched mountain car step ([`MountainCar::step_batch_on`]), for
/// tests and benchmarks; every path gives the same bits.
#[doc(hidden)]
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum LanePath {
    /// The baseline instruction set (SSE2 on x86-64).
    Portable,
    /// AVX2, blocks of [`MountainCar::LANES`] lanes grouped by branch.
    Avx2,
    /// AVX2, the former path: 32 unsorted lanes, both branches in every sub-step.
    Wide32Avx2,
}

/// One RK4 sub-step for a block of `B` lanes on one instruction set (see [`rk4_lanes`] for the
/// arguments).
trait Kernel<const B: usize> {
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

/// The kernel of plain arrays, which the compiler vectorises for the instruction set of its
/// caller (the baseline one, or AVX2 for the former 32-lane path).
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

/// The kernel written with `core::arch` vectors (AVX2's four lanes): the operations of
/// [`rk4_lanes`] and [`field`] in the same order, vector by vector. The compiler does not
/// vectorise the fully unrolled loops of a short block by itself (it emits scalar code), and
/// the 32-lane arrays whose loops it does vectorise go through the stack between the stages.
/// The vector types also keep the trait generic for a wider instruction set: an AVX-512 kernel
/// of this shape (8 lanes per vector, blocks of 16 to 32 lanes) measured no faster than AVX2
/// on Zen 4, which runs 512-bit operations in two halves, so it is not kept.
#[cfg(target_arch = "x86_64")]
mod simd {
    use std::arch::x86_64::{
        __m256d, _CMP_GT_OQ, _mm256_add_pd, _mm256_blendv_pd, _mm256_cmp_pd, _mm256_div_pd,
        _mm256_loadu_pd, _mm256_mul_pd, _mm256_set1_pd, _mm256_setzero_pd, _mm256_sqrt_pd,
        _mm256_storeu_pd, _mm256_sub_pd,
    };

    use super::{Kernel, LEFT, MIXED, RIGHT};

    /// AVX2 vectors per block.
    pub(super) const AVX2_VECTORS: usize = super::MountainCar::LANES / 4;
    /// A vector of f64 lanes. Every operation is the correctly rounded IEEE one, lane by lane
    /// (no fused multiply-add).
    ///
    /// # Safety
    /// Every method executes instructions of the vector's instruction set, which the CPU must
    /// support; `load` and `store` touch `N` values from the pointer.
    trait F64s: Copy {
        const N: usize;
        unsafe fn splat(x: f64) -> Self;
        unsafe fn load(p: *const f64) -> Self;
        unsafe fn store(self, p: *mut f64);
        unsafe fn add(self, o: Self) -> Self;
        unsafe fn sub(self, o: Self) -> Self;
        unsafe fn mul(self, o: Self) -> Self;
        unsafe fn div(self, o: Self) -> Self;
        unsafe fn sqrt(self) -> Self;
        /// `right` in the lanes where `x0 > 0` (ordered: NaN is not), else `left`.
        unsafe fn select_right(x0: Self, right: Self, left: Self) -> Self;
    }

    impl F64s for __m256d {
        const N: usize = 4;
        #[inline(always)]
        unsafe fn splat(x: f64) -> Self {
            unsafe { _mm256_set1_pd(x) }
        }
        #[inline(always)]
        unsafe fn load(p: *const f64) -> Self {
            unsafe { _mm256_loadu_pd(p) }
        }
        #[inline(always)]
        unsafe fn store(self, p: *mut f64) {
            unsafe { _mm256_storeu_pd(p, self) }
        }
        #[inline(always)]
        unsafe fn add(self, o: Self) -> Self {
            unsafe { _mm256_add_pd(self, o) }
        }
        #[inline(always)]
        unsafe fn sub(self, o: Self) -> Self {
            unsafe { _mm256_sub_pd(self, o) }
        }
        #[inline(always)]
        unsafe fn mul(self, o: Self) -> Self {
            unsafe { _mm256_mul_pd(self, o) }
        }
        #[inline(always)]
        unsafe fn div(self, o: Self) -> Self {
            unsafe { _mm256_div_pd(self, o) }
        }
        #[inline(always)]
        unsafe fn sqrt(self) -> Self {
            unsafe { _mm256_sqrt_pd(self) }
        }
        #[inline(always)]
        unsafe fn select_right(x0: Self, right: Self, left: Self) -> Self {
            unsafe {
                let m = _mm256_cmp_pd::<_CMP_GT_OQ>(x0, _mm256_setzero_pd());
                _mm256_blendv_pd(left, right, m)
            }
        }
    }

    /// The AVX2 kernel: blocks of [`AVX2_VECTORS`] vectors of four lanes.
    pub(super) struct Avx2;

    impl Kernel<{ AVX2_VECTORS * 4 }> for Avx2 {
        #[inline(always)]
        unsafe fn rk4<const MODE: u8>(
            x: &[f64; AVX2_VECTORS * 4],
            v: &[f64; AVX2_VECTORS * 4],
            x0: &[f64; AVX2_VECTORS * 4],
            fm: &[f64; AVX2_VECTORS * 4],
            g: f64,
            h: f64,
        ) -> ([f64; AVX2_VECTORS * 4], [f64; AVX2_VECTORS * 4]) {
            // SAFETY: as this function's.
            unsafe { rk4::<__m256d, AVX2_VECTORS, { AVX2_VECTORS * 4 }, MODE>(x, v, x0, fm, g, h) }
        }
    }

    /// `K` vectors from `B = K · N` values.
    #[inline(always)]
    unsafe fn load<V: F64s, const K: usize, const B: usize>(a: &[f64; B]) -> [V; K] {
        assert!(B == K * V::N);
        // SAFETY: vector k reads a[k N .. (k + 1) N], inside the array.
        unsafe {
            let mut out = [V::splat(0.0); K];
            for (k, o) in out.iter_mut().enumerate() {
                *o = V::load(a.as_ptr().add(k * V::N));
            }
            out
        }
    }

    /// `B = K · N` values from `K` vectors.
    #[inline(always)]
    unsafe fn store<V: F64s, const K: usize, const B: usize>(vs: &[V; K]) -> [f64; B] {
        assert!(B == K * V::N);
        let mut out = [0.0; B];
        // SAFETY: vector k writes out[k N .. (k + 1) N], inside the array.
        unsafe {
            for (k, vk) in vs.iter().enumerate() {
                vk.store(out.as_mut_ptr().add(k * V::N));
            }
        }
        out
    }

    /// The constants of the field and of the stages, splatted once per sub-step.
    #[derive(Clone, Copy)]
    struct Consts<V> {
        one: V,
        two: V,
        five: V,
        fifteen: V,
        g: V,
    }

    /// [`super::accel_left`] vector by vector: hp = 2x + 1; (F/m − g hp − ẋ² hp 2, 1 + hp²).
    #[inline(always)]
    unsafe fn left<V: F64s>(x: V, v: V, fm: V, c: Consts<V>) -> (V, V) {
        // SAFETY: as the caller's.
        unsafe {
            let hp = c.two.mul(x).add(c.one);
            (
                fm.sub(c.g.mul(hp)).sub(v.mul(v).mul(hp).mul(c.two)),
                c.one.add(hp.mul(hp)),
            )
        }
    }

    /// [`super::accel_right`] vector by vector: s = 1 + 5x²;
    /// ((F/m s⁴ + 15 x ẋ²) − g s² √s, s⁴ + s).
    #[inline(always)]
    unsafe fn right<V: F64s>(x: V, v: V, fm: V, c: Consts<V>) -> (V, V) {
        // SAFETY: as the caller's.
        unsafe {
            let s = c.one.add(c.five.mul(x).mul(x));
            let s2 = s.mul(s);
            let s4 = s2.mul(s2);
            (
                fm.mul(s4)
                    .add(c.fifteen.mul(x).mul(v).mul(v))
                    .sub(c.g.mul(s2).mul(s.sqrt())),
                s4.add(s),
            )
        }
    }

    /// [`super::field`] vector by vector.
    #[inline(always)]
    unsafe fn field<V: F64s, const K: usize, const MODE: u8>(
        x: &[V; K],
        v: &[V; K],
        x0: &[V; K],
        fm: &[V; K],
        c: Consts<V>,
    ) -> [V; K] {
        // SAFETY: as the caller's.
        unsafe {
            let mut a = [V::splat(0.0); K];
            for k in 0..K {
                let (x, v, fm) = (x[k], v[k], fm[k]);
                let (num, den) = match MODE {
                    LEFT => left(x, v, fm, c),
                    RIGHT => right(x, v, fm, c),
                    _ => {
                        debug_assert_eq!(MODE, MIXED);
                        let (nl, dl) = left(x, v, fm, c);
                        let (nr, dr) = right(x, v, fm, c);
                        (
                            V::select_right(x0[k], nr, nl),
                            V::select_right(x0[k], dr, dl),
                        )
                    }
                };
                // accel: num · (1/den).
                a[k] = num.mul(c.one.div(den));
            }
            a
        }
    }

    /// [`super::rk4_lanes`] vector by vector.
    #[inline(always)]
    unsafe fn rk4<V: F64s, const K: usize, const B: usize, const MODE: u8>(
        x: &[f64; B],
        v: &[f64; B],
        x0: &[f64; B],
        fm: &[f64; B],
        g: f64,
        h: f64,
    ) -> ([f64; B], [f64; B]) {
        // SAFETY: as the caller's.
        unsafe {
            let c = Consts {
                one: V::splat(1.0),
                two: V::splat(2.0),
                five: V::splat(5.0),
                fifteen: V::splat(15.0),
                g: V::splat(g),
            };
            let (hv, h2, h6) = (V::splat(h), V::splat(h / 2.0), V::splat(h / 6.0));
            let x: [V; K] = load(x);
            let v: [V; K] = load(v);
            let x0: [V; K] = load(x0);
            let fm: [V; K] = load(fm);
            let k1a = field::<V, K, MODE>(&x, &v, &x0, &fm, c);
            let mut ax = v;
            let mut av = k1a;
            let mut sx = x;
            let mut sv = v;
            for k in 0..K {
                sx[k] = x[k].add(v[k].mul(h2));
                sv[k] = v[k].add(k1a[k].mul(h2));
            }
            let k2a = field::<V, K, MODE>(&sx, &sv, &x0, &fm, c);
            for k in 0..K {
                ax[k] = ax[k].add(sv[k].mul(c.two));
                av[k] = av[k].add(k2a[k].mul(c.two));
                sx[k] = x[k].add(sv[k].mul(h2));
                sv[k] = v[k].add(k2a[k].mul(h2));
            }
            let k3a = field::<V, K, MODE>(&sx, &sv, &x0, &fm, c);
            for k in 0..K {
                ax[k] = ax[k].add(sv[k].mul(c.two));
                av[k] = av[k].add(k3a[k].mul(c.two));
                sx[k] = x[k].add(sv[k].mul(hv));
                sv[k] = v[k].add(k3a[k].mul(hv));
            }
            let k4a = field::<V, K, MODE>(&sx, &sv, &x0, &fm, c);
            let mut nx = x;
            let mut nv = v;
            for k in 0..K {
                nx[k] = x[k].add(ax[k].add(sv[k]).mul(h6));
                nv[k] = v[k].add(av[k].add(k4a[k]).mul(h6));
            }
            (store(&nx), store(&nv))
        }
    }
}

/// Which field a block of lanes evaluates: every lane on the left branch, every lane on the
/// right one, or each on its own (both computed, selected per lane).
const LEFT: u8 = 0;
/// See [`LEFT`].
const RIGHT: u8 = 1;
/// See [`LEFT`].
const MIXED: u8 = 2;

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

/// The time in (0, h] at which the RK4 step of field `f` from `y` reaches x = 0, given that the
/// full step ends at `x_end` on the other side.
///
/// Illinois regula falsi on τ ↦ x(τ), or on τ ↦ x(τ)/τ when y starts on x = 0 (the crossing
/// then sought is the return to it, not the start).
fn crossing_time<F>(f: &F, y: &Vector2<f64>, h: f64, x_end: f64) -> f64
where
    F: Fn(&Vector2<f64>) -> Vector2<f64>,
{
    let on_zero = y[0] == 0.0;
    let g = |tau: f64| {
        let x = rk4_step(f, y, tau)[0];
        if on_zero { x / tau } else { x }
    };
    let (mut a, mut fa) = (0.0, if on_zero { y[1] } else { y[0] });
    let (mut b, mut fb) = (h, if on_zero { x_end / h } else { x_end });
    let mut c = b;
    let mut last = 0i8;
    for _ in 0..100 {
        if fa == fb {
            break;
        }
        c = (fa * b - fb * a) / (fa - fb);
        if !(c > a && c < b) {
            c = 0.5 * (a + b);
        }
        let fc = g(c);
        if fc == 0.0 || (b - a) <= 4.0 * f64::EPSILON * h {
            break;
        }
        if (fc < 0.0) == (fb < 0.0) {
            b = c;
            fb = fc;
            if last == -1 {
                fa *= 0.5;
            }
            last = -1;
        } else {
            a = c;
            fa = fc;
            if last == 1 {
                fb *= 0.5;
            }
            last = 1;
        }
        if fc.abs() < 1e-15 {
            break;
        }
    }
    c
}

impl Plant<2> for MountainCar {
    fn name(&self) -> &'static str {
        "mountain-car"
    }

    fn state_names(&self) -> [&'static str; 2] {
        ["x", "xdot"]
    }

    fn action_values(&self) -> &[f64] {
        &self.params.forces
    }

    #[inline]
    fn step(&self, state: &SVector<f64, 2>, action: usize) -> Step<2> {
        let force_per_mass = self.params.forces[action] / self.params.mass;
        let h = self.params.dt / self.params.n_substeps as f64;
        let mut s = *state;
        match self.params.integrator {
            Integrator::SplitAtZero => {
                for _ in 0..self.params.n_substeps {
                    s = self.substep(&s, h, force_per_mass);
                }
            }
            Integrator::PlainRk4 => {
                let f = |y: &Vector2<f64>| {
                    let side = if y[0] < 0.0 { Side::Left } else { Side::Right };
                    self.field(side, force_per_mass)(y)
                };
                for _ in 0..self.params.n_substeps {
                    s = rk4_step(f, &s, h);
                }
            }
        }
        let status = self.status_of(s[0], s[1]);
        Step {
            next_state: s,
            reward: status.reward(),
            status,
        }
    }

    fn sample_start<R: Rng + ?Sized>(&self, rng: &mut R) -> SVector<f64, 2> {
        let [lo, hi] = self.params.start_x;
        let u: f64 = rng.random();
        Vector2::new(lo + (hi - lo) * u, 0.0)
    }

    fn is_goal(&self, state: &SVector<f64, 2>) -> bool {
        state[0] >= self.params.goal_x
    }

    fn state_box(&self) -> [BoxDimension; 2] {
        let p = &self.params;
        [
            BoxDimension {
                lo: -p.x_limit,
                hi: p.x_limit,
                wraps: false,
            },
            BoxDimension {
                lo: -p.velocity_limit,
                hi: p.velocity_limit,
                wraps: false,
            },
        ]
    }
}
