//! Inverse trigonometric functions for the per-ray tally, without the libm call.
//!
//! The exit tally needs the in-plane angle of every escaping ray (an `atan2`) and its out-of-plane
//! angle (an `asin`); through libm these cost more than the ray's whole intersection. The rational
//! approximation below is the Cephes `atan` (S. L. Moshier), accurate to about 1e-16 relative on
//! [0, 0.66] after the usual range reduction; the tests compare it with the standard library.

use std::f64::consts::{FRAC_PI_2, FRAC_PI_4, PI};

/// floor(x) as an integer without the library call (baseline x86-64 has no rounding instruction):
/// the cast truncates towards zero. For |x| < 2^53; NaN gives 0.
#[inline(always)]
pub(crate) fn fast_floor(x: f64) -> i64 {
    let t = x as i64;
    if (t as f64) > x {
        t - 1
    } else {
        t
    }
}

/// ceil(x) as an integer, like [`fast_floor`].
#[inline(always)]
pub(crate) fn fast_ceil(x: f64) -> i64 {
    let t = x as i64;
    if (t as f64) < x {
        t + 1
    } else {
        t
    }
}

/// The part of pi/2 that f64 rounding drops (Cephes MOREBITS).
const MORE_BITS: f64 = 6.123_233_995_736_766e-17;
/// tan(3 pi / 8).
const TAN_3PI_8: f64 = 2.414_213_562_373_095;

const P: [f64; 5] = [
    -8.750_608_600_031_904e-1,
    -1.615_753_718_733_365e1,
    -7.500_855_792_314_705e1,
    -1.228_866_684_490_136e2,
    -6.485_021_904_942_025e1,
];
const Q: [f64; 5] = [
    2.485_846_490_142_306e1,
    1.650_270_098_316_988e2,
    4.328_810_604_912_903e2,
    4.853_903_996_359_137e2,
    1.945_506_571_482_614e2,
];

/// atan(n / d) for 0 <= n and 0 < d. The range is reduced on n and d themselves, so that the quotient
/// is taken once: a steep direction (n / d > tan(3 pi / 8)) would otherwise divide three times in a
/// row (n / d, then -1 / x, then the rational function), and the tally waits on that chain for every
/// ray that leaves near the horizon, as at the paper's 75 deg.
#[inline(always)]
fn atan_of_quotient(n: f64, d: f64) -> f64 {
    let (offset, extra, w) = if n > TAN_3PI_8 * d {
        (FRAC_PI_2, MORE_BITS, -d / n)
    } else if n > 0.66 * d {
        (FRAC_PI_4, 0.5 * MORE_BITS, (n - d) / (n + d))
    } else {
        (0.0, 0.0, n / d)
    };
    let z = w * w;
    let p = (((P[0] * z + P[1]) * z + P[2]) * z + P[3]) * z + P[4];
    let q = ((((z + Q[0]) * z + Q[1]) * z + Q[2]) * z + Q[3]) * z + Q[4];
    offset + (w * z * p / q + w + extra)
}

/// The angle of (x, y) from +x in (-pi, pi], like `f64::atan2` (finite inputs).
#[inline]
pub(crate) fn atan2(y: f64, x: f64) -> f64 {
    if x == 0.0 {
        return if y > 0.0 {
            FRAC_PI_2
        } else if y < 0.0 {
            -FRAC_PI_2
        } else {
            0.0
        };
    }
    let (ay, ax) = (y.abs(), x.abs());
    // (ay - ax) / (ay + ax) and the comparisons stay finite below: inputs beyond 1e300 are scaled.
    // Two calls rather than one on scaled inputs: the single call does not inline well into the
    // chunk loop (docs/performance.md).
    let base = if ay.max(ax) > 1e300 {
        atan_of_quotient(ay * 1e-10, ax * 1e-10)
    } else {
        atan_of_quotient(ay, ax)
    };
    match (x > 0.0, y >= 0.0) {
        (true, true) => base,
        (true, false) => -base,
        (false, true) => PI - base,
        (false, false) => base - PI,
    }
}

/// Cephes `asin` (S. L. Moshier): asin(x) = x + x z P(z) / Q(z), z = x^2, for |x| <= 0.625 (peak
/// relative error 1.2e-17). Q is monic: its leading 1 is not stored.
const ASIN_P: [f64; 6] = [
    4.253_011_369_004_428e-3,
    -6.019_598_008_014_124e-1,
    5.444_622_390_564_711,
    -1.626_247_967_210_700_2e1,
    1.956_261_983_317_594_8e1,
    -8.198_089_802_484_825,
];
const ASIN_Q: [f64; 5] = [
    -1.474_091_372_988_853_8e1,
    7.049_610_280_856_842e1,
    -1.471_791_292_232_726e2,
    1.395_105_614_657_485_7e2,
    -4.918_853_881_490_881e1,
];

/// asin(s) for s in [-1, 1] (clamped). Near zero, where the exit lobe's out-of-plane angles are, a
/// rational function of s^2 with one division; beyond 0.625 the arc tangent of s / sqrt(1 - s^2).
#[inline]
pub(crate) fn asin(s: f64) -> f64 {
    let s = s.clamp(-1.0, 1.0);
    if s.abs() <= 0.625 {
        let z = s * s;
        let p = ((((ASIN_P[0] * z + ASIN_P[1]) * z + ASIN_P[2]) * z + ASIN_P[3]) * z + ASIN_P[4])
            * z
            + ASIN_P[5];
        let q =
            ((((z + ASIN_Q[0]) * z + ASIN_Q[1]) * z + ASIN_Q[2]) * z + ASIN_Q[3]) * z + ASIN_Q[4];
        return s + s * (z * p / q);
    }
    atan2(s, ((1.0 - s) * (1.0 + s)).max(0.0).sqrt())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn atan2_matches_the_standard_library_everywhere() {
        let mut worst = 0.0f64;
        let n = 2000;
        for i in 0..n {
            let a = -PI + 2.0 * PI * (i as f64 + 0.37) / n as f64;
            for r in [1e-300, 1e-9, 0.5, 1.0, 3.0, 1e12, 1e305] {
                let (y, x) = (r * a.sin(), r * a.cos());
                let error = (atan2(y, x) - y.atan2(x)).abs();
                worst = worst.max(error);
            }
        }
        // Dense near the reduction boundaries (0.66 and tan(3 pi / 8)) and near the axes.
        for x in [
            0.66,
            0.660_000_001,
            TAN_3PI_8,
            TAN_3PI_8 * (1.0 + 1e-12),
            1e-12,
            1e12,
        ] {
            for (sy, sx) in [(1.0, 1.0), (-1.0, 1.0), (1.0, -1.0), (-1.0, -1.0)] {
                worst = worst.max((atan2(sy * x, sx) - (sy * x).atan2(sx)).abs());
            }
        }
        assert!(worst < 1e-15, "largest difference {worst:e}"); // 2 ulp at pi
        assert_eq!(atan2(0.0, 1.0), 0.0);
        assert_eq!(atan2(1.0, 0.0), FRAC_PI_2);
        assert_eq!(atan2(-1.0, 0.0), -FRAC_PI_2);
        assert!((atan2(0.0, -1.0) - PI).abs() < 1e-15);
    }

    #[test]
    fn asin_matches_the_standard_library() {
        let mut worst = 0.0f64;
        for i in 0..=20_000 {
            let s = -1.0 + 2.0 * i as f64 / 20_000.0;
            worst = worst.max((asin(s) - s.asin()).abs());
        }
        // Both sides of the switch between the two forms, and tiny arguments.
        for s in [0.625, 0.625f64.next_up(), 0.624_999_999, 1e-9, 1e-300, 0.0] {
            for s in [s, -s] {
                let relative = (asin(s) - s.asin()).abs() / s.asin().abs().max(1e-300);
                assert!(relative < 4e-16, "asin({s:e}) off by {relative:e}");
            }
        }
        assert!(worst < 1e-15, "largest difference {worst:e}");
        assert_eq!(asin(1.5), FRAC_PI_2);
    }
}
