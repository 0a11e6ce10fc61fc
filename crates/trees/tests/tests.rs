//! Integration tests of `fqi-trees`: analytic cases, the averager property, the frozen-structure
//! refit, tree bagging, determinism across thread counts, parameter validation, and Ernst et al.'s
//! data protocol on the car on the hill.

#[path = "../benches/support/ernst_car.rs"]
mod ernst_car;

mod analytic;
mod bagging;
mod data_protocol;
mod determinism;
mod golden;
mod params;
mod refit;
