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
        // Normal equations of z = a + b x + c y, accumulated about the centroid for conditioning.
        let (mut n, mut sx, mut sy, mut sz) = (0.0f64, 0.0, 0.0, 0.0);
        for j in 0..self.ny() {
            let y = self.y_of(j);
            for (i, &z) in self.row(j).iter().enumerate() {
                if z.is_finite() {
                    n += 1.0;
                    sx += self.x_of(i);
                    sy += y;
                    sz += z;
                }
            }
        }
        if n < 3.0 {
            return Err(SurfaceError::TooFewValidPoints {
                valid: n as usize,
                operation: "plane levelling",
            });
        }
        let (mx, my, mz) = (sx / n, sy / n, sz / n);
        let (mut sxx, mut syy, mut sxy, mut sxz, mut syz) = (0.0f64, 0.0, 0.0, 0.0, 0.0);
        for j in 0..self.ny() {
            let y = self.y_of(j) - my;
            for (i, &z) in self.row(j).iter().enumerate() {
                if z.is_finite() {
                    let x = self.x_of(i) - mx;
                    let z = z - mz;
                    sxx += x * x;
                    syy += y * y;
                    sxy += x * y;
                    sxz += x * z;
                    syz += y * z;
                }
            }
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
        for j in 0..self.ny() {
            let y = self.y_of(j);
            let row = &mut self.heights_mut()[j * nx..(j + 1) * nx];
            for (h, &x) in row.iter_mut().zip(&x) {
                *h -= plane.at(x, y);
            }
        }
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
    fn too_few_points_is_an_error() {
        let map = HeightMap::new(2, 1, 1.0, 1.0, vec![1.0, f64::NAN]).unwrap();
        assert!(map.levelled().is_err());
    }
}
