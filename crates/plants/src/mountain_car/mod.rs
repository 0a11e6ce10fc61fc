//! The mountain car (car on the hill) of Ernst, Geurts & Wehenkel (2005), model.md §1.3.
//!
//! This module holds the dynamics as the equations read: the parameters, the two branches of the
//! hill's field, the RK4 sub-step split at x = 0 and [`Plant::step`]. The batched step of
//! [`Plant::step_batch`] lives in `lanes` (blocks of lanes, grouped by branch) and its AVX2
//! kernel in `avx2`; both do, lane by lane, the operations of [`Plant::step`] in its order.

use nalgebra::{SVector, Vector2};
use rand::Rng;
use serde::{Deserialize, Serialize};

use crate::error::{PlantsError, finite, non_negative, positive, range_error, substeps};
use crate::plant::{BoxDimension, Plant, Rewards, Status, Step};
use crate::rk4::{rk4, rk4_step};

#[cfg(target_arch = "x86_64")]
mod avx2;
mod lanes;

/// The parameters of the [`MountainCar`], unchecked until [`MountainCarParams::check`] (or
/// [`MountainCar::new`]) accepts them.
///
/// The hill is fixed (model.md §1.3): H(x) = x² + x for x < 0 and H(x) = x / √(1 + 5x²) for x ≥ 0.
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
    /// The number of equal RK4 sub-steps per control step, in 1..=[`MAX_SUBSTEPS`](crate::MAX_SUBSTEPS) (default 20, model.md §1.3).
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
    /// [`Integrator::SplitAtZero`], model.md §1.3). Left out of serialized parameters when it has its
    /// default, so configurations written before the field existed keep their bytes (and their
    /// configuration hashes).
    #[serde(default, skip_serializing_if = "Integrator::is_split_at_zero")]
    pub integrator: Integrator,
    /// What a position beyond `x_limit` on the right is: a failure (the paper's bounds, the
    /// default) or the goal (Ernst et al.'s car leaves its box through the right edge; `goal_x`
    /// must then equal `x_limit`). Left out of serialized parameters when it has its default, as
    /// `integrator`.
    #[serde(default, skip_serializing_if = "RightEdge::is_failure")]
    pub right_edge: RightEdge,
    /// The reward of a transition by the status of its next state (default: the paper's,
    /// [`Rewards::PAPER`]). Left out of serialized parameters when it has its default.
    #[serde(default, skip_serializing_if = "Rewards::is_paper")]
    pub rewards: Rewards,
}

/// What a position beyond the position bound on the right ends an episode in.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum RightEdge {
    /// A failure, as on the left (the paper's box, model.md §1.3).
    #[default]
    Failure,
    /// The goal (Ernst et al.'s, model.md §1.7): a goal state is one with x > `x_limit` and |ẋ|
    /// within its bound (strictly beyond: x = `x_limit` is inside the box).
    Goal,
}

impl RightEdge {
    fn is_failure(&self) -> bool {
        *self == RightEdge::Failure
    }
}

/// How the mountain car's RK4 sub-steps treat the jump of ẍ at x = 0 (H″ is 2 on the left
/// branch, 0 on the right).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum Integrator {
    /// Each sub-step is integrated on one branch's field and split where it crosses x = 0
    /// (model.md §1.3: within 1e-6 of a tight-tolerance ODE solver with 20 sub-steps).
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
    /// The values of model.md §1.3 (the paper's car on the hill, with 20 RK4 sub-steps per 0.1 s).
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
            right_edge: RightEdge::Failure,
            rewards: Rewards::PAPER,
        }
    }

    /// Ernst, Geurts & Wehenkel's (2005) car on the hill (model.md §1.7): the paper's dynamics in
    /// the box |x| ≤ 1, |ẋ| ≤ 3 that the car leaves through its right edge to reach the goal;
    /// every episode starts at (−0.5, 0); rewards 0 a step, +1 for the goal and −1 for a failure.
    pub fn ernst() -> Self {
        Self {
            x_limit: 1.0,
            velocity_limit: 3.0,
            goal_x: 1.0,
            start_x: [-0.5, -0.5],
            right_edge: RightEdge::Goal,
            rewards: Rewards::ERNST,
            ..Self::paper()
        }
    }

    /// Validates the parameters.
    ///
    /// # Errors
    /// [`PlantsError::NonFinite`] for a NaN or infinite value (a reward included), [`PlantsError::NonPositive`] for a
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
        finite("rewards.continuing", self.rewards.continuing)?;
        finite("rewards.goal", self.rewards.goal)?;
        finite("rewards.failure", self.rewards.failure)?;
        if !(self.goal_x > -self.x_limit && self.goal_x <= self.x_limit) {
            return range_error("goal_x", format!("(-{0}, {0}]", self.x_limit), self.goal_x);
        }
        if self.right_edge == RightEdge::Goal && self.goal_x != self.x_limit {
            let range = format!(
                "[{0}, {0}] (x_limit, with right_edge = \"goal\")",
                self.x_limit
            );
            return range_error("goal_x", range, self.goal_x);
        }
        let [lo, hi] = self.start_x;
        finite("start_x[0]", lo)?;
        finite("start_x[1]", hi)?;
        if !(lo >= -self.x_limit && lo <= self.x_limit) {
            return range_error("start_x[0]", format!("[-{0}, {0}]", self.x_limit), lo);
        }
        if !(hi >= lo && hi <= self.x_limit) {
            return range_error("start_x[1]", format!("[{lo}, {}]", self.x_limit), hi);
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
/// with H′ = 2x + 1 and H″ = 2, ẍ = (F/m − g H′ − ẋ² H′ H″) / (1 + H′²), the three terms of model.md
/// §1.3 over one denominator.
///
/// Both branches return (numerator, denominator) so that the lanes of
/// [`Plant::step_batch`] can select per lane and divide once; the scalar path divides the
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

/// The car on the hill: state (x, ẋ), actions F ∈ {−4, +4} (model.md §1.3).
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
    /// The plant of model.md §1.3 with the paper's values ([`MountainCarParams::paper`]).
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

    /// The status of a state: the termination test of model.md §1.3 (§1.7 with the goal edge)
    /// that every step applies to the state it reaches.
    pub fn status(&self, state: &Vector2<f64>) -> Status {
        self.status_of(state[0], state[1])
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

    /// The failure-then-goal test of model.md §1.3 (§1.7 with the goal edge) on a state reached
    /// by a step.
    #[inline(always)]
    pub(crate) fn status_of(&self, x: f64, xdot: f64) -> Status {
        let p = &self.params;
        // Written with negations so that NaN counts as a failure.
        let right_ok = x <= p.x_limit || p.right_edge == RightEdge::Goal;
        if !(x >= -p.x_limit && right_ok && xdot.abs() <= p.velocity_limit) {
            Status::Failure
        } else if self.is_goal_x(x) {
            Status::Goal
        } else {
            Status::Continuing
        }
    }

    /// Whether position `x` is a goal: x ≥ `goal_x`, or x > `x_limit` with the goal edge.
    #[inline(always)]
    fn is_goal_x(&self, x: f64) -> bool {
        match self.params.right_edge {
            RightEdge::Failure => x >= self.params.goal_x,
            RightEdge::Goal => x > self.params.x_limit,
        }
    }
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
                let f = |y: &Vector2<f64>| self.derivative(y, self.params.forces[action]);
                s = rk4(f, &s, self.params.dt, self.params.n_substeps);
            }
        }
        let status = self.status_of(s[0], s[1]);
        Step {
            next_state: s,
            reward: self.params.rewards.of(status),
            status,
        }
    }

    /// Steps many episodes at once: `next[i]` is `self.step(&states[i], actions[i])`, bit for bit.
    ///
    /// The states are integrated in blocks of 32 lanes that
    /// stay in vector registers. Within each run of 512 states, those that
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
    fn step_batch(&self, states: &[Vector2<f64>], actions: &[usize], next: &mut [Step<2>]) {
        lanes::step_batch(self, states, actions, next);
    }

    fn sample_start<R: Rng + ?Sized>(&self, rng: &mut R) -> SVector<f64, 2> {
        let [lo, hi] = self.params.start_x;
        let u: f64 = rng.random();
        Vector2::new(lo + (hi - lo) * u, 0.0)
    }

    fn is_goal(&self, state: &SVector<f64, 2>) -> bool {
        self.is_goal_x(state[0])
    }

    fn state_box(&self) -> [BoxDimension; 2] {
        let p = &self.params;
        [p.x_limit, p.velocity_limit].map(BoxDimension::symmetric)
    }
}
