//! Integration tests of the `fqi` crate, one module per topic.

mod cancel;
mod chain;
mod common;
mod config;
mod determinism;
mod divergence;
mod ernst_car;
mod mc50;
mod offline;
mod presets;
mod results;
mod score;
mod seeds;
mod tabular;
mod theorem1;
mod trees;
