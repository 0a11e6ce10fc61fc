//! Benchmark plants for reinforcement learning: mountain car (car on the hill) and acrobot, with
//! RK4 dynamics.
//!
//! Being built: see `docs/ARCHITECTURE.md`.

mod plant;

pub use crate::plant::{BoxDimension, Plant, Status, Step};
