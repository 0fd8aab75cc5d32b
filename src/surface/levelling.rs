use super::valid_sums::{lanes_total, Summariser, LANES};
use super::{HeightMap, SurfaceError};

/// How a map is levelled before analysis or tracing.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Levelling {
    /// Least-squares mean plane removed (ISO 25178 "mean plane"; the paper: "calculated according to the mean plan").
    #[default]
    Plane,
    /// Heights used as read.
    None,
}

/// A plane `z = a + b x + c y`, with x, y measured from the map's centre (metres).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Plane {
    pub offset: f64,
    pub slope_x: f64,
    pub slope_y: f64,
}

impl Plane {
    /// Height of the plane at (x, y).
    pub fn at(&self, x: f64, y: f64) -> f64 {
        self.offset + self.slope_x * x + self.slope_y * y
    }
}

impl HeightMap {
    /// Least-squares plane through the valid points.
    pub fn fit_plane(&self) -> Result<Plane, SurfaceError> {
        // Normal equations of z = a + b x + c y, accumulated about the centroid for conditioning:
        // a first pass for the centroid, a second for the moments about it, each row's sums kept
        // in lanes (see `valid_sums`).
        let xs: Vec<f64> = (0..self.nx()).map(|i| self.x_of(i)).collect();
        let ys: Vec<f64> = (0..self.ny()).map(|j| self.y_of(j)).collect();
        let summary = self.summary();
        let (n, mean_x, mean_y, mean_z) = if summary.count == self.heights().len() {
            // Every point valid: the centroid of the grid, and the mean height known already.
            let mean = |values: &[f64]| values.iter().sum::<f64>() / values.len() as f64;
            let mean_z = summary.mean().unwrap_or(0.0);
            (summary.count as f64, mean(&xs), mean(&ys), mean_z)
        } else {
            let (mut n, mut sx, mut sy, mut sz) = (0.0f64, 0.0, 0.0, 0.0);
            for (j, &y) in ys.iter().enumerate() {
                let [count, sum_x, _, _, sum_z] = row_sums(self.row(j), &xs, 0.0);
                n += count;
                sx += sum_x;
                sy += count * y;
                sz += sum_z;
            }
            (n, sx / n, sy / n, sz / n)
        };
        if n < 3.0 {
            return Err(SurfaceError::TooFewValidPoints {
                valid: n as usize,
                operation: "plane levelling",
            });
        }
        let (mx, my, mz) = (mean_x, mean_y, mean_z);
        let xs: Vec<f64> = xs.iter().map(|x| x - mx).collect();
        let (mut sxx, mut syy, mut sxy, mut sxz, mut syz) = (0.0f64, 0.0, 0.0, 0.0, 0.0);
        for (j, &y) in ys.iter().enumerate() {
            let y = y - my;
            let [count, sum_x, sum_xx, sum_xz, sum_z] = row_sums(self.row(j), &xs, mz);
            sxx += sum_xx;
            syy += count * y * y;
            sxy += sum_x * y;
            sxz += sum_xz;
            syz += sum_z * y;
        }
        let det = sxx * syy - sxy * sxy;
        let scale = (sxx * syy).max(f64::MIN_POSITIVE);
        let (b, c) = if det.abs() <= 1e-12 * scale {
            // Valid points on a line (or a single row/column): fit the one direction that has spread.
            (
                if sxx > 0.0 { sxz / sxx } else { 0.0 },
                if syy > 0.0 && sxx == 0.0 {
                    syz / syy
                } else {
                    0.0
                },
            )
        } else {
            ((sxz * syy - syz * sxy) / det, (syz * sxx - sxz * sxy) / det)
        };
        Ok(Plane {
            offset: mz - b * mx - c * my,
            slope_x: b,
            slope_y: c,
        })
    }

    /// A copy with the least-squares plane removed (mean height of the result is 0).
    pub fn levelled(&self) -> Result<HeightMap, SurfaceError> {
        let mut out = self.clone();
        out.level_in_place()?;
        Ok(out)
    }

    /// Subtracts the least-squares plane from the heights in place (as [`HeightMap::levelled`],
    /// without the copy).
    pub fn level_in_place(&mut self) -> Result<(), SurfaceError> {
        let plane = self.fit_plane()?;
        let nx = self.nx();
        let x: Vec<f64> = (0..nx).map(|i| self.x_of(i)).collect();
        let y: Vec<f64> = (0..self.ny()).map(|j| self.y_of(j)).collect();
        // The residuals' mean is zero up to rounding: summed about zero, in the same pass.
        let mut summariser = Summariser::new(0.0);
        for (row, &y) in self.heights_mut().chunks_exact_mut(nx).zip(&y) {
            for (h, &x) in row.iter_mut().zip(&x) {
                *h -= plane.at(x, y);
            }
            summariser.add(row);
        }
        self.record_summary(summariser.finish());
        Ok(())
    }

    /// The map levelled as asked, in place of the map itself (as [`HeightMap::apply_levelling`],
    /// without the copy).
    pub fn into_levelled(mut self, levelling: Levelling) -> Result<HeightMap, SurfaceError> {
        match levelling {
            Levelling::Plane => self.level_in_place()?,
            Levelling::None if self.valid_count() == 0 => {
                return Err(SurfaceError::TooFewValidPoints {
                    valid: 0,
                    operation: "analysis",
                })
            }
            Levelling::None => {}
        }
        Ok(self)
    }

    /// A copy levelled as asked. `Levelling::None` still rejects a map with no valid point.
    pub fn apply_levelling(&self, levelling: Levelling) -> Result<HeightMap, SurfaceError> {
        self.clone().into_levelled(levelling)
    }
}

/// Over the valid points of one row, with x = `xs` and z = height - `mz`: the count and the
/// sums of x, x^2, x z and z.
fn row_sums(row: &[f64], xs: &[f64], mz: f64) -> [f64; 5] {
    let mut sums = [[0.0f64; LANES]; 5];
    let mut add = |lane: usize, height: f64, x: f64| {
        let valid = height.is_finite();
        let weight = if valid { 1.0 } else { 0.0 };
        let z = if valid { height - mz } else { 0.0 };
        let x = x * weight;
        sums[0][lane] += weight;
        sums[1][lane] += x;
        sums[2][lane] += x * x;
        sums[3][lane] += x * z;
        sums[4][lane] += z;
    };
    let (heights, positions) = (row.chunks_exact(LANES), xs.chunks_exact(LANES));
    let rest = heights.remainder().iter().zip(positions.remainder());
    for (h, x) in heights.zip(positions) {
        for lane in 0..LANES {
            add(lane, h[lane], x[lane]);
        }
    }
    for (lane, (&h, &x)) in rest.enumerate() {
        add(lane, h, x);
    }
    sums.map(lanes_total)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn levelling_in_place_equals_the_levelled_copy_bit_for_bit() {
        let mut map = HeightMap::from_fn(31, 17, 1e-6, 2e-6, |x, y| {
            3e-6 + 0.2 * x - 0.05 * y + 1e-7 * (x * 7e5).sin()
        })
        .unwrap();
        map.heights_mut()[40] = f64::NAN;
        let copy = map.apply_levelling(Levelling::Plane).unwrap();
        let in_place = map.clone().into_levelled(Levelling::Plane).unwrap();
        let bits = |m: &HeightMap| m.heights().iter().map(|h| h.to_bits()).collect::<Vec<_>>();
        assert_eq!(bits(&copy), bits(&in_place));
        assert_eq!(
            bits(&map.apply_levelling(Levelling::None).unwrap()),
            bits(&map.clone().into_levelled(Levelling::None).unwrap())
        );
        let empty = HeightMap::from_fn(3, 3, 1e-6, 1e-6, |_, _| f64::NAN).unwrap();
        assert!(empty.clone().into_levelled(Levelling::None).is_err());
        assert!(empty.into_levelled(Levelling::Plane).is_err());
    }

    #[test]
    fn removes_an_exact_plane_with_holes() {
        let mut map =
            HeightMap::from_fn(30, 20, 1e-6, 2e-6, |x, y| 3e-6 + 0.2 * x - 0.05 * y).unwrap();
        map.heights_mut()[17] = f64::NAN;
        map.heights_mut()[200] = f64::NAN;
        let plane = map.fit_plane().unwrap();
        assert!((plane.slope_x - 0.2).abs() < 1e-12);
        assert!((plane.slope_y + 0.05).abs() < 1e-12);
        assert!((plane.offset - 3e-6).abs() < 1e-15);
        let levelled = map.levelled().unwrap();
        assert!(levelled.heights()[17].is_nan());
        for h in levelled.heights().iter().filter(|h| h.is_finite()) {
            assert!(h.abs() < 1e-15);
        }
    }

    #[test]
    fn the_summary_levelling_records_is_that_of_the_levelled_heights() {
        let mut map = HeightMap::from_fn(37, 23, 1e-6, 1e-6, |x, y| {
            2e-3 + 0.1 * x + 0.03 * y + 4e-8 * (x * 3e5).sin() * (y * 2e5).cos()
        })
        .unwrap();
        map.heights_mut()[77] = f64::NAN;
        let levelled = map.into_levelled(Levelling::Plane).unwrap();
        let recorded = levelled.summary();
        let fresh = crate::surface::valid_sums::summarise(levelled.heights());
        assert_eq!(recorded.count, fresh.count);
        assert_eq!((recorded.min, recorded.max), (fresh.min, fresh.max));
        assert!(recorded.mean().unwrap().abs() < 1e-18);
        let (a, b) = (recorded.variance().unwrap(), fresh.variance().unwrap());
        assert!((a - b).abs() <= 1e-12 * b, "{a} {b}");
    }

    #[test]
    fn too_few_points_is_an_error() {
        let map = HeightMap::new(2, 1, 1.0, 1.0, vec![1.0, f64::NAN]).unwrap();
        assert!(map.levelled().is_err());
    }
}
