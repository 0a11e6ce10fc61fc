//! Fitted Q iteration with CMACs and epsilon-greedy exploration (Timmer & Riedmiller, ADPRL 2007).
//!
//! Planned: see `docs/ARCHITECTURE.md`. This crate is being built.
