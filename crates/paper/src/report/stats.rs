//! Statistics over runs: mean, sample standard deviation, 95% Student-t interval, median and
//! quartiles, and the per-iteration curves built from them. A non-finite value makes the mean `+∞`
//! and the deviation and interval NaN, and sorts above every number for the quantiles; a missing
//! value (`None`) is left out, and `runs` counts the values that entered.

use std::collections::BTreeMap;

/// Two-sided 95% quantiles t_{0.975, df} of Student's t distribution for df = 1..=30.
const T_975: [f64; 30] = [
    12.706205, 4.302653, 3.182446, 2.776445, 2.570582, 2.446912, 2.364624, 2.306004, 2.262157,
    2.228139, 2.200985, 2.178813, 2.160369, 2.144787, 2.131450, 2.119905, 2.109816, 2.100922,
    2.093024, 2.085963, 2.079614, 2.073873, 2.068658, 2.063899, 2.059539, 2.055529, 2.051831,
    2.048407, 2.045230, 2.042272,
];

/// t_{0.975, df}: the table for df ≤ 30, else the Cornish–Fisher expansion of Abramowitz & Stegun
/// 26.7.5 about the normal quantile (error below 1e-6 for df > 30).
pub fn t_975(df: usize) -> f64 {
    if df == 0 {
        return f64::NAN;
    }
    if df <= T_975.len() {
        return T_975[df - 1];
    }
    let z = 1.959_963_984_540_054_f64;
    let v = df as f64;
    let g1 = (z.powi(3) + z) / 4.0;
    let g2 = (5.0 * z.powi(5) + 16.0 * z.powi(3) + 3.0 * z) / 96.0;
    let g3 = (3.0 * z.powi(7) + 19.0 * z.powi(5) + 17.0 * z.powi(3) - 15.0 * z) / 384.0;
    let g4 = (79.0 * z.powi(9) + 776.0 * z.powi(7) + 1482.0 * z.powi(5)
        - 1920.0 * z.powi(3)
        - 945.0 * z)
        / 92160.0;
    z + g1 / v + g2 / v.powi(2) + g3 / v.powi(3) + g4 / v.powi(4)
}

/// The statistics of one point over runs; undefined numbers are NaN.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Stat {
    /// Number of values that entered.
    pub runs: usize,
    /// Arithmetic mean (`+∞` if any value is non-finite).
    pub mean: f64,
    /// Sample standard deviation (n − 1 denominator); NaN for one value or a non-finite one.
    pub std: f64,
    /// Lower end of the 95% interval mean ± t_{0.975, n−1} · std / √n.
    pub ci_low: f64,
    /// Upper end of that interval.
    pub ci_high: f64,
    /// Lower end of the 95% interval of the geometric mean, computed on the logarithms:
    /// exp(m ± t_{0.975, n−1} · s / √n) with m and s the mean and sample standard deviation of
    /// ln v. Positive wherever it is defined, so it can be drawn on a log axis; NaN for fewer than
    /// two values or when a value is not finite and positive (the log of 0 or of +∞).
    pub log_ci_low: f64,
    /// Upper end of that interval.
    pub log_ci_high: f64,
    /// Median (linear interpolation between order statistics).
    pub median: f64,
    /// First quartile (same interpolation: R's type 7).
    pub q1: f64,
    /// Third quartile.
    pub q3: f64,
}

impl Stat {
    /// The statistics of `values` (at least one).
    pub fn of(values: &[f64]) -> Self {
        let n = values.len();
        // Non-finite values are read as +∞ so that the order is total.
        let mut sorted: Vec<f64> = values
            .iter()
            .map(|&v| if v.is_finite() { v } else { f64::INFINITY })
            .collect();
        sorted.sort_by(f64::total_cmp);
        let finite = sorted.iter().all(|v| v.is_finite());
        // No values: the mean is 0 / 0, NaN.
        let (mean, std) = if !finite {
            (f64::INFINITY, f64::NAN)
        } else {
            let mean = values.iter().sum::<f64>() / n as f64;
            let std = if n > 1 {
                let ss: f64 = values.iter().map(|v| (v - mean).powi(2)).sum();
                (ss / (n - 1) as f64).sqrt()
            } else {
                f64::NAN
            };
            (mean, std)
        };
        let half = t_975(n.saturating_sub(1)) * std / (n as f64).sqrt();
        let (log_ci_low, log_ci_high) = log_interval(values);
        Self {
            runs: n,
            mean,
            std,
            ci_low: mean - half,
            ci_high: mean + half,
            log_ci_low,
            log_ci_high,
            median: quantile(&sorted, 0.5),
            q1: quantile(&sorted, 0.25),
            q3: quantile(&sorted, 0.75),
        }
    }
}

/// The 95% t-interval of the geometric mean, computed on ln v (see [`Stat::log_ci_low`]).
fn log_interval(values: &[f64]) -> (f64, f64) {
    let Some((n, m, var)) = log_moments(values) else {
        return (f64::NAN, f64::NAN);
    };
    let half = t_975(n - 1) * var.sqrt() / (n as f64).sqrt();
    ((m - half).exp(), (m + half).exp())
}

/// The count, mean and sample variance of ln v, for at least two values, all finite and positive.
fn log_moments(values: &[f64]) -> Option<(usize, f64, f64)> {
    let n = values.len();
    if n < 2 || !values.iter().all(|v| v.is_finite() && *v > 0.0) {
        return None;
    }
    let logs: Vec<f64> = values.iter().map(|v| v.ln()).collect();
    let m = logs.iter().sum::<f64>() / n as f64;
    let ss: f64 = logs.iter().map(|l| (l - m).powi(2)).sum();
    Some((n, m, ss / (n - 1) as f64))
}

/// The 95% interval of the arithmetic mean of positive values, such as counts, that never goes
/// below zero: the modified Cox interval for the mean of a log-normal sample (Olsson 2005),
/// exp(m + s²/2 ± t_{0.975, n−1} · √(s²/n + s⁴/(2(n − 1)))), with m and s the mean and sample
/// standard deviation of ln v. exp(m + s²/2) is the log-normal mean, and the square root is the
/// standard error of m + s²/2. Deterministic (no resampling), and positive at both ends; NaN for
/// fewer than two values or when a value is not finite and positive.
pub fn positive_mean_interval(values: &[f64]) -> (f64, f64) {
    let Some((n, m, var)) = log_moments(values) else {
        return (f64::NAN, f64::NAN);
    };
    let centre = m + var / 2.0;
    let half = t_975(n - 1) * (var / n as f64 + var * var / (2.0 * (n - 1) as f64)).sqrt();
    ((centre - half).exp(), (centre + half).exp())
}

/// The p-quantile of sorted values, interpolating linearly between order statistics.
fn quantile(sorted: &[f64], p: f64) -> f64 {
    match sorted.len() {
        0 => f64::NAN,
        n => {
            let h = (n - 1) as f64 * p;
            let lo = h.floor() as usize;
            let hi = h.ceil() as usize;
            if lo == hi || sorted[lo] == sorted[hi] {
                sorted[lo]
            } else {
                sorted[lo] + (h - lo as f64) * (sorted[hi] - sorted[lo])
            }
        }
    }
}

/// A curve over runs: the statistics at each iteration n, in increasing n.
pub type Curve = Vec<(u64, Stat)>;

/// Builds a curve from per-run `(n, value)` points; `None` values are left out.
pub fn curve(points: impl IntoIterator<Item = (u64, Option<f64>)>) -> Curve {
    let mut by_n: BTreeMap<u64, Vec<f64>> = BTreeMap::new();
    for (n, value) in points {
        by_n.entry(n).or_default().extend(value);
    }
    by_n.into_iter()
        .map(|(n, values)| (n, Stat::of(&values)))
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[track_caller]
    fn check(values: &[f64], mean: f64, std: f64, half: f64, median: f64) {
        let s = Stat::of(values);
        let close = |a: f64, b: f64| (a.is_nan() && b.is_nan()) || a == b || (a - b).abs() < 1e-9;
        assert!(close(s.mean, mean), "mean {} != {mean}", s.mean);
        assert!(close(s.std, std), "std {} != {std}", s.std);
        assert!(close(s.ci_high - s.mean, half) || (half.is_nan() && s.ci_high.is_nan()));
        assert!(close(s.median, median), "median {} != {median}", s.median);
    }

    #[test]
    fn stats_by_hand() {
        // 1, 2, 3, 4: mean 2.5, ss = 5, var 5/3, t_{0.975,3} = 3.182446.
        let sd = (5.0_f64 / 3.0).sqrt();
        check(&[4.0, 1.0, 3.0, 2.0], 2.5, sd, 3.182446 * sd / 2.0, 2.5);
        check(&[7.0], 7.0, f64::NAN, f64::NAN, 7.0);
        check(
            &[1.0, f64::INFINITY, 3.0],
            f64::INFINITY,
            f64::NAN,
            f64::NAN,
            3.0,
        );
        check(&[5.0, 5.0], 5.0, 0.0, 0.0, 5.0);
    }

    #[test]
    fn log_interval_by_hand() {
        // ln of 1, e², e⁴ is 0, 2, 4: mean 2, sd 2, t_{0.975,2} = 4.302653, half = t · 2 / √3.
        let e = std::f64::consts::E;
        let s = Stat::of(&[1.0, e * e, e.powi(4)]);
        let half = 4.302653 * 2.0 / 3f64.sqrt();
        assert!((s.log_ci_low.ln() - (2.0 - half)).abs() < 1e-12);
        assert!((s.log_ci_high.ln() - (2.0 + half)).abs() < 1e-12);
        // The arithmetic interval of the same values reaches below zero; this one cannot.
        assert!(s.ci_low < 0.0 && s.log_ci_low > 0.0);
        // Undefined for one value, a zero or an infinite value.
        for values in [&[3.0][..], &[0.0, 1.0], &[1.0, f64::INFINITY]] {
            let s = Stat::of(values);
            assert!(
                s.log_ci_low.is_nan() && s.log_ci_high.is_nan(),
                "{values:?}"
            );
        }
    }

    /// Values whose t-interval of the mean goes below zero (the quick report's Table I saw
    /// "4,216 (−7,416 – 15,849)"): the count interval stays positive, is the formula worked by
    /// hand, and holds the sample mean.
    #[test]
    fn count_interval_stays_above_zero() {
        let values = [300.0, 900.0, 11_500.0];
        let s = Stat::of(&values);
        assert!(s.ci_low < 0.0, "the t-interval goes below zero: {s:?}");
        let (lo, hi) = positive_mean_interval(&values);
        // By hand: ln v = 5.703782, 6.802395, 9.350102; m = 7.285427, s² = 3.498902;
        // centre m + s²/2 = 9.034877; half = t(0.975, 2) · √(s²/3 + s⁴/4) = 4.302653 · 2.055938,
        // so the interval is about 1.2079 – 5.8285e7 (wide: three runs, a wide spread).
        let logs = values.map(f64::ln);
        let m = logs.iter().sum::<f64>() / 3.0;
        let var = logs.iter().map(|l| (l - m).powi(2)).sum::<f64>() / 2.0;
        assert!(
            (m - 7.285_427).abs() < 1e-5 && (var - 3.498_902).abs() < 1e-5,
            "{m} {var}"
        );
        let half = 4.302_653 * (var / 3.0 + var * var / 4.0).sqrt();
        assert!((half - 4.302_653 * 2.055_938).abs() < 1e-5, "{half}");
        assert!(
            (lo - (m + var / 2.0 - half).exp()).abs() < 1e-5 * lo,
            "{lo}"
        );
        assert!(
            (hi - (m + var / 2.0 + half).exp()).abs() < 1e-5 * hi,
            "{hi}"
        );
        assert!(
            (lo - 1.207_91).abs() < 1e-4 && (hi / 5.828_546e7 - 1.0).abs() < 1e-5,
            "{lo} {hi}"
        );
        assert!(
            lo > 0.0 && lo < s.mean && s.mean < hi,
            "{lo} {} {hi}",
            s.mean
        );
        // Equal values: a point; a zero or fewer than two values: undefined.
        let (a, b) = positive_mean_interval(&[4.0, 4.0, 4.0]);
        assert!((a - 4.0).abs() < 1e-12 && (b - 4.0).abs() < 1e-12);
        assert!(positive_mean_interval(&[0.0, 5.0]).0.is_nan());
        assert!(positive_mean_interval(&[5.0]).1.is_nan());
    }

    #[test]
    fn t_quantiles() {
        // Independent values of t_{0.975, df} (computed by numerical integration of the density).
        for (df, t) in [
            (1, 12.706205),
            (9, 2.262157),
            (19, 2.093024),
            (31, 2.039513),
            (40, 2.021075),
            (60, 2.000298),
            (120, 1.979930),
        ] {
            assert!(
                (t_975(df) - t).abs() < 2e-6,
                "df {df}: {} != {t}",
                t_975(df)
            );
        }
    }

    #[test]
    fn quartiles_interpolate() {
        let s = Stat::of(&[1.0, 2.0, 3.0, 4.0, 5.0]);
        assert_eq!((s.q1, s.median, s.q3), (2.0, 3.0, 4.0));
        let s = Stat::of(&[0.0, 10.0]);
        assert_eq!((s.q1, s.median, s.q3), (2.5, 5.0, 7.5));
    }
}
