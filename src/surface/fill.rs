use super::{HeightMap, SurfaceError};
use std::collections::VecDeque;

/// How masked points are filled where an algorithm needs a complete grid (FFT-based ACF/PSD, display).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum FillMethod {
    /// Each masked point takes the height of the nearest valid point (grid breadth-first distance,
    /// 4-neighbourhood). This is what the reference values (REFERENCE-VALUES.md) used before the ACF.
    #[default]
    Nearest,
    /// Each masked point takes the mean of the valid heights.
    Mean,
}

impl HeightMap {
    /// A copy with every masked point filled; errors when no point is valid.
    pub fn filled(&self, method: FillMethod) -> Result<HeightMap, SurfaceError> {
        if !self.has_masked_points() {
            return Ok(self.clone());
        }
        let mean = self.mean_height().ok_or(SurfaceError::TooFewValidPoints {
            valid: 0,
            operation: "filling masked points",
        })?;
        let mut out = self.clone();
        match method {
            FillMethod::Mean => out
                .heights_mut()
                .iter_mut()
                .filter(|h| !h.is_finite())
                .for_each(|h| *h = mean),
            FillMethod::Nearest => {
                let (nx, ny) = (self.nx(), self.ny());
                let mut queue: VecDeque<usize> = (0..nx * ny)
                    .filter(|&k| self.heights()[k].is_finite())
                    .collect();
                let heights = out.heights_mut();
                while let Some(k) = queue.pop_front() {
                    let (i, j) = (k % nx, k / nx);
                    let z = heights[k];
                    let mut visit = |n: usize| {
                        if !heights[n].is_finite() {
                            heights[n] = z;
                            queue.push_back(n);
                        }
                    };
                    if i > 0 {
                        visit(k - 1);
                    }
                    if i + 1 < nx {
                        visit(k + 1);
                    }
                    if j > 0 {
                        visit(k - nx);
                    }
                    if j + 1 < ny {
                        visit(k + nx);
                    }
                }
            }
        }
        Ok(out)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn nearest_fill_takes_the_neighbour() {
        let nan = f64::NAN;
        let map = HeightMap::new(4, 1, 1.0, 1.0, vec![1.0, nan, nan, 4.0]).unwrap();
        let filled = map.filled(FillMethod::Nearest).unwrap();
        assert_eq!(filled.heights(), &[1.0, 1.0, 4.0, 4.0]);
        let mean = map.filled(FillMethod::Mean).unwrap();
        assert_eq!(mean.heights(), &[1.0, 2.5, 2.5, 4.0]);
        let empty = HeightMap::new(2, 1, 1.0, 1.0, vec![nan, nan]).unwrap();
        assert!(empty.filled(FillMethod::Nearest).is_err());
    }
}
