//! Sums over the valid (finite) heights of a map, kept in independent lanes.
//!
//! A sum taken in order is one chain of dependent additions: each waits for the one before, so a
//! pass over a 1280 x 1024 map costs the adder's latency per point. Here every quantity is summed
//! in [`LANES`] partial sums, point `i` going to lane `i % LANES`, and the lanes are added at the
//! end; the additions of a chunk are independent and the compiler turns them into vector
//! instructions. The order is fixed, so the result does not depend on threads or on the machine.
//! Masked points (NaN) add nothing and are not counted.

/// Partial sums kept per quantity.
pub(crate) const LANES: usize = 4;

/// Count, mean, extremes and spread of the valid values of a slice.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct ValidSummary {
    /// Number of finite values.
    pub count: usize,
    /// The smallest (+infinity when there is none).
    pub min: f64,
    /// The largest (-infinity when there is none).
    pub max: f64,
    /// The value the sums are taken about (see [`Summariser::new`]).
    pub shift: f64,
    /// Sum of `value - shift`.
    pub shifted_sum: f64,
    /// Sum of `(value - shift)^2`.
    pub shifted_squares: f64,
}

impl ValidSummary {
    /// Mean of the valid values; `None` when there is none.
    pub fn mean(&self) -> Option<f64> {
        (self.count > 0).then(|| self.shift + self.shifted_sum / self.count as f64)
    }

    /// Population variance of the valid values (Sq^2 of a levelled map); `None` when there is
    /// none. Taken about the shift, so it loses nothing to cancellation while the shift is within
    /// a few standard deviations of the mean.
    pub fn variance(&self) -> Option<f64> {
        (self.count > 0).then(|| {
            let n = self.count as f64;
            let offset = self.shifted_sum / n;
            (self.shifted_squares / n - offset * offset).max(0.0)
        })
    }
}

/// Accumulates a [`ValidSummary`] over values given in pieces (the rows of a map, say). Value `k`
/// of the whole sequence goes to lane `k % LANES` however the pieces are cut, so the summary is
/// the same as [`summarise`] of the values in one piece.
pub(crate) struct Summariser {
    shift: f64,
    count: [f64; LANES],
    min: [f64; LANES],
    max: [f64; LANES],
    sum: [f64; LANES],
    squares: [f64; LANES],
    /// Lane of the next value.
    next_lane: usize,
}

impl Summariser {
    /// Sums about `shift`: a value near the mean (any valid value of a map, or 0 for a levelled
    /// one) keeps the variance free of cancellation.
    pub fn new(shift: f64) -> Self {
        Self {
            shift,
            count: [0.0; LANES],
            min: [f64::INFINITY; LANES],
            max: [f64::NEG_INFINITY; LANES],
            sum: [0.0; LANES],
            squares: [0.0; LANES],
            next_lane: 0,
        }
    }

    #[inline(always)]
    fn add_one(&mut self, lane: usize, v: f64) {
        let valid = v.is_finite();
        let d = if valid { v - self.shift } else { 0.0 };
        self.count[lane] += if valid { 1.0 } else { 0.0 };
        self.sum[lane] += d;
        self.squares[lane] += d * d;
        let low = if valid { v } else { f64::INFINITY };
        let high = if valid { v } else { f64::NEG_INFINITY };
        self.min[lane] = if low < self.min[lane] {
            low
        } else {
            self.min[lane]
        };
        self.max[lane] = if high > self.max[lane] {
            high
        } else {
            self.max[lane]
        };
    }

    /// Adds the next values.
    pub fn add(&mut self, values: &[f64]) {
        // Up to the next whole chunk one at a time, then whole chunks, then the rest.
        let head = ((LANES - self.next_lane) % LANES).min(values.len());
        for &v in &values[..head] {
            self.add_one(self.next_lane, v);
            self.next_lane = (self.next_lane + 1) % LANES;
        }
        let chunks = values[head..].chunks_exact(LANES);
        let rest = chunks.remainder();
        for chunk in chunks {
            for (lane, &v) in chunk.iter().enumerate() {
                self.add_one(lane, v);
            }
        }
        for &v in rest {
            self.add_one(self.next_lane, v);
            self.next_lane = (self.next_lane + 1) % LANES;
        }
    }

    /// The summary of every value added.
    pub fn finish(self) -> ValidSummary {
        ValidSummary {
            count: lanes_total(self.count) as usize,
            min: self.min.into_iter().fold(f64::INFINITY, f64::min),
            max: self.max.into_iter().fold(f64::NEG_INFINITY, f64::max),
            shift: self.shift,
            shifted_sum: lanes_total(self.sum),
            shifted_squares: lanes_total(self.squares),
        }
    }
}

/// The summary of the finite values of `values`, taken about the first of them.
pub(crate) fn summarise(values: &[f64]) -> ValidSummary {
    let shift = values
        .iter()
        .copied()
        .find(|v| v.is_finite())
        .unwrap_or(0.0);
    let mut summariser = Summariser::new(shift);
    summariser.add(values);
    summariser.finish()
}

/// The lanes of one quantity added pairwise.
pub(crate) fn lanes_total(lanes: [f64; LANES]) -> f64 {
    (lanes[0] + lanes[1]) + (lanes[2] + lanes[3])
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The count, sum and extremes taken one value after another.
    fn in_order(values: &[f64]) -> (usize, f64, f64, f64) {
        let valid: Vec<f64> = values.iter().copied().filter(|v| v.is_finite()).collect();
        (
            valid.len(),
            valid.iter().sum(),
            valid.iter().copied().fold(f64::INFINITY, f64::min),
            valid.iter().copied().fold(f64::NEG_INFINITY, f64::max),
        )
    }

    #[test]
    fn summary_equals_the_sums_in_order_for_every_length_and_mask() {
        // Every length up to three chunks and every remainder, masks in every lane; the values
        // are quarters, so every sum and square is exact in any order.
        for len in 0..14 {
            let values: Vec<f64> = (0..len)
                .map(|i| {
                    if i % 5 == 3 {
                        f64::NAN
                    } else {
                        (i as f64 - 6.5) * if i % 2 == 0 { 1.0 } else { -1.5 }
                    }
                })
                .collect();
            let s = summarise(&values);
            let (count, sum, min, max) = in_order(&values);
            assert_eq!(s.count, count, "length {len}");
            assert_eq!(s.min, min, "length {len}");
            assert_eq!(s.max, max, "length {len}");
            let mean = (count > 0).then(|| sum / count as f64);
            match (s.mean(), mean) {
                (Some(a), Some(b)) => assert!((a - b).abs() <= 1e-15 * b.abs().max(1.0)),
                (a, b) => assert_eq!(a, b),
            }
            let variance = mean.map(|m| {
                values
                    .iter()
                    .filter(|v| v.is_finite())
                    .map(|v| (v - m) * (v - m))
                    .sum::<f64>()
                    / count as f64
            });
            match (s.variance(), variance) {
                (Some(a), Some(b)) => assert!((a - b).abs() <= 1e-12 * b.max(1.0), "{a} {b}"),
                (a, b) => assert_eq!(a, b),
            }
        }
    }

    #[test]
    fn pieces_give_the_summary_of_the_whole() {
        let values: Vec<f64> = (0..103)
            .map(|i| {
                if i % 17 == 5 {
                    f64::NAN
                } else {
                    (i as f64 * 0.37).sin()
                }
            })
            .collect();
        let whole = summarise(&values);
        for piece in [1, 2, 3, 5, 7, 64, 103] {
            let mut summariser = Summariser::new(whole.shift);
            values.chunks(piece).for_each(|p| summariser.add(p));
            assert_eq!(summariser.finish(), whole, "pieces of {piece}");
        }
    }

    #[test]
    fn the_variance_of_values_far_from_zero_keeps_its_digits() {
        // A spread of 1e-9 about 1: about zero the squares would cancel to nothing.
        let values: Vec<f64> = (0..1000)
            .map(|i| 1.0 + 1e-9 * ((i % 2) as f64 - 0.5) * 2.0)
            .collect();
        let s = summarise(&values);
        assert!((s.variance().unwrap().sqrt() - 1e-9).abs() < 1e-15);
    }

    #[test]
    fn lane_sums_of_many_small_values_stay_accurate() {
        // 0.1 is not exact in binary: a million additions in one chain drift by about 1e-6
        // relative; four lanes drift no more than that.
        let values = vec![0.1f64; 1_000_003];
        let s = summarise(&values);
        let exact = 0.1;
        let serial = values.iter().sum::<f64>() / values.len() as f64;
        let mean = s.mean().unwrap();
        assert!((mean - exact).abs() <= (serial - exact).abs());
    }
}
