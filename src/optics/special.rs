//! Special functions the scattering models need (the standard library has no `erf`).
//!
//! `erfc` uses the positive-term series `erf(x) = 2/sqrt(pi) exp(-x^2) sum 2^n x^(2n+1) / (2n+1)!!`
//! below x = 3 and the Laplace continued fraction above; both are accurate to about 1e-15 relative
//! (series region, absolute) which is far below what the models need.

use std::f64::consts::PI;

/// Depth of the backward-evaluated continued fraction (ample for x >= 3).
const CONTINUED_FRACTION_DEPTH: u32 = 80;
/// Below this the series is used, above it the continued fraction.
const SERIES_LIMIT: f64 = 3.0;

/// The error function erf(x).
pub fn erf(x: f64) -> f64 {
    if x.is_nan() {
        return f64::NAN;
    }
    if x < 0.0 {
        return -erf(-x);
    }
    if x < SERIES_LIMIT {
        erf_series(x)
    } else {
        1.0 - erfc(x)
    }
}

/// The complementary error function erfc(x) = 1 - erf(x), accurate in relative terms for large x.
pub fn erfc(x: f64) -> f64 {
    if x.is_nan() {
        return f64::NAN;
    }
    if x < 0.0 {
        return 2.0 - erfc(-x);
    }
    if x < SERIES_LIMIT {
        return 1.0 - erf_series(x);
    }
    if x > 27.3 {
        return 0.0; // exp(-x^2) underflows
    }
    (-x * x).exp() / (PI.sqrt() * continued_fraction_denominator(x))
}

/// Positive-term series for erf, x >= 0 (no cancellation).
fn erf_series(x: f64) -> f64 {
    let x2 = x * x;
    let mut term = x;
    let mut sum = x;
    let mut n = 0.0_f64;
    while n < 200.0 {
        term *= 2.0 * x2 / (2.0 * n + 3.0);
        sum += term;
        if term < 1e-17 * sum {
            break;
        }
        n += 1.0;
    }
    (2.0 / PI.sqrt() * (-x2).exp() * sum).min(1.0)
}

/// The denominator `f(x)` of `erfc(x) = exp(-x^2) / (sqrt(pi) f(x))`,
/// `f(x) = x + (1/2)/(x + 1/(x + (3/2)/(x + 2/(x + ...))))`, for x >= 3.
pub(crate) fn continued_fraction_denominator(x: f64) -> f64 {
    let mut f = x;
    let mut j = CONTINUED_FRACTION_DEPTH;
    while j > 0 {
        f = x + 0.5 * f64::from(j) / f;
        j -= 1;
    }
    f
}

/// `exp(-a^2) / (a sqrt(pi)) - erfc(a)` for a > 0, without cancellation at large a
/// (twice the Smith Lambda of the Beckmann distribution).
pub(crate) fn smith_difference(a: f64) -> f64 {
    if a.is_nan() {
        return f64::NAN;
    }
    if a < SERIES_LIMIT {
        return ((-a * a).exp() / (a * PI.sqrt()) - erfc(a)).max(0.0);
    }
    if a > 27.3 {
        return 0.0;
    }
    let f = continued_fraction_denominator(a);
    (-a * a).exp() / PI.sqrt() * ((f - a) / (a * f))
}

/// True for zero, negative and NaN values (the guard of every model parameter that must be positive).
#[inline]
pub(crate) fn not_positive(value: f64) -> bool {
    value.is_nan() || value <= 0.0
}

#[cfg(test)]
mod tests {
    use super::*;

    // Reference values: Abramowitz & Stegun table 7.1 / any erf table (15+ digits).
    #[test]
    fn erf_matches_tabulated_values() {
        let cases = [
            (0.1, 0.1124629160182849),
            (0.5, 0.5204998778130465),
            (1.0, 0.8427007929497149),
            (2.0, 0.9953222650189527),
            (2.9, 0.9999589021219005),
        ];
        for (x, expected) in cases {
            assert!((erf(x) - expected).abs() < 1e-14, "erf({x}) = {}", erf(x));
            assert!((erf(-x) + expected).abs() < 1e-14);
        }
    }

    #[test]
    fn erfc_is_accurate_in_the_tail() {
        let cases = [
            (3.0, 2.209049699858544e-05),
            (3.5, 7.430983723414128e-07),
            (5.0, 1.537459794428035e-12),
            (10.0, 2.088487583762545e-45),
        ];
        for (x, expected) in cases {
            let value = erfc(x);
            assert!(
                ((value - expected) / expected).abs() < 1e-12,
                "erfc({x}) = {value}"
            );
        }
        // continuity across the switch between series and continued fraction
        let below = erfc(SERIES_LIMIT - 1e-12);
        let above = erfc(SERIES_LIMIT);
        assert!(((below - above) / above).abs() < 1e-9);
    }

    #[test]
    fn smith_difference_is_continuous_and_positive() {
        let below = smith_difference(SERIES_LIMIT - 1e-12);
        let above = smith_difference(SERIES_LIMIT);
        assert!(((below - above) / above).abs() < 1e-6, "{below} vs {above}");
        // asymptotic form exp(-a^2)/(2 a^3 sqrt(pi)) (1 - 3/(2a^2) + ...)
        let a: f64 = 6.0;
        let asymptotic = (-a * a).exp() / (2.0 * a * a * a * PI.sqrt())
            * (1.0 - 1.5 / (a * a) + 15.0 / (4.0 * a.powi(4)));
        assert!(((smith_difference(a) - asymptotic) / asymptotic).abs() < 2e-3);
    }
}
