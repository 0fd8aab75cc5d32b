//! How well simulated values agree with measured ones, and how sure a mean over maps is: the
//! statistics a grade study reports beside the paper's Tables 2 and 3 (docs/physics.md, "Grade
//! studies").
//!
//! * [`r_squared_identity`]: the coefficient of determination of the line y = x, `1 - Σ (s - m)² /
//!   Σ (m - mean m)²`: 1 when every simulated value equals its measured one, 0 when the simulation
//!   is no better than the measured mean, negative when worse. It is not the square of a
//!   correlation: a simulation off by a constant factor scores low even when it ranks perfectly.
//! * [`ranking_matches`]: whether the simulation orders the grades as the measurement does. Grades
//!   whose measured values are equal (the paper's Q- and JET- both read 0.02) may come in either
//!   order.
//! * [`spearman`]: the rank correlation (Pearson's correlation of the ranks, tied values sharing
//!   their mean rank).
//! * [`mean_confidence_interval`]: Student's t interval of a mean over maps, which the paper does
//!   not give.

/// `1 - Σ (s - m)² / Σ (m - mean m)²` over the pairs `(simulated, measured)`; None with fewer than
/// two pairs, when the measured values are all equal (the fraction is undefined), or when a value
/// is not finite.
pub fn r_squared_identity(pairs: &[(f64, f64)]) -> Option<f64> {
    if pairs.len() < 2 || pairs.iter().any(|(s, m)| !(s.is_finite() && m.is_finite())) {
        return None;
    }
    let mean = pairs.iter().map(|p| p.1).sum::<f64>() / pairs.len() as f64;
    let total: f64 = pairs.iter().map(|p| (p.1 - mean).powi(2)).sum();
    let residual: f64 = pairs.iter().map(|p| (p.0 - p.1).powi(2)).sum();
    (total > 0.0).then(|| 1.0 - residual / total)
}

/// Whether, for every two pairs whose measured values differ, the simulated values differ in the
/// same direction (a tie in the simulation where the measurement differs is a mismatch); None with
/// fewer than two pairs or a value that is not finite.
pub fn ranking_matches(pairs: &[(f64, f64)]) -> Option<bool> {
    if pairs.len() < 2 || pairs.iter().any(|(s, m)| !(s.is_finite() && m.is_finite())) {
        return None;
    }
    for (k, a) in pairs.iter().enumerate() {
        for b in &pairs[k + 1..] {
            let measured = a.1.total_cmp(&b.1);
            if measured != std::cmp::Ordering::Equal && a.0.total_cmp(&b.0) != measured {
                return Some(false);
            }
        }
    }
    Some(true)
}

/// Spearman's rank correlation of the pairs; None with fewer than two pairs, a value that is not
/// finite, or when either side has all its values equal.
pub fn spearman(pairs: &[(f64, f64)]) -> Option<f64> {
    if pairs.len() < 2 || pairs.iter().any(|(s, m)| !(s.is_finite() && m.is_finite())) {
        return None;
    }
    let simulated = ranks(&pairs.iter().map(|p| p.0).collect::<Vec<_>>());
    let measured = ranks(&pairs.iter().map(|p| p.1).collect::<Vec<_>>());
    pearson(&simulated, &measured)
}

/// Ranks from 1, tied values sharing the mean of their ranks.
fn ranks(values: &[f64]) -> Vec<f64> {
    let mut order: Vec<usize> = (0..values.len()).collect();
    order.sort_by(|&a, &b| values[a].total_cmp(&values[b]));
    let mut ranks = vec![0.0; values.len()];
    let mut start = 0;
    while start < order.len() {
        let mut end = start + 1;
        while end < order.len() && values[order[end]] == values[order[start]] {
            end += 1;
        }
        // Positions start..end (0-based) hold ranks start+1 ..= end: their mean.
        let shared = (start + end + 1) as f64 / 2.0;
        for &k in &order[start..end] {
            ranks[k] = shared;
        }
        start = end;
    }
    ranks
}

fn pearson(a: &[f64], b: &[f64]) -> Option<f64> {
    let n = a.len() as f64;
    let (mean_a, mean_b) = (a.iter().sum::<f64>() / n, b.iter().sum::<f64>() / n);
    let covariance: f64 = a
        .iter()
        .zip(b)
        .map(|(x, y)| (x - mean_a) * (y - mean_b))
        .sum();
    let spread_a: f64 = a.iter().map(|x| (x - mean_a).powi(2)).sum();
    let spread_b: f64 = b.iter().map(|y| (y - mean_b).powi(2)).sum();
    (spread_a > 0.0 && spread_b > 0.0).then(|| covariance / (spread_a * spread_b).sqrt())
}

/// The 95 % confidence interval of the mean of `values` (Student's t with n - 1 degrees of
/// freedom: mean ± t · s / √n); None with fewer than two values or a value that is not finite.
pub fn mean_confidence_interval(values: &[f64]) -> Option<(f64, f64)> {
    let n = values.len();
    if n < 2 || values.iter().any(|v| !v.is_finite()) {
        return None;
    }
    let mean = values.iter().sum::<f64>() / n as f64;
    let variance = values.iter().map(|v| (v - mean).powi(2)).sum::<f64>() / (n - 1) as f64;
    let half = student_t_975(n - 1) * (variance / n as f64).sqrt();
    Some((mean - half, mean + half))
}

/// The 0.975 quantile of Student's t with `dof` degrees of freedom (a two-sided 95 % interval):
/// tabulated to 30, then the Cornish-Fisher expansion about the normal quantile (error below 1e-4
/// from 30 on).
pub fn student_t_975(dof: usize) -> f64 {
    const TABLE: [f64; 30] = [
        12.706, 4.303, 3.182, 2.776, 2.571, 2.447, 2.365, 2.306, 2.262, 2.228, 2.201, 2.179, 2.160,
        2.145, 2.131, 2.120, 2.110, 2.101, 2.093, 2.086, 2.080, 2.074, 2.069, 2.064, 2.060, 2.056,
        2.052, 2.048, 2.045, 2.042,
    ];
    if dof == 0 {
        return f64::INFINITY;
    }
    if dof <= TABLE.len() {
        return TABLE[dof - 1];
    }
    let z: f64 = 1.959_963_984_540_054;
    let v = dof as f64;
    z + (z.powi(3) + z) / (4.0 * v)
        + (5.0 * z.powi(5) + 16.0 * z.powi(3) + 3.0 * z) / (96.0 * v * v)
        + (3.0 * z.powi(7) + 19.0 * z.powi(5) + 17.0 * z.powi(3) - 15.0 * z) / (384.0 * v.powi(3))
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Worked by hand: measured 1, 2, 3 (mean 2, Σ (m - 2)² = 2), simulated 1.1, 1.8, 3.3:
    /// residuals 0.1, -0.2, 0.3, Σ² = 0.14, R² = 1 - 0.14 / 2 = 0.93.
    #[test]
    fn r_squared_of_the_identity_line_by_hand() {
        let pairs = [(1.1, 1.0), (1.8, 2.0), (3.3, 3.0)];
        assert!((r_squared_identity(&pairs).unwrap() - 0.93).abs() < 1e-12);
        // A perfect simulation scores 1; the measured mean everywhere scores 0.
        assert_eq!(r_squared_identity(&[(1.0, 1.0), (2.0, 2.0)]), Some(1.0));
        assert_eq!(r_squared_identity(&[(1.5, 1.0), (1.5, 2.0)]), Some(0.0));
        // Twice the measured values: ranks perfectly, R² = 1 - (1 + 4 + 9) / 2 = -6.
        let doubled = [(2.0, 1.0), (4.0, 2.0), (6.0, 3.0)];
        assert!((r_squared_identity(&doubled).unwrap() + 6.0).abs() < 1e-12);
        assert_eq!(ranking_matches(&doubled), Some(true));
        assert_eq!(r_squared_identity(&[(1.0, 2.0)]), None);
        assert_eq!(r_squared_identity(&[(1.0, 2.0), (3.0, 2.0)]), None);
        assert_eq!(r_squared_identity(&[(f64::NAN, 1.0), (3.0, 2.0)]), None);
    }

    /// The paper's Table 2 at x50 (ray tracing 0.04, 0.05, 0.33, 0.04, 1.00 against the goniometer's
    /// 0.02, 0.05, 0.26, 0.02, 1.00 for Q-, Q+, C, JET-, JET+): by hand, Σ (s - m)² = 0.0004 + 0 +
    /// 0.0049 + 0.0004 + 0 = 0.0057; mean m = 0.27, Σ (m - 0.27)² = 0.0625 + 0.0484 + 0.0001 +
    /// 0.0625 + 0.5329 = 0.7064; R² = 1 - 0.0057 / 0.7064 = 0.99193.
    #[test]
    fn the_papers_x50_column_by_hand() {
        let pairs = [
            (0.04, 0.02),
            (0.05, 0.05),
            (0.33, 0.26),
            (0.04, 0.02),
            (1.00, 1.00),
        ];
        let r2 = r_squared_identity(&pairs).unwrap();
        assert!((r2 - (1.0 - 0.0057 / 0.7064)).abs() < 1e-12, "{r2}");
        // Q- and JET- tie in both columns; everything else is in order.
        assert_eq!(ranking_matches(&pairs), Some(true));
        // Ranks: simulated 1.5, 3, 4, 1.5, 5 and measured the same: rank correlation 1.
        assert!((spearman(&pairs).unwrap() - 1.0).abs() < 1e-12);
        // At x5 the paper's Q+ (0.43) comes out above C (0.42): the ranking fails.
        let x5 = [
            (0.36, 0.02),
            (0.43, 0.05),
            (0.42, 0.26),
            (0.25, 0.02),
            (1.0, 1.0),
        ];
        assert_eq!(ranking_matches(&x5), Some(false));
    }

    #[test]
    fn a_tie_in_the_simulation_where_the_measurement_differs_is_a_mismatch() {
        assert_eq!(ranking_matches(&[(1.0, 1.0), (1.0, 2.0)]), Some(false));
        assert_eq!(ranking_matches(&[(2.0, 1.0), (1.0, 1.0)]), Some(true));
        assert_eq!(ranking_matches(&[(2.0, 1.0)]), None);
    }

    /// Reversed order: ρ = -1; ranks with ties by hand: values 10, 20, 20, 30 rank 1, 2.5, 2.5, 4.
    #[test]
    fn rank_correlation_and_tied_ranks() {
        assert_eq!(ranks(&[10.0, 20.0, 20.0, 30.0]), [1.0, 2.5, 2.5, 4.0]);
        assert_eq!(ranks(&[3.0, 1.0, 2.0]), [3.0, 1.0, 2.0]);
        let reversed = [(1.0, 3.0), (2.0, 2.0), (3.0, 1.0)];
        assert!((spearman(&reversed).unwrap() + 1.0).abs() < 1e-12);
        // d = rank differences 0, 1, -1: ρ = 1 - 6 Σd² / (n (n² - 1)) = 1 - 12 / 24 = 0.5.
        let one_swap = [(1.0, 1.0), (3.0, 2.0), (2.0, 3.0)];
        assert!((spearman(&one_swap).unwrap() - 0.5).abs() < 1e-12);
        assert_eq!(spearman(&[(1.0, 1.0), (1.0, 2.0)]), None);
    }

    /// Values 1, 2, 3, 4, 5: mean 3, s = √2.5, t(4) = 2.776: 3 ± 2.776 · √(2.5 / 5).
    #[test]
    fn the_t_interval_by_hand() {
        let (lo, hi) = mean_confidence_interval(&[1.0, 2.0, 3.0, 4.0, 5.0]).unwrap();
        let half = 2.776 * (0.5f64).sqrt();
        assert!((lo - (3.0 - half)).abs() < 1e-12 && (hi - (3.0 + half)).abs() < 1e-12);
        assert_eq!(mean_confidence_interval(&[1.0]), None);
        // The expansion continues the table smoothly and tends to the normal quantile.
        assert!(
            (student_t_975(31) - 2.0395).abs() < 2e-4,
            "{}",
            student_t_975(31)
        );
        assert!(
            (student_t_975(60) - 2.0003).abs() < 2e-4,
            "{}",
            student_t_975(60)
        );
        assert!((student_t_975(120) - 1.9799).abs() < 1e-4);
        assert!((student_t_975(100_000) - 1.96).abs() < 1e-3);
    }
}
