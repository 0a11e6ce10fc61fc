//! The acrobot of Sutton & Barto (1998, §11.3) and Sutton (1996), model.md §1.4.

use std::f64::consts::{FRAC_PI_2, PI, TAU};

use nalgebra::{SVector, Vector4};
use rand::Rng;
use serde::{Deserialize, Serialize};

use crate::error::{PlantsError, finite, non_negative, positive, substeps};
use crate::plant::{BoxDimension, Plant, Status, Step};
use crate::rk4::rk4;

/// What happens when a joint velocity leaves its bound.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum VelocityLimit {
    /// The step ends in a failure (the paper's choice, model.md §1.4).
    Terminate,
    /// The velocity is clipped to its bound and the episode goes on (Gymnasium's choice).
    Clip,
}

/// The parameters of the [`Acrobot`], unchecked until [`AcrobotParams::check`] (or
/// [`Acrobot::new`]) accepts them.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct AcrobotParams {
    /// The mass of link 1, m₁ (paper: 1).
    pub m1: f64,
    /// The mass of link 2, m₂ (paper: 1).
    pub m2: f64,
    /// The length of link 1, l₁ (paper: 1).
    pub l1: f64,
    /// The length of link 2, l₂ (paper: 1); it enters only the goal test.
    pub l2: f64,
    /// The distance from the pivot to link 1's centre of mass, l_c1 (paper: 0.5).
    pub lc1: f64,
    /// The distance from the joint to link 2's centre of mass, l_c2 (paper: 0.5).
    pub lc2: f64,
    /// The moment of inertia of link 1, I₁ (paper: 1).
    pub i1: f64,
    /// The moment of inertia of link 2, I₂ (paper: 1).
    pub i2: f64,
    /// The gravitational acceleration g (paper: 9.8), at least 0.
    pub gravity: f64,
    /// The torques of the actions at the second joint, indexed by action (paper: −1, 0, +1).
    pub torques: [f64; 3],
    /// The control step in seconds (paper: 0.2).
    pub dt: f64,
    /// The number of equal RK4 sub-steps per control step, in 1..=[`MAX_SUBSTEPS`](crate::MAX_SUBSTEPS) (default 1, as Gymnasium integrates).
    pub n_substeps: usize,
    /// The bound on |θ̇₁| (paper: 4π).
    pub max_theta1dot: f64,
    /// The bound on |θ̇₂| (paper: 9π).
    pub max_theta2dot: f64,
    /// What happens at the velocity bounds (paper: [`VelocityLimit::Terminate`]).
    pub velocity_limit: VelocityLimit,
    /// Whether start states that are already goal states are drawn again (default false: about a
    /// third of the paper's starts are goal states, model.md §1.4).
    pub redraw_goal_starts: bool,
}

impl AcrobotParams {
    /// The values of model.md §1.4 (the book's acrobot; termination at the velocity bounds; goal
    /// starts kept).
    pub fn paper() -> Self {
        Self {
            m1: 1.0,
            m2: 1.0,
            l1: 1.0,
            l2: 1.0,
            lc1: 0.5,
            lc2: 0.5,
            i1: 1.0,
            i2: 1.0,
            gravity: 9.8,
            torques: [-1.0, 0.0, 1.0],
            dt: 0.2,
            n_substeps: 1,
            max_theta1dot: 4.0 * PI,
            max_theta2dot: 9.0 * PI,
            velocity_limit: VelocityLimit::Terminate,
            redraw_goal_starts: false,
        }
    }

    /// Gymnasium's `Acrobot-v1`: the paper's values with clipping at the velocity bounds.
    pub fn gymnasium() -> Self {
        Self {
            velocity_limit: VelocityLimit::Clip,
            ..Self::paper()
        }
    }

    /// Validates the parameters.
    ///
    /// # Errors
    /// [`PlantsError::NonFinite`] for a NaN or infinite value, [`PlantsError::NonPositive`] for a
    /// mass, length, moment of inertia, control step or velocity bound that is not positive,
    /// [`PlantsError::Zero`] for zero sub-steps, [`PlantsError::OutOfRange`] for more than
    /// [`MAX_SUBSTEPS`](crate::MAX_SUBSTEPS) sub-steps or a negative gravity. Every error names the field.
    pub fn check(&self) -> Result<(), PlantsError> {
        positive("m1", self.m1)?;
        positive("m2", self.m2)?;
        positive("l1", self.l1)?;
        positive("l2", self.l2)?;
        positive("lc1", self.lc1)?;
        positive("lc2", self.lc2)?;
        positive("i1", self.i1)?;
        positive("i2", self.i2)?;
        non_negative("gravity", self.gravity)?;
        finite("torques[0]", self.torques[0])?;
        finite("torques[1]", self.torques[1])?;
        finite("torques[2]", self.torques[2])?;
        positive("dt", self.dt)?;
        substeps("n_substeps", self.n_substeps)?;
        positive("max_theta1dot", self.max_theta1dot)?;
        positive("max_theta2dot", self.max_theta2dot)?;
        Ok(())
    }
}

/// Wraps an angle into [−π, π) with `rem_euclid`, leaving angles already there untouched.
#[inline(always)]
pub(crate) fn wrap_angle(theta: f64) -> f64 {
    if (-PI..PI).contains(&theta) {
        theta
    } else {
        let r = (theta + PI).rem_euclid(TAU);
        // rem_euclid may round up to TAU itself for a tiny negative argument.
        let r = if r >= TAU { 0.0 } else { r };
        r - PI
    }
}

/// The two-link underactuated pendulum: state (θ₁, θ₂, θ̇₁, θ̇₂), torques {−1, 0, +1} at the
/// second joint (model.md §1.7).
///
/// The dynamics are the "book" equations of Sutton & Barto (Gymnasium's default), integrated
/// with RK4 over 0.2 s in one sub-step by default, so that a step agrees with Gymnasium's to
/// rounding. After the step the angles are wrapped into [−π, π); then, with
/// [`VelocityLimit::Terminate`], the step is a failure if |θ̇₁| > 4π or |θ̇₂| > 9π (or the state
/// is not finite); with [`VelocityLimit::Clip`] the velocities are clipped instead. Otherwise it
/// is a goal if −l₁ cos θ₁ − l₂ cos(θ₁ + θ₂) > l₁ (with unit lengths, Gymnasium's test).
///
/// # References
/// - R. S. Sutton and A. G. Barto, *Reinforcement Learning: An Introduction*, MIT Press, 1998,
///   §11.3.
/// - R. S. Sutton, "Generalization in reinforcement learning: successful examples using sparse
///   coarse coding", NIPS 8, 1996.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Acrobot {
    params: AcrobotParams,
}

impl Acrobot {
    /// The plant of model.md §1.4 with the paper's values ([`AcrobotParams::paper`]).
    pub fn paper() -> Self {
        Self {
            params: AcrobotParams::paper(),
        }
    }

    /// A plant with the given parameters.
    ///
    /// # Errors
    /// Those of [`AcrobotParams::check`].
    pub fn new(params: AcrobotParams) -> Result<Self, PlantsError> {
        params.check()?;
        Ok(Self { params })
    }

    /// The validated parameters.
    pub fn params(&self) -> &AcrobotParams {
        &self.params
    }

    /// The time derivative (θ̇₁, θ̇₂, θ̈₁, θ̈₂) under torque `torque`: the book equations of model.md
    /// §1.4, written in Gymnasium's order of operations.
    #[inline(always)]
    pub fn derivative(&self, s: &Vector4<f64>, torque: f64) -> Vector4<f64> {
        let p = &self.params;
        let (m1, m2, l1, lc1, lc2, i1, i2, g) =
            (p.m1, p.m2, p.l1, p.lc1, p.lc2, p.i1, p.i2, p.gravity);
        let (theta1, theta2, dtheta1, dtheta2) = (s[0], s[1], s[2], s[3]);
        let (sin2, cos2) = theta2.sin_cos();
        let d1 = m1 * lc1 * lc1 + m2 * (l1 * l1 + lc2 * lc2 + 2.0 * l1 * lc2 * cos2) + i1 + i2;
        let d2 = m2 * (lc2 * lc2 + l1 * lc2 * cos2) + i2;
        let phi2 = m2 * lc2 * g * (theta1 + theta2 - FRAC_PI_2).cos();
        let phi1 = -m2 * l1 * lc2 * (dtheta2 * dtheta2) * sin2
            - 2.0 * m2 * l1 * lc2 * dtheta2 * dtheta1 * sin2
            + (m1 * lc1 + m2 * l1) * g * (theta1 - FRAC_PI_2).cos()
            + phi2;
        let ddtheta2 =
            (torque + d2 / d1 * phi1 - m2 * l1 * lc2 * (dtheta1 * dtheta1) * sin2 - phi2)
                / (m2 * lc2 * lc2 + i2 - d2 * d2 / d1);
        let ddtheta1 = -(d2 * ddtheta2 + phi1) / d1;
        Vector4::new(dtheta1, dtheta2, ddtheta1, ddtheta2)
    }

    /// The mechanical energy T + V of a state, with
    /// T = ½ (d₁ θ̇₁² + 2 d₂ θ̇₁ θ̇₂ + (m₂ l_c2² + I₂) θ̇₂²) and
    /// V = −(m₁ l_c1 + m₂ l₁) g cos θ₁ − m₂ l_c2 g cos(θ₁ + θ₂), with the potential measured from
    /// the pivot. With zero torque the book dynamics conserve T + V.
    pub fn energy(&self, s: &Vector4<f64>) -> f64 {
        let p = &self.params;
        let (theta1, theta2, w1, w2) = (s[0], s[1], s[2], s[3]);
        let c2 = theta2.cos();
        let d1 = p.m1 * p.lc1 * p.lc1
            + p.m2 * (p.l1 * p.l1 + p.lc2 * p.lc2 + 2.0 * p.l1 * p.lc2 * c2)
            + p.i1
            + p.i2;
        let d2 = p.m2 * (p.lc2 * p.lc2 + p.l1 * p.lc2 * c2) + p.i2;
        let d3 = p.m2 * p.lc2 * p.lc2 + p.i2;
        let kinetic = 0.5 * (d1 * w1 * w1 + 2.0 * d2 * w1 * w2 + d3 * w2 * w2);
        let potential = -(p.m1 * p.lc1 + p.m2 * p.l1) * p.gravity * theta1.cos()
            - p.m2 * p.lc2 * p.gravity * (theta1 + theta2).cos();
        kinetic + potential
    }

    /// The status of a state reached by a step whose velocities have been limited already.
    #[inline(always)]
    fn status_of(&self, s: &Vector4<f64>) -> Status {
        let p = &self.params;
        // Written with negations so that NaN counts as a failure.
        let within = s[0].is_finite()
            && s[1].is_finite()
            && s[2].abs() <= p.max_theta1dot
            && s[3].abs() <= p.max_theta2dot;
        if !within {
            Status::Failure
        } else if self.is_goal(s) {
            Status::Goal
        } else {
            Status::Continuing
        }
    }
}

impl Plant<4> for Acrobot {
    fn name(&self) -> &'static str {
        "acrobot"
    }

    fn state_names(&self) -> [&'static str; 4] {
        ["theta1", "theta2", "theta1dot", "theta2dot"]
    }

    fn action_values(&self) -> &[f64] {
        &self.params.torques
    }

    #[inline]
    fn step(&self, state: &SVector<f64, 4>, action: usize) -> Step<4> {
        let p = &self.params;
        let torque = p.torques[action];
        let mut s = rk4(|s| self.derivative(s, torque), state, p.dt, p.n_substeps);
        s[0] = wrap_angle(s[0]);
        s[1] = wrap_angle(s[1]);
        if p.velocity_limit == VelocityLimit::Clip {
            s[2] = s[2].clamp(-p.max_theta1dot, p.max_theta1dot);
            s[3] = s[3].clamp(-p.max_theta2dot, p.max_theta2dot);
        }
        let status = self.status_of(&s);
        Step {
            next_state: s,
            reward: status.reward(),
            status,
        }
    }

    /// θ₁ = −π + 2π u with u uniform in [0, 1), θ₂ = θ̇₁ = θ̇₂ = 0; with `redraw_goal_starts`,
    /// goal states are drawn again.
    fn sample_start<R: Rng + ?Sized>(&self, rng: &mut R) -> SVector<f64, 4> {
        loop {
            let u: f64 = rng.random();
            let s = Vector4::new(-PI + TAU * u, 0.0, 0.0, 0.0);
            // θ₁ = 0 is never a goal state, so the loop ends with probability one.
            if !(self.params.redraw_goal_starts && self.is_goal(&s)) {
                return s;
            }
        }
    }

    fn is_goal(&self, s: &SVector<f64, 4>) -> bool {
        let p = &self.params;
        -p.l1 * s[0].cos() - p.l2 * (s[1] + s[0]).cos() > p.l1
    }

    fn state_box(&self) -> [BoxDimension; 4] {
        let p = &self.params;
        let angle = BoxDimension {
            lo: -PI,
            hi: PI,
            wraps: true,
        };
        let [w1, w2] = [p.max_theta1dot, p.max_theta2dot].map(BoxDimension::symmetric);
        [angle, angle, w1, w2]
    }
}
