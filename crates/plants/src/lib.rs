//! Benchmark plants for reinforcement learning: mountain car (car on the hill) and acrobot, with
//! RK4 dynamics.
//!
//! A [`Plant`] is a pure generative model: [`Plant::step`] maps a state and an action index to a
//! [`Step`] (next state, reward, [`Status`]) and holds no episode state, so a plant is
//! `Send + Sync` and can be stepped from many threads, from any state. Two plants implement it:
//!
//! - [`MountainCar`]: the car on the hill (state x, ẋ; forces ±4), integrated with 20 RK4
//!   sub-steps per 0.1 s, each split where it crosses the hill's kink at x = 0 so that RK4 keeps
//!   its fourth order; [`MountainCar::step_batch`] steps many episodes at once, bit-identical to
//!   one at a time.
//! - [`Acrobot`]: the two-link pendulum (θ₁, θ₂, θ̇₁, θ̇₂; torques −1, 0, +1), the book dynamics
//!   integrated as Gymnasium does, with termination or clipping at the velocity bounds
//!   ([`VelocityLimit`]).
//!
//! Both are built from parameter structs ([`MountainCarParams`], [`AcrobotParams`]) whose
//! `paper()` presets carry the paper's values and whose `check()` rejects invalid values with a
//! [`PlantsError`] naming the field. Time limits are not part of a plant: the Gymnasium-style
//! [`Episode`] runner owns truncation; [`rollout`] steps a plant open-loop. [`rk4`] and
//! [`rk4_step`] are the generic, allocation-free integrator the plants use.
//!
//! Rewards are decided by the next state (model.md §1.5): 0 for a goal, −1000 for a failure, −1
//! otherwise; goal and failure states are terminal.
//!
//! # Example
//! ```
//! use fqi_plants::{Acrobot, AcrobotParams, Episode, MountainCar, Plant, Status};
//! use nalgebra::Vector4;
//!
//! // One episode of the car on the hill: always push right.
//! let mut episode = Episode::new(MountainCar::paper(), 300)?;
//! let start = episode.reset(7);
//! assert!(start[0].abs() <= 0.5 && start[1] == 0.0);
//! let mut total = 0.0;
//! loop {
//!     let step = episode.step(1)?;
//!     total += step.reward;
//!     if step.terminated || step.truncated {
//!         break;
//!     }
//! }
//! assert!(total < 0.0);
//!
//! // The acrobot as a generative model, with Gymnasium's velocity clipping.
//! let acrobot = Acrobot::new(AcrobotParams::gymnasium())?;
//! let step = acrobot.step(&Vector4::new(0.1, 0.0, 0.0, 0.0), 2);
//! assert_eq!(step.status, Status::Continuing);
//! assert_eq!(step.reward, -1.0);
//! # Ok::<(), fqi_plants::PlantsError>(())
//! ```
//!
//! # Decisions where the paper is silent
//! - A non-finite next state is a failure (the bound tests are written so that NaN fails them).
//! - Angles already in [−π, π) are left untouched by the wrap (as Gymnasium's `wrap` does);
//!   others are wrapped with `rem_euclid`.
//! - Start states: x = lo + (hi − lo)·u and θ₁ = −π + 2π·u with u = `rng.random::<f64>()`.
//! - [`Episode`]: a step that terminates on the last allowed step reports `terminated` and not
//!   `truncated`; stepping a finished episode is an error, not a panic.
//! - Mountain car at x = 0: the branch is chosen by the direction of motion. A sub-step is split
//!   at most three times (four pieces); the root finder is the Illinois variant of regula falsi.
//! - Mountain car on the right branch: ẍ is computed as (F/m s⁴ − g s² √s + 15 x ẋ²) / (s⁴ + s)
//!   with s = 1 + 5x² (model.md §1.3's formula times s⁴/s⁴): one square root, one division.
//! - [`MountainCar::step_batch`] runs on AVX2 when the CPU has it (detected at run time) and on
//!   the baseline instruction set otherwise. On AVX2 it integrates blocks of 32 lanes as eight
//!   `core::arch` vectors of four (the crate's only `unsafe`: those intrinsics and the call
//!   behind the detection); each batch is first grouped by the branch of the hill the states
//!   start on, and the states that may reach the kink within the step share blocks, so that
//!   most sub-steps of a block evaluate one branch's field only. No operation is fused and every
//!   lane does the operations of [`Plant::step`] in its order, so every path gives the same bits
//!   as [`Plant::step`] (`docs/performance.md` has the measurements behind these choices).
//!
//! # References
//! - S. Timmer and M. Riedmiller, "Fitted Q iteration with CMACs", ADPRL 2007.
//! - D. Ernst, P. Geurts and L. Wehenkel, "Tree-based batch mode reinforcement learning", JMLR 6,
//!   2005 (the car on the hill), after A. W. Moore and C. G. Atkeson, Machine Learning 21, 1995.
//! - R. S. Sutton and A. G. Barto, *Reinforcement Learning: An Introduction*, 1998, §11.3, and
//!   R. S. Sutton, NIPS 8, 1996 (the acrobot).

#![deny(missing_docs)]

mod acrobot;
mod episode;
mod error;
mod mountain_car;
mod plant;
mod rk4;
mod search;

pub use crate::acrobot::{Acrobot, AcrobotParams, VelocityLimit};
pub use crate::episode::{Episode, EpisodeStep, rollout};
pub use crate::error::{MAX_SUBSTEPS, PlantsError};
pub use crate::mountain_car::{Integrator, MountainCar, MountainCarParams, RightEdge};
pub use crate::plant::{BoxDimension, Plant, Rewards, Status, Step};
pub use crate::rk4::{rk4, rk4_step};
pub use crate::search::{Reach, fewest_steps};

// The README's example, compiled and run with the doctests (never built otherwise).
#[cfg(doctest)]
#[doc = include_str!("../README.md")]
pub struct ReadmeDoctests;
