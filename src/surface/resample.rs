use super::{HeightMap, SurfaceError};

impl HeightMap {
    /// Keeps every `factor`-th point in each direction: the spacing grows by `factor` and the field
    /// stays (almost) the same. This is what a coarser instrument step samples (no averaging).
    pub fn decimate(&self, factor: usize) -> Result<HeightMap, SurfaceError> {
        if factor == 0 {
            return Err(SurfaceError::InvalidParameter(
                "decimation factor must be at least 1".into(),
            ));
        }
        let nx = self.nx().div_ceil(factor);
        let ny = self.ny().div_ceil(factor);
        let mut heights = Vec::with_capacity(nx * ny);
        for j in (0..self.ny()).step_by(factor) {
            let row = self.row(j);
            heights.extend(row.iter().step_by(factor).copied());
        }
        Ok(HeightMap::new(
            nx,
            ny,
            self.dx() * factor as f64,
            self.dy() * factor as f64,
            heights,
        )?
        .with_metadata(self.metadata.clone()))
    }

    /// Resamples onto a grid of spacing `dx`, `dy` covering the same field, by bilinear interpolation
    /// of the valid points (a new point is masked when any of its four neighbours is).
    pub fn resample(&self, dx: f64, dy: f64) -> Result<HeightMap, SurfaceError> {
        if !(dx.is_finite() && dy.is_finite() && dx > 0.0 && dy > 0.0) {
            return Err(SurfaceError::InvalidSpacing { dx, dy });
        }
        let nx = (self.width() / dx).floor() as usize + 1;
        let ny = (self.height() / dy).floor() as usize + 1;
        if nx.saturating_mul(ny) > 1 << 28 {
            return Err(SurfaceError::InvalidParameter(format!(
                "resampling to {nx} x {ny} points is too large"
            )));
        }
        let mut heights = Vec::with_capacity(nx * ny);
        for j in 0..ny {
            let v = (j as f64 * dy / self.dy()).min((self.ny() - 1) as f64);
            let j0 = (v.floor() as usize).min(self.ny().saturating_sub(2));
            let fy = v - j0 as f64;
            for i in 0..nx {
                let u = (i as f64 * dx / self.dx()).min((self.nx() - 1) as f64);
                let i0 = (u.floor() as usize).min(self.nx().saturating_sub(2));
                let fx = u - i0 as f64;
                let i1 = (i0 + 1).min(self.nx() - 1);
                let j1 = (j0 + 1).min(self.ny() - 1);
                let z = (1.0 - fx) * (1.0 - fy) * self.get(i0, j0)
                    + fx * (1.0 - fy) * self.get(i1, j0)
                    + (1.0 - fx) * fy * self.get(i0, j1)
                    + fx * fy * self.get(i1, j1);
                heights.push(z);
            }
        }
        Ok(HeightMap::new(nx, ny, dx, dy, heights)?.with_metadata(self.metadata.clone()))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn decimation_keeps_every_nth_point() {
        let map = HeightMap::from_fn(9, 7, 1.0, 1.0, |x, y| x + 100.0 * y).unwrap();
        let coarse = map.decimate(2).unwrap();
        assert_eq!((coarse.nx(), coarse.ny(), coarse.dx()), (5, 4, 2.0));
        assert_eq!(coarse.get(1, 1), map.get(2, 2));
        assert!(map.decimate(0).is_err());
    }

    #[test]
    fn bilinear_resampling_reproduces_a_plane() {
        let map = HeightMap::from_fn(11, 11, 1.0, 1.0, |x, y| 2.0 * x - y).unwrap();
        let fine = map.resample(0.25, 0.5).unwrap();
        assert_eq!((fine.nx(), fine.ny()), (41, 21));
        for j in 0..fine.ny() {
            for i in 0..fine.nx() {
                let expected = 2.0 * fine.x_of(i) - fine.y_of(j);
                assert!((fine.get(i, j) - expected).abs() < 1e-12);
            }
        }
    }
}
