//! Integration tests of fqi-plants, one module per topic.

mod common;
mod convergence;
mod episode;
mod ernst;
mod mountain_car;
mod params;
mod properties;
mod starts;
mod vectors;
