//! Build the paper's acrobot layout, encode a few states, and see how features are shared.
//!
//! Run with `cargo run -p fqi-tiles --example encode`.

// An example is a program: printing is its output (the lint is for libraries).
#![allow(clippy::print_stdout)]

use std::f64::consts::PI;

use fqi_tiles::{DimensionParams, LayoutParams, Offsets};

fn main() -> Result<(), fqi_tiles::Error> {
    // 20 grids over (θ₁, θ₂, θ̇₁, θ̇₂): the angles wrap, the velocities are clamped.
    let layout = LayoutParams::new(
        20,
        vec![
            DimensionParams::wrapping(-PI, PI, 10),
            DimensionParams::wrapping(-PI, PI, 10),
            DimensionParams::bounded(-4.0 * PI, 4.0 * PI, 10),
            DimensionParams::bounded(-9.0 * PI, 9.0 * PI, 10),
        ],
        3,
    )
    .check()?;
    println!(
        "{} grids, {} features",
        layout.n_grids(),
        layout.n_features()
    );

    // The base features (action 0) of one state; action a uses base + a.
    let state = [0.5, -1.0, 2.0, -3.0];
    let mut base = vec![0; layout.n_grids()];
    layout.encode_base(&state, &mut base);
    println!("base features of {state:?}: {base:?}");

    // States close together share features; ±π are neighbours on a wrapping dimension.
    let near_pi = [PI - 1e-3, 0.0, 0.0, 0.0];
    let near_minus_pi = [-PI + 1e-3, 0.0, 0.0, 0.0];
    let a: Vec<u32> = layout.features(&near_pi, 0).collect();
    let shared = layout
        .features(&near_minus_pi, 0)
        .filter(|f| a.contains(f))
        .count();
    println!("θ₁ = π − 0.001 and θ₁ = −π + 0.001 share {shared} of 20 features");

    // A whole set of transitions at once: n states row-major, one action each.
    let states = [0.1, 0.2, 0.3, 0.4, -3.0, 3.0, -12.0, 28.0];
    let features = layout.encode_batch(&states, &[2, 1]);
    println!(
        "batch: {} indices ({} rows of {})",
        features.len(),
        2,
        layout.n_grids()
    );

    // Offsets other than the default displacement vector, and a bad parameter.
    let uniform = LayoutParams::acrobot()
        .with_offsets(Offsets::Uniform)
        .check()?;
    println!(
        "uniform offsets along θ̇₂: {:.3}, {:.3}, …",
        uniform.offset(0, 3),
        uniform.offset(1, 3)
    );
    if let Err(error) =
        LayoutParams::new(20, vec![DimensionParams::bounded(1.0, 1.0, 10)], 3).check()
    {
        println!("rejected: {error}");
    }
    Ok(())
}
