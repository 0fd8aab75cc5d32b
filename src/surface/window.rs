use super::{HeightMap, SurfaceError};

impl HeightMap {
    /// The sub-map of `width x height` points whose first point is column `i0`, row `j0`.
    /// Its centre becomes the new origin; metadata is kept.
    pub fn crop(
        &self,
        i0: usize,
        j0: usize,
        width: usize,
        height: usize,
    ) -> Result<HeightMap, SurfaceError> {
        let fits = width > 0
            && height > 0
            && i0.checked_add(width).is_some_and(|e| e <= self.nx())
            && j0.checked_add(height).is_some_and(|e| e <= self.ny());
        if !fits {
            return Err(SurfaceError::WindowOutside {
                i0,
                j0,
                width,
                height,
                nx: self.nx(),
                ny: self.ny(),
            });
        }
        let mut heights = Vec::with_capacity(width * height);
        for j in j0..j0 + height {
            heights.extend_from_slice(&self.row(j)[i0..i0 + width]);
        }
        Ok(
            HeightMap::new(width, height, self.dx(), self.dy(), heights)?
                .with_metadata(self.metadata.clone()),
        )
    }

    /// Tiles the map into non-overlapping windows of `width x height` points (the remainder at the
    /// right and top edges is dropped), row by row.
    pub fn tiles(&self, width: usize, height: usize) -> Result<Vec<HeightMap>, SurfaceError> {
        if width == 0 || height == 0 || width > self.nx() || height > self.ny() {
            return Err(SurfaceError::WindowOutside {
                i0: 0,
                j0: 0,
                width,
                height,
                nx: self.nx(),
                ny: self.ny(),
            });
        }
        let mut out = Vec::new();
        for tj in 0..self.ny() / height {
            for ti in 0..self.nx() / width {
                out.push(self.crop(ti * width, tj * height, width, height)?);
            }
        }
        Ok(out)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn crop_keeps_values_and_spacing() {
        let map = HeightMap::from_fn(10, 8, 1.0, 2.0, |x, y| x * 100.0 + y).unwrap();
        let sub = map.crop(2, 3, 4, 2).unwrap();
        assert_eq!((sub.nx(), sub.ny(), sub.dx(), sub.dy()), (4, 2, 1.0, 2.0));
        assert_eq!(sub.get(0, 0), map.get(2, 3));
        assert_eq!(sub.get(3, 1), map.get(5, 4));
        assert!(map.crop(8, 0, 3, 1).is_err());
        assert!(map.crop(usize::MAX, 0, 3, 1).is_err());
        assert_eq!(map.tiles(3, 4).unwrap().len(), 3 * 2);
    }
}
