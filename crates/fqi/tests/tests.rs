//! Integration tests of the `fqi` crate, one module per topic.

mod config;
mod presets;
mod results;
mod seeds;
