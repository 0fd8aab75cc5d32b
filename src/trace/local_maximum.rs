//! Neighbourhood maxima of the height map, which end a reflected ray's walk early.
//!
//! A ray that leaves the surface upwards has to be followed until it is above every point it could
//! still meet: the top of the map's slab, in general. On a glossy map that can be five standard
//! deviations above the mean, while the points near the ray are seldom higher than about two. A
//! ray that starts in a block of `2^LOCAL_LEVEL x 2^LOCAL_LEVEL` cells and moves, say, towards +x
//! and +y never comes back over the blocks behind it: until it has gone past the next block
//! along x or along y, it is over the 2 x 2 blocks formed by its own and those ahead of it. So for
//! each block and each quadrant of directions this stores the highest point of those four blocks
//! (the pyramid's maxima at that level). A ray that leaves the slab (or the map) before it leaves
//! them cannot meet the surface once it is above that height, so its walk can stop there: it
//! escapes. Nothing else changes: a walk that is cut short would only have passed over cells it
//! clears. (The 3 x 3 blocks around the ray's own, which hold every direction's, are higher: the
//! walk to them took about 0.4 more cells on a glossy map at 75 deg.)

use super::heightfield::Level;

/// The pyramid level whose blocks are the neighbourhoods' units (8 x 8 cells).
pub(crate) const LOCAL_LEVEL: usize = 3;

/// Per block of level [`LOCAL_LEVEL`] and quadrant of directions (see [`LocalMaximum::quadrant`]),
/// the highest point of the block and the three next to it in the quadrant's directions.
#[derive(Debug, Clone)]
pub(crate) struct LocalMaximum {
    pub width: usize,
    /// Row-major, `width` blocks per row, the four quadrants' values of a block together; rounded
    /// up to f32 like the pyramid.
    pub values: Vec<[f32; 4]>,
}

impl LocalMaximum {
    /// The neighbourhood maxima of one pyramid level (`pyramid` holds its blocks as [`Level`] says).
    /// For clip edges only: beyond the map there is no surface, so the neighbourhood ends there.
    pub fn new(pyramid: &[f32], level: Level) -> Self {
        let (width, height) = (level.width, level.height);
        let block = |bx: usize, by: usize| pyramid[level.index(bx, by)];
        let mut values = vec![[f32::NEG_INFINITY; 4]; width * height];
        for by in 0..height {
            for bx in 0..width {
                for (quadrant, value) in values[by * width + bx].iter_mut().enumerate() {
                    // The block and the next one along x and along y in the quadrant's
                    // directions (none past the map's edge: no surface is there).
                    let xs = if quadrant & 1 == 0 {
                        bx..=(bx + 1).min(width - 1)
                    } else {
                        bx.saturating_sub(1)..=bx
                    };
                    let ys = if quadrant & 2 == 0 {
                        by..=(by + 1).min(height - 1)
                    } else {
                        by.saturating_sub(1)..=by
                    };
                    for y in ys {
                        for x in xs.clone() {
                            *value = value.max(block(x, y));
                        }
                    }
                }
            }
        }
        LocalMaximum { width, values }
    }

    /// The quadrant of a grid direction: bit 0 set when it moves towards -x, bit 1 towards -y (a
    /// zero component, +0 in the tracer, counts as forward: the ray stays in its block's column
    /// or row that way).
    #[inline(always)]
    pub fn quadrant((gx, gy): (f64, f64)) -> usize {
        (gx < 0.0) as usize + 2 * (gy < 0.0) as usize
    }

    /// For a ray at grid-space `origin` with grid direction `g` (and its inverses) that is over
    /// block `block` (at this level): where it leaves the 2 x 2 blocks of its own and those ahead
    /// of it, and their highest point. Blocks beyond the map count as part of the neighbourhood
    /// (nothing is there).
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
            .map_or(f64::INFINITY, |v| v[Self::quadrant((gx, gy))] as f64);
        (t_x.min(t_y), highest)
    }

    /// Bytes held.
    pub fn memory_bytes(&self) -> usize {
        self.values.len() * 16
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::surface::HeightMap;
    use crate::trace::{EdgeMode, Heightfield};

    /// Each value is the highest point of the 2 x 2 blocks of its block and those ahead of it in
    /// its quadrant's directions, no more and no less: brute force over the cells, on maps whose
    /// size is and is not a multiple of the block.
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
            // The cells of the blocks from `b` one block on, forward or back, along one axis.
            let span = |b: usize, back: bool, cells: usize| {
                let first = if back { b.saturating_sub(1) } else { b };
                let last = if back { b } else { b + 1 };
                first * size..((last + 1) * size).min(cells)
            };
            for by in 0..blocks_y {
                for bx in 0..local.width {
                    for (gx, gy) in [(1.0, 0.5), (-1.0, 0.0), (0.3, -2.0), (-0.1, -0.1)] {
                        let quadrant = LocalMaximum::quadrant((gx, gy));
                        let mut highest = f64::NEG_INFINITY;
                        for cj in span(by, gy < 0.0, field.cells_y) {
                            for ci in span(bx, gx < 0.0, field.cells_x) {
                                for c in field.cell_corners(ci, cj) {
                                    highest = highest.max(c);
                                }
                            }
                        }
                        let value = local.values[by * local.width + bx][quadrant] as f64;
                        assert!(
                            value >= highest,
                            "block {bx},{by} towards {gx},{gy}: {value} < {highest}"
                        );
                        assert!(
                            value - highest <= highest.abs() * 1e-6,
                            "block {bx},{by} towards {gx},{gy}: {value} vs {highest}"
                        );
                    }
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
