//! Classic fourth-order Runge-Kutta, generic over the state dimension (model.md §1.2).

use nalgebra::SVector;

/// One classic RK4 step of length `h` for the autonomous field `f` (the action is held constant,
/// so it is part of `f`).
///
/// The arithmetic follows Gymnasium's `rk4` term for term (`y + h/2·k1`, …,
/// `y + h/6·(k1 + 2k2 + 2k3 + k4)`), so that a plant integrated with one sub-step agrees with
/// Gymnasium to rounding. Everything lives on the stack: nothing is allocated.
///
/// # Example
/// ```
/// use fqi_plants::rk4_step;
/// use nalgebra::Vector1;
///
/// // y' = y from y(0) = 1: one step of 0.1 is within 1e-7 of e^0.1.
/// let y = rk4_step(|y: &Vector1<f64>| *y, &Vector1::new(1.0), 0.1);
/// assert!((y[0] - 0.1f64.exp()).abs() < 1e-7);
/// ```
///
/// # References
/// E. Hairer, S. P. Nørsett and G. Wanner, *Solving Ordinary Differential Equations I*, §II.1.
#[inline(always)]
pub fn rk4_step<const D: usize, F>(f: F, y: &SVector<f64, D>, h: f64) -> SVector<f64, D>
where
    F: Fn(&SVector<f64, D>) -> SVector<f64, D>,
{
    let h2 = h / 2.0;
    let k1 = f(y);
    let k2 = f(&(y + k1 * h2));
    let k3 = f(&(y + k2 * h2));
    let k4 = f(&(y + k3 * h));
    y + (k1 + k2 * 2.0 + k3 * 2.0 + k4) * (h / 6.0)
}

/// Integrates the autonomous field `f` over `dt` with `n_substeps` equal RK4 sub-steps.
///
/// With `n_substeps == 0` the state is returned unchanged (the plants' parameter checks rule
/// that out).
///
/// # Example
/// ```
/// use fqi_plants::rk4;
/// use nalgebra::Vector2;
///
/// // The harmonic oscillator x'' = -x: after 2π it is back where it started.
/// let f = |s: &Vector2<f64>| Vector2::new(s[1], -s[0]);
/// let end = rk4(f, &Vector2::new(1.0, 0.0), std::f64::consts::TAU, 100);
/// assert!((end - Vector2::new(1.0, 0.0)).norm() < 1e-6);
/// ```
#[inline]
pub fn rk4<const D: usize, F>(
    f: F,
    y: &SVector<f64, D>,
    dt: f64,
    n_substeps: usize,
) -> SVector<f64, D>
where
    F: Fn(&SVector<f64, D>) -> SVector<f64, D>,
{
    let h = dt / n_substeps as f64;
    let mut y = *y;
    for _ in 0..n_substeps {
        y = rk4_step(&f, &y, h);
    }
    y
}
