//! Tile coding (CMAC layouts) over continuous state boxes with discrete actions.
//!
//! Planned: see `docs/ARCHITECTURE.md`. This crate is being built.
