//! Numerical quadrature used by the analytic models: fixed Gauss-Legendre rules and a globally adaptive
//! Gauss-Kronrod (G7/K15) integrator with user breakpoints.

use std::f64::consts::PI;

/// An n-point Gauss-Legendre rule on [-1, 1] (nodes and weights computed by Newton iteration).
#[derive(Clone, Debug)]
pub(crate) struct GaussLegendre {
    nodes_and_weights: Vec<(f64, f64)>,
}

impl GaussLegendre {
    /// Builds the rule with `order` points (at least 1).
    pub(crate) fn new(order: usize) -> Self {
        let n = order.max(1);
        let nf = n as f64;
        let mut nodes_and_weights = Vec::with_capacity(n);
        for i in 0..n.div_ceil(2) {
            let mut z = (PI * (i as f64 + 0.75) / (nf + 0.5)).cos();
            let mut derivative = 1.0;
            for _ in 0..100 {
                let (value, slope) = legendre_and_derivative(n, z);
                derivative = slope;
                let step = value / slope;
                z -= step;
                if step.abs() < 1e-16 {
                    break;
                }
            }
            let (_, slope) = legendre_and_derivative(n, z);
            if slope.is_finite() {
                derivative = slope;
            }
            let weight = 2.0 / ((1.0 - z * z) * derivative * derivative);
            nodes_and_weights.push((z, weight));
            if 2 * i + 1 != n {
                nodes_and_weights.push((-z, weight));
            }
        }
        Self { nodes_and_weights }
    }

    /// Integral of `f` over [a, b].
    pub(crate) fn integrate<F: FnMut(f64) -> f64>(&self, a: f64, b: f64, mut f: F) -> f64 {
        let half = 0.5 * (b - a);
        let centre = 0.5 * (a + b);
        let sum: f64 = self
            .nodes_and_weights
            .iter()
            .map(|&(node, weight)| weight * f(centre + half * node))
            .sum();
        sum * half
    }
}

/// P_n(z) and P_n'(z) by the three-term recurrence.
fn legendre_and_derivative(n: usize, z: f64) -> (f64, f64) {
    let mut p_current = 1.0;
    let mut p_previous = 0.0;
    for j in 1..=n {
        let jf = j as f64;
        let p_older = p_previous;
        p_previous = p_current;
        p_current = ((2.0 * jf - 1.0) * z * p_previous - (jf - 1.0) * p_older) / jf;
    }
    let nf = n as f64;
    let derivative = nf * (z * p_current - p_previous) / (z * z - 1.0);
    (p_current, derivative)
}

/// Kronrod abscissae of the 15-point rule (QUADPACK qk15), the last one is the centre.
const KRONROD_NODES: [f64; 8] = [
    0.991_455_371_120_812_6,
    0.949_107_912_342_758_5,
    0.864_864_423_359_769_1,
    0.741_531_185_599_394_4,
    0.586_087_235_467_691_1,
    0.405_845_151_377_397_2,
    0.207_784_955_007_898_5,
    0.0,
];
/// Kronrod weights matching `KRONROD_NODES`.
const KRONROD_WEIGHTS: [f64; 8] = [
    0.022_935_322_010_529_22,
    0.063_092_092_629_978_55,
    0.104_790_010_322_250_18,
    0.140_653_259_715_525_92,
    0.169_004_726_639_267_9,
    0.190_350_578_064_785_4,
    0.204_432_940_075_298_9,
    0.209_482_141_084_727_83,
];
/// Gauss 7-point weights, at the odd Kronrod nodes (1, 3, 5, 7).
const GAUSS_WEIGHTS: [f64; 4] = [
    0.129_484_966_168_869_7,
    0.279_705_391_489_276_7,
    0.381_830_050_505_118_9,
    0.417_959_183_673_469_4,
];

/// One G7/K15 panel: (Kronrod estimate, |Kronrod - Gauss|).
fn kronrod_panel<F: FnMut(f64) -> f64>(f: &mut F, a: f64, b: f64) -> (f64, f64) {
    let half = 0.5 * (b - a);
    let centre = 0.5 * (a + b);
    let centre_value = f(centre);
    let mut kronrod = KRONROD_WEIGHTS[7] * centre_value;
    let mut gauss = GAUSS_WEIGHTS[3] * centre_value;
    for (index, (&node, &weight)) in KRONROD_NODES
        .iter()
        .zip(KRONROD_WEIGHTS.iter())
        .take(7)
        .enumerate()
    {
        let pair = f(centre - half * node) + f(centre + half * node);
        kronrod += weight * pair;
        if index % 2 == 1 {
            gauss += GAUSS_WEIGHTS[index / 2] * pair;
        }
    }
    (kronrod * half, ((kronrod - gauss) * half).abs())
}

/// Tolerances and work limit of [`integrate_adaptive`].
#[derive(Clone, Copy, Debug)]
pub(crate) struct AdaptiveTolerance {
    pub(crate) absolute: f64,
    pub(crate) relative: f64,
    pub(crate) max_panels: usize,
}

/// Globally adaptive G7/K15 quadrature of `f` over the sorted `breakpoints` (first = lower limit,
/// last = upper limit; non-increasing neighbours are skipped). The panel with the largest error estimate
/// is bisected until the total estimate is below `max(absolute, relative * |integral|)` or the panel
/// budget is spent.
pub(crate) fn integrate_adaptive<F: FnMut(f64) -> f64>(
    mut f: F,
    breakpoints: &[f64],
    tolerance: AdaptiveTolerance,
) -> f64 {
    let mut panels: Vec<(f64, f64, f64, f64)> =
        Vec::with_capacity(tolerance.max_panels + breakpoints.len());
    for pair in breakpoints.windows(2) {
        if let [a, b] = pair {
            if b > a {
                let (value, error) = kronrod_panel(&mut f, *a, *b);
                panels.push((*a, *b, value, error));
            }
        }
    }
    loop {
        let total: f64 = panels.iter().map(|panel| panel.2).sum();
        let error: f64 = panels.iter().map(|panel| panel.3).sum();
        if error.is_nan()
            || error <= tolerance.absolute.max(tolerance.relative * total.abs())
            || panels.len() >= tolerance.max_panels
        {
            return total;
        }
        let mut worst = 0;
        let mut worst_error = f64::NEG_INFINITY;
        for (index, panel) in panels.iter().enumerate() {
            if panel.3 > worst_error {
                worst_error = panel.3;
                worst = index;
            }
        }
        let (a, b) = match panels.get(worst) {
            Some(panel) => (panel.0, panel.1),
            None => return total,
        };
        let middle = 0.5 * (a + b);
        if !(middle > a && middle < b) {
            return total; // interval no longer divisible in floating point
        }
        let (left_value, left_error) = kronrod_panel(&mut f, a, middle);
        let (right_value, right_error) = kronrod_panel(&mut f, middle, b);
        panels.swap_remove(worst);
        panels.push((a, middle, left_value, left_error));
        panels.push((middle, b, right_value, right_error));
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn gauss_legendre_is_exact_for_polynomials_of_degree_2n_minus_1() {
        for order in [1usize, 2, 5, 16, 64] {
            let rule = GaussLegendre::new(order);
            let degree = 2 * order - 1;
            for power in [0usize, degree.saturating_sub(1), degree] {
                let exact = if power % 2 == 0 {
                    2.0 / (power as f64 + 1.0)
                } else {
                    0.0
                };
                let value = rule.integrate(-1.0, 1.0, |x| x.powi(power as i32));
                assert!(
                    (value - exact).abs() < 1e-13,
                    "order {order} power {power}: {value}"
                );
            }
            // one degree more is not exact for low orders (the rule is not accidentally a higher one)
            if order <= 5 {
                let power = 2 * order;
                let exact = 2.0 / (power as f64 + 1.0);
                let value = rule.integrate(-1.0, 1.0, |x| x.powi(power as i32));
                assert!((value - exact).abs() > 1e-6, "order {order}");
            }
        }
    }

    #[test]
    fn kronrod_panel_is_exact_to_degree_22_and_gauss_to_13() {
        let mut f22 = |x: f64| x.powi(22);
        let (kronrod, _) = kronrod_panel(&mut f22, -1.0, 1.0);
        assert!((kronrod - 2.0 / 23.0).abs() < 1e-14, "{kronrod}");
        let mut f12 = |x: f64| x.powi(12) + x.powi(13);
        let (kronrod, error) = kronrod_panel(&mut f12, -1.0, 1.0);
        assert!((kronrod - 2.0 / 13.0).abs() < 1e-14);
        assert!(
            error < 1e-14,
            "Gauss 7 must be exact for degree 13: {error}"
        );
    }

    #[test]
    fn adaptive_integrates_a_narrow_peak_and_a_kink() {
        let tolerance = AdaptiveTolerance {
            absolute: 1e-14,
            relative: 1e-11,
            max_panels: 400,
        };
        let width = 1e-3;
        let peak = integrate_adaptive(
            |x: f64| (-(x - 0.3) * (x - 0.3) / (width * width)).exp(),
            &[0.0, 0.3, 1.0],
            tolerance,
        );
        assert!((peak - width * PI.sqrt()).abs() < 1e-12, "{peak}");
        let kink = integrate_adaptive(|x: f64| (x - 1.0 / 3.0).abs(), &[0.0, 1.0], tolerance);
        assert!((kink - 5.0 / 18.0).abs() < 1e-10, "{kink}");
    }
}
