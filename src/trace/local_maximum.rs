//! Neighbourhood maxima of the height map, which end a reflected ray's walk early.
//!
//! A ray that leaves the surface upwards has to be followed until it is above every point it could
//! still meet: the top of the map's slab, in general. On a glossy map that can be five standard
//! deviations above the mean, while the points near the ray are seldom higher than about two. So
//! for each block of `2^LOCAL_LEVEL x 2^LOCAL_LEVEL` cells this stores the highest point of the
//! 3 x 3 blocks around it (the pyramid's maxima at that level). A ray that starts in a block and
//! leaves the slab (or the map) before it leaves those nine blocks cannot meet the surface once it is
//! above that height, so its walk can stop there: it escapes. Nothing else changes: a walk that
//! is cut short would only have passed over cells it clears.

use super::heightfield::Level;

/// The pyramid level whose blocks are the neighbourhoods' units (8 x 8 cells).
pub(crate) const LOCAL_LEVEL: usize = 3;

/// The highest point of the 3 x 3 blocks of level [`LOCAL_LEVEL`] around each block.
#[derive(Debug, Clone)]
pub(crate) struct LocalMaximum {
    pub width: usize,
    /// Row-major, `width` values per row, rounded up to f32 like the pyramid.
    pub values: Vec<f32>,
}

impl LocalMaximum {
    /// The neighbourhood maxima of one pyramid level (`pyramid` holds its blocks as [`Level`] says).
    /// For clip edges only: beyond the map there is no surface, so the neighbourhood ends there.
    pub fn new(pyramid: &[f32], level: Level) -> Self {
        let (width, height) = (level.width, level.height);
        // Maximum over the three blocks of a row around each block, then over three rows.
        let mut across = vec![f32::NEG_INFINITY; width * height];
        for by in 0..height {
            let row = &pyramid[level.index(0, by)..level.index(0, by) + width];
            for bx in 0..width {
                let lo = bx.saturating_sub(1);
                let hi = (bx + 1).min(width - 1);
                across[by * width + bx] = row[lo..=hi]
                    .iter()
                    .copied()
                    .fold(f32::NEG_INFINITY, f32::max);
            }
        }
        let mut values = vec![f32::NEG_INFINITY; width * height];
        for by in 0..height {
            let lo = by.saturating_sub(1);
            let hi = (by + 1).min(height - 1);
            for bx in 0..width {
                values[by * width + bx] = (lo..=hi)
                    .map(|y| across[y * width + bx])
                    .fold(f32::NEG_INFINITY, f32::max);
            }
        }
        LocalMaximum { width, values }
    }

    /// For a ray at grid-space `origin` with grid direction `g` (and its inverses) that is over
    /// block `block` (at this level): where it leaves the 3 x 3 blocks around it, and their
    /// highest point. Blocks beyond the map count as part of the neighbourhood (nothing is there).
    #[inline(always)]
    pub fn around(
        &self,
        (bx, by): (usize, usize),
        origin: glam::DVec3,
        (gx, gy): (f64, f64),
        (inv_gx, inv_gy): (f64, f64),
    ) -> (f64, f64) {
        let size = (1usize << LOCAL_LEVEL) as f64;
        let border = |b: usize, g: f64| {
            if g >= 0.0 {
                (b + 2) as f64 * size
            } else {
                (b as f64 - 1.0) * size
            }
        };
        // A zero component has an infinite inverse and a border ahead: it never leaves that way.
        let t_x = (border(bx, gx) - origin.x) * inv_gx;
        let t_y = (border(by, gy) - origin.y) * inv_gy;
        let highest = self
            .values
            .get(by * self.width + bx)
            .map_or(f64::INFINITY, |&v| v as f64);
        (t_x.min(t_y), highest)
    }

    /// Bytes held.
    pub fn memory_bytes(&self) -> usize {
        self.values.len() * 4
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::surface::HeightMap;
    use crate::trace::{EdgeMode, Heightfield};

    /// Each value is the highest point of the 3 x 3 blocks around its block, no more and no less:
    /// brute force over the cells, on maps whose size is and is not a multiple of the block.
    #[test]
    fn each_value_is_the_highest_point_of_its_neighbourhood() {
        for (nx, ny) in [(65, 33), (50, 47), (17, 200)] {
            let map = HeightMap::from_fn(nx, ny, 1.0, 1.0, |x, y| {
                (x * 0.37).sin() * (y * 0.21).cos() + 0.01 * x
            })
            .unwrap();
            let field = Heightfield::new(&map, EdgeMode::Clip).unwrap();
            let local = field.local_maximum.as_ref().unwrap();
            let size = 1usize << LOCAL_LEVEL;
            let blocks_y = local.values.len() / local.width;
            assert_eq!(local.width, field.cells_x.div_ceil(size));
            assert_eq!(blocks_y, field.cells_y.div_ceil(size));
            for by in 0..blocks_y {
                for bx in 0..local.width {
                    let mut highest = f64::NEG_INFINITY;
                    for cj in (by * size).saturating_sub(size)..((by + 2) * size).min(field.cells_y)
                    {
                        for ci in
                            (bx * size).saturating_sub(size)..((bx + 2) * size).min(field.cells_x)
                        {
                            for c in field.cell_corners(ci, cj) {
                                highest = highest.max(c);
                            }
                        }
                    }
                    let value = local.values[by * local.width + bx] as f64;
                    assert!(value >= highest, "block {bx},{by}: {value} < {highest}");
                    assert!(
                        value - highest <= highest.abs() * 1e-6,
                        "block {bx},{by}: {value} vs {highest}"
                    );
                }
            }
        }
        // Periodic maps have none (their neighbourhoods would wrap).
        let map = HeightMap::from_fn(40, 40, 1.0, 1.0, |x, y| x * y).unwrap();
        assert!(Heightfield::new(&map, EdgeMode::Periodic)
            .unwrap()
            .local_maximum
            .is_none());
    }
}
