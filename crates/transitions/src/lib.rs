//! Transition sets for batch reinforcement learning, with a durable, versioned, checksummed file format.
//!
//! Planned: see `docs/ARCHITECTURE.md`. This crate is being built.
