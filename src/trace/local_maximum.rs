//! Neighbourhood bounds of the height map, which end a reflected ray's walk early.
//!
//! A ray that leaves the surface upwards has to be followed until it is above every point it could
//! still meet: the top of the map's slab, in general. On a glossy map that can be five standard
//! deviations above the mean, while the points near the ray are seldom higher than about two. A
//! ray that starts in a block of `2^LOCAL_LEVEL x 2^LOCAL_LEVEL` cells and moves, say, towards +x
//! and +y never comes back over the blocks behind it: until it has gone past the next block
//! along x or along y, it is over the 2 x 2 blocks formed by its own and those ahead of it. So for
//! each block and each quadrant of directions this stores two bounds of the surface over those
//! four blocks: its highest point (the pyramid's maxima at that level) and its steepest facet. A
//! ray that leaves the slab (or the map) before it leaves them
//!
//! - escapes at once when it climbs faster than the steepest facet (|grad h|): it starts on the
//!   surface and the surface under its path rises more slowly, so it is above it everywhere
//!   (blocks with a masked point have no such bound: across a hole the surface may jump);
//! - otherwise cannot meet the surface once it is above the highest point, so its walk can stop
//!   there: it escapes.
//!
//! On a periodic map the blocks past the last ones are the first ones of the next copy (the last
//! block of a row or column may be narrower than the others, so the region ends where the cells
//! it holds end). Nothing else changes: a walk that is cut short would only have passed over
//! cells it clears.
//!
//! On a glossy map at the paper's 75 deg most reflected rays climb faster than any facet near
//! them (about 15 deg against a few degrees), and their walk was a quarter of the tracing time.
//! (The 3 x 3 blocks around the ray's own, which hold every direction's, are higher and steeper:
//! the walk to their highest point took about 0.4 more cells.)

use super::pyramid::{round_up_f32, Level, LOCAL_LEVEL};
use rayon::prelude::*;

/// What bounds the surface over a block and the three next to it in one quadrant's directions.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct Bound {
    /// The highest point, rounded up to f32 like the pyramid.
    pub highest: f32,
    /// The square of the steepest facet's slope (|grad h|, metres per metre), rounded up: no
    /// path over these blocks climbs faster.
    pub steepest_squared: f32,
}

/// Per block of level [`LOCAL_LEVEL`] and quadrant of directions (see [`LocalMaximum::quadrant`]),
/// the [`Bound`] of the block and the three next to it in the quadrant's directions.
#[derive(Debug, Clone)]
pub(crate) struct LocalMaximum {
    pub width: usize,
    /// Row-major, `width` blocks per row, the four quadrants' bounds of a block together.
    pub values: Vec<[Bound; 4]>,
    /// Blocks along y (`width` along x).
    height: usize,
    /// The map's cells along x and y.
    cells: (usize, usize),
    /// The map tiles the plane: the blocks next to the last ones are the first ones.
    periodic: bool,
}

impl LocalMaximum {
    /// The neighbourhood bounds of one pyramid level (`pyramid` holds its blocks as [`Level`]
    /// says) for the map of heights `z` (`z_stride` per row, cells of `dx` by `dy` metres). With
    /// clip edges the neighbourhood ends at the map's edge (beyond it there is no surface); with
    /// periodic ones it goes on over the first blocks.
    pub fn new(
        pyramid: &[f32],
        level: Level,
        (z, z_stride): (&[f64], usize),
        (cells_x, cells_y): (usize, usize),
        (dx, dy): (f64, f64),
        periodic: bool,
    ) -> Self {
        let (width, height) = (level.width, level.height);
        let size = 1usize << LOCAL_LEVEL;
        // The steepest facet of each block (squared slope). A cell touching a masked point has no
        // facets, and across it the surface may rise by any amount: its block has no bound.
        let (inv_dx, inv_dy) = (1.0 / dx, 1.0 / dy);
        let mut steepest = vec![0.0f64; width * height];
        steepest
            .par_chunks_mut(width)
            .enumerate()
            .for_each(|(by, row)| {
                // The steepest cell of each column over the block's rows, then of each block.
                let mut columns = vec![0.0f64; cells_x];
                for cj in by * size..((by + 1) * size).min(cells_y) {
                    let below = &z[cj * z_stride..cj * z_stride + cells_x + 1];
                    let above = &z[(cj + 1) * z_stride..(cj + 1) * z_stride + cells_x + 1];
                    let corners = below.windows(2).zip(above.windows(2));
                    for (column, (low, high)) in columns.iter_mut().zip(corners) {
                        let (z00, z10, z01, z11) = (low[0], low[1], high[0], high[1]);
                        let squared = |p: f64, q: f64| (p * inv_dx).powi(2) + (q * inv_dy).powi(2);
                        // The two facets' slopes (see Heightfield::cell_test); NaN where a
                        // corner is masked.
                        let (lower, upper) =
                            (squared(z10 - z00, z11 - z10), squared(z11 - z01, z01 - z00));
                        let cell = if (lower + upper).is_nan() {
                            f64::INFINITY
                        } else if lower > upper {
                            lower
                        } else {
                            upper
                        };
                        *column = if cell > *column { cell } else { *column };
                    }
                }
                for (value, block) in row.iter_mut().zip(columns.chunks(size)) {
                    *value = block.iter().copied().fold(0.0, f64::max);
                }
            });
        let blocks: Vec<Bound> = (0..width * height)
            .map(|b| Bound {
                highest: pyramid[level.index(b % width, b / width)],
                steepest_squared: round_up_f32(steepest[b]),
            })
            .collect();
        let higher = |a: Bound, b: Bound| Bound {
            highest: a.highest.max(b.highest),
            steepest_squared: a.steepest_squared.max(b.steepest_squared),
        };
        // Each block with the next one along x, forward and back, then those with the next row
        // along y.
        let along_x = |back: bool| -> Vec<Bound> {
            (0..width * height)
                .map(|b| {
                    let (bx, by) = (b % width, b / width);
                    higher(
                        blocks[b],
                        blocks[by * width + next_block(bx, back, width, periodic)],
                    )
                })
                .collect()
        };
        let rows = [along_x(false), along_x(true)];
        let values = (0..width * height)
            .map(|b| {
                let by = b / width;
                std::array::from_fn(|quadrant| {
                    let row = &rows[quadrant & 1];
                    let next = next_block(by, quadrant & 2 != 0, height, periodic);
                    higher(row[b], row[next * width + b % width])
                })
            })
            .collect();
        LocalMaximum {
            width,
            values,
            height,
            cells: (cells_x, cells_y),
            periodic,
        }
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
    /// of it, and their [`Bound`]. Blocks beyond the map count as part of the neighbourhood
    /// (nothing is there).
    #[inline(always)]
    pub fn around(
        &self,
        (bx, by): (usize, usize),
        origin: glam::DVec3,
        (gx, gy): (f64, f64),
        (inv_gx, inv_gy): (f64, f64),
    ) -> (f64, Bound) {
        let size = 1usize << LOCAL_LEVEL;
        // Where the two blocks end along one axis: for clip edges as if the map went on (nothing
        // is beyond it); for periodic ones past the next block's cells in the next copy (the last
        // block of a row or column may be narrower).
        let border = |b: usize, g: f64, blocks: usize, cells: usize| -> f64 {
            let start = (b * size) as f64;
            if !self.periodic {
                if g >= 0.0 {
                    start + 2.0 * size as f64
                } else {
                    start - size as f64
                }
            } else {
                let cells_of = |k: usize| (cells - k * size).min(size) as f64;
                let next = next_block(b, g < 0.0, blocks, true);
                if g >= 0.0 {
                    start + cells_of(b) + cells_of(next)
                } else {
                    start - cells_of(next)
                }
            }
        };
        // A zero component has an infinite inverse and a border ahead: it never leaves that way.
        let t_x = (border(bx, gx, self.width, self.cells.0) - origin.x) * inv_gx;
        let t_y = (border(by, gy, self.height, self.cells.1) - origin.y) * inv_gy;
        let bound = self.values.get(by * self.width + bx).map_or(
            Bound {
                highest: f32::INFINITY,
                steepest_squared: f32::INFINITY,
            },
            |v| v[Self::quadrant((gx, gy))],
        );
        (t_x.min(t_y), bound)
    }

    /// Bytes held.
    pub fn memory_bytes(&self) -> usize {
        self.values.len() * std::mem::size_of::<[Bound; 4]>()
    }
}

/// The block next to `b` along an axis of `blocks` blocks, forward or `back`: beyond the edge of
/// a clipped map the block itself (no surface is there), of a periodic one the first or last.
fn next_block(b: usize, back: bool, blocks: usize, periodic: bool) -> usize {
    match (back, periodic) {
        (false, false) => (b + 1).min(blocks - 1),
        (true, false) => b.saturating_sub(1),
        (false, true) => (b + 1) % blocks,
        (true, true) => (b + blocks - 1) % blocks,
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::surface::HeightMap;
    use crate::trace::{EdgeMode, Heightfield};

    /// Each bound is the highest point, and the square of the steepest slope, of the 2 x 2 blocks
    /// of its block and those ahead of it in its quadrant's directions, no more and no less:
    /// brute force over the cells, on maps whose size is and is not a multiple of the block, with
    /// cells that are not square; and there is no slope bound over a masked point.
    #[test]
    fn each_value_is_the_highest_point_of_its_neighbourhood() {
        let size = 1usize << LOCAL_LEVEL;
        // The cells of the blocks from `b` one block on, forward or back, along one axis.
        let span = |b: usize, back: bool, cells: usize| {
            let first = if back { b.saturating_sub(1) } else { b };
            let last = if back { b } else { b + 1 };
            first * size..((last + 1) * size).min(cells)
        };
        for (nx, ny) in [(65, 33), (50, 47), (17, 200)] {
            let map = HeightMap::from_fn(nx, ny, 1.0, 1.0, |x, y| {
                (x * 0.37).sin() * (y * 0.21).cos() + 0.01 * x
            })
            .unwrap();
            let field = Heightfield::new(&map, EdgeMode::Clip).unwrap();
            let local = field.local_maximum.as_ref().unwrap();
            let blocks_y = local.values.len() / local.width;
            assert_eq!(local.width, field.cells_x.div_ceil(size));
            assert_eq!(blocks_y, field.cells_y.div_ceil(size));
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
                        let value = local.values[by * local.width + bx][quadrant].highest as f64;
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
        // The steepest facets, and no bound over a masked point.
        let (nx, ny) = (45, 37);
        let heights = (0..nx * ny)
            .map(|i| {
                let (x, y) = ((i % nx) as f64, (i / nx) as f64);
                if (x, y) == (30.0, 20.0) {
                    f64::NAN
                } else {
                    0.2 * (x * 0.37).sin() * (y * 0.21).cos() + 0.01 * x * x
                }
            })
            .collect();
        let map = HeightMap::new(nx, ny, 0.7, 1.3, heights).unwrap();
        let field = Heightfield::new(&map, EdgeMode::Clip).unwrap();
        let local = field.local_maximum.as_ref().unwrap();
        let blocks_y = local.values.len() / local.width;
        let mut holes = 0;
        for by in 0..blocks_y {
            for bx in 0..local.width {
                for (gx, gy) in [(1.0, 0.5), (-1.0, 0.0), (0.3, -2.0), (-0.1, -0.1)] {
                    let mut steepest = 0.0f64;
                    for cj in span(by, gy < 0.0, field.cells_y) {
                        for ci in span(bx, gx < 0.0, field.cells_x) {
                            let [z00, z10, z01, z11] = field.cell_corners(ci, cj);
                            // Both facets: slopes per metre along x and y.
                            for (p, q) in [(z10 - z00, z11 - z10), (z11 - z01, z01 - z00)] {
                                let squared = (p / 0.7).powi(2) + (q / 1.3).powi(2);
                                steepest = if squared.is_nan() {
                                    f64::INFINITY
                                } else {
                                    steepest.max(squared)
                                };
                            }
                        }
                    }
                    let quadrant = LocalMaximum::quadrant((gx, gy));
                    let value =
                        f64::from(local.values[by * local.width + bx][quadrant].steepest_squared);
                    if steepest.is_infinite() {
                        holes += 1;
                        assert!(value.is_infinite(), "block {bx},{by}: {value} over a hole");
                    } else {
                        assert!(
                            value >= steepest && value - steepest <= steepest * 1e-6,
                            "block {bx},{by} towards {gx},{gy}: {value} vs {steepest}"
                        );
                    }
                }
            }
        }
        assert!(holes > 0);
        // A periodic map's neighbourhoods go on over the first blocks past the last ones (here
        // narrower than the others).
        let map =
            HeightMap::from_fn(50, 29, 1.0, 1.0, |x, y| (x * 0.3).sin() + 0.02 * x * y).unwrap();
        let field = Heightfield::new(&map, EdgeMode::Periodic).unwrap();
        let local = field.local_maximum.as_ref().unwrap();
        let blocks = (local.width, local.values.len() / local.width);
        assert_eq!(
            blocks,
            (field.cells_x.div_ceil(size), field.cells_y.div_ceil(size))
        );
        let wrapped = |b: usize, back: bool, blocks: usize, cells: usize| {
            let next = if back {
                (b + blocks - 1) % blocks
            } else {
                (b + 1) % blocks
            };
            [b, next]
                .into_iter()
                .flat_map(move |k| k * size..((k + 1) * size).min(cells))
        };
        for by in 0..blocks.1 {
            for bx in 0..blocks.0 {
                for (gx, gy) in [(1.0, 0.5), (-1.0, 0.0), (0.3, -2.0), (-0.1, -0.1)] {
                    let (mut highest, mut steepest) = (f64::NEG_INFINITY, 0.0f64);
                    for cj in wrapped(by, gy < 0.0, blocks.1, field.cells_y) {
                        for ci in wrapped(bx, gx < 0.0, blocks.0, field.cells_x) {
                            let [z00, z10, z01, z11] = field.cell_corners(ci, cj);
                            highest = highest.max(z00.max(z10).max(z01).max(z11));
                            for (p, q) in [(z10 - z00, z11 - z10), (z11 - z01, z01 - z00)] {
                                steepest = steepest.max(p * p + q * q);
                            }
                        }
                    }
                    let bound = local.values[by * blocks.0 + bx][LocalMaximum::quadrant((gx, gy))];
                    let (value, slope) =
                        (f64::from(bound.highest), f64::from(bound.steepest_squared));
                    assert!(
                        value >= highest && value - highest <= highest.abs() * 1e-6 + 1e-12,
                        "periodic block {bx},{by} towards {gx},{gy}: {value} vs {highest}"
                    );
                    assert!(
                        slope >= steepest && slope - steepest <= steepest * 1e-6,
                        "periodic block {bx},{by} towards {gx},{gy}: {slope} vs {steepest}"
                    );
                }
            }
        }
    }
}
