//! The height map as a triangulated surface with a maximum-mipmap acceleration structure.
//!
//! Each cell `[i, i+1] x [j, j+1]` holds two planar facets (docs/conventions.md):
//! lower `(i,j)(i+1,j)(i+1,j+1)` where `u >= v` and upper `(i,j)(i+1,j+1)(i,j+1)` where `u <= v`
//! (u, v the position inside the cell in cell units). The paper reconstructs the surface "using linear
//! interpolation" between measured points; this is that surface.
//!
//! The acceleration structure is a pyramid of maximum heights (a "maximum mipmap", Tevs et al. 2008):
//! level `k` stores, for each block of `2^k x 2^k` cells, the highest valid point touching the block,
//! rounded up to f32. A ray is skipped over a whole block when its lowest point over the block's span is
//! above the block's maximum, so a ray only visits cells near the surface.

use super::local_maximum::LocalMaximum;
use super::pyramid::{round_up_f32, Level, LOCAL_LEVEL, THIN_SLAB_CELLS};
use crate::surface::HeightMap;
use rayon::prelude::*;
use serde::{Deserialize, Serialize};

/// What happens at the edges of the map.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum EdgeMode {
    /// The paper's set-up: the map is all there is; rays leaving its footprint are lost through the side
    /// (when moving downwards) or escape (when moving upwards).
    #[default]
    Clip,
    /// The map tiles the plane (the last column connects to the first), so a lamp spot larger than the
    /// map still lands on surface everywhere.
    Periodic,
}

/// A height map prepared for ray tracing.
#[derive(Debug, Clone)]
pub struct Heightfield {
    /// Cells along x (points - 1 for clip, points for periodic).
    pub(crate) cells_x: usize,
    /// Cells along y (as along x).
    pub(crate) cells_y: usize,
    /// Point spacing along x, metres.
    pub(crate) dx: f64,
    /// Point spacing along y, metres.
    pub(crate) dy: f64,
    /// Half the map's extent along x (physical x = grid x * dx - half_x).
    pub(crate) half_x: f64,
    /// Half the map's extent along y (physical y = grid y * dy - half_y).
    pub(crate) half_y: f64,
    /// 1 / dx (grid-space directions are multiplied, not divided).
    pub(crate) inv_dx: f64,
    /// 1 / dy.
    pub(crate) inv_dy: f64,
    /// Heights relative to the mean height, metres, NaN where masked; row-major with `z_stride` values
    /// per row. In periodic mode one more column and row repeat the first ones, so the four corners of
    /// every cell are at `base`, `base + 1`, `base + z_stride` and `base + z_stride + 1`.
    pub(crate) z: Vec<f64>,
    /// Values per row of `z`.
    pub(crate) z_stride: usize,
    /// Mean height of the map that was subtracted (the lamp aims at c = (0, 0, mean height)).
    pub(crate) mean_height: f64,
    /// Lowest valid height (relative to the mean).
    pub(crate) z_min: f64,
    /// Highest valid height (relative to the mean).
    pub(crate) z_max: f64,
    /// Bottom of the slab rays are clipped to: [z_min, z_max] widened by a margin, so that a flat
    /// map is a slab of non-zero thickness.
    pub(crate) slab_min: f64,
    /// Top of that slab.
    pub(crate) slab_max: f64,
    /// The edge mode the field was built for.
    pub(crate) edges: EdgeMode,
    /// The block maxima of every level, one after the other (see [`Level`]).
    pub(crate) pyramid: Vec<f32>,
    /// `levels[k]`: where level `k` (blocks of `2^k x 2^k` cells; level 0 are the cells) lies in
    /// `pyramid`.
    pub(crate) levels: Vec<Level>,
    /// Number of cells that touch a masked point.
    pub(crate) hole_cells: usize,
    /// The slab is at most [`THIN_SLAB_CELLS`] cell widths thick: short paths are walked cell by
    /// cell.
    pub(crate) thin_slab: bool,
    /// Neighbourhood bounds (highest point, steepest facet) that end reflected walks early (maps
    /// of at least [`LOCAL_LEVEL`] + 1 levels).
    pub(crate) local_maximum: Option<LocalMaximum>,
}

/// Errors raised when a map cannot be traced.
#[derive(Debug, thiserror::Error, Clone, PartialEq)]
pub enum HeightfieldError {
    /// Fewer than 2 x 2 points, or no valid cell.
    #[error("the map has no surface to trace: {0}")]
    NoSurface(String),
}

impl Heightfield {
    /// Prepares a map for tracing. Heights are taken relative to their mean.
    pub fn new(map: &HeightMap, edges: EdgeMode) -> Result<Self, HeightfieldError> {
        let (px, py) = (map.nx(), map.ny());
        if px < 2 || py < 2 {
            return Err(HeightfieldError::NoSurface(format!(
                "{px} x {py} points: at least 2 x 2 are needed"
            )));
        }
        let heights = map.heights();
        let summary = map.summary();
        let mean_height = summary
            .mean()
            .ok_or_else(|| HeightfieldError::NoSurface("no valid point".into()))?;
        let (cells_x, cells_y, z_stride, z) = match edges {
            EdgeMode::Clip => (
                px - 1,
                py - 1,
                px,
                heights
                    .iter()
                    .map(|h| h - mean_height)
                    .collect::<Vec<f64>>(),
            ),
            EdgeMode::Periodic => {
                // One more column and row: the first ones again.
                let mut z = Vec::with_capacity((px + 1) * (py + 1));
                for j in (0..py).chain(std::iter::once(0)) {
                    let row = &heights[j * px..(j + 1) * px];
                    z.extend(row.iter().map(|h| h - mean_height));
                    z.push(row[0] - mean_height);
                }
                (px, py, px + 1, z)
            }
        };
        // Subtracting a constant keeps the order of the heights (rounding is monotonic), so the
        // extremes relative to the mean are the extremes minus the mean, exactly.
        let (z_min, z_max) = (summary.min - mean_height, summary.max - mean_height);
        let holes_possible = summary.count < heights.len();
        // The levels' places in the pyramid.
        let mut levels = Vec::new();
        let (mut width, mut height, mut offset) = (cells_x, cells_y, 0);
        loop {
            levels.push(Level {
                offset,
                width,
                height,
            });
            offset += (width + 1) * (height + 1);
            if width == 1 && height == 1 {
                break;
            }
            (width, height) = (width.div_ceil(2), height.div_ceil(2));
        }
        let mut pyramid = vec![f32::NEG_INFINITY; offset];
        // Level 0: the maximum of each cell's valid corners (a hole cell still bounds its valid corners,
        // so a block is never skipped while the ray is below a point on its border).
        let level0 = levels[0];
        let counts: Vec<(usize, usize)> = pyramid[..level0.stride() * cells_y]
            .par_chunks_mut(level0.stride())
            .enumerate()
            .map(|(cj, row)| {
                let below = &z[cj * z_stride..(cj + 1) * z_stride];
                let above = &z[(cj + 1) * z_stride..(cj + 2) * z_stride];
                if !holes_possible {
                    level0_row_without_holes(&mut row[..cells_x], below, above);
                    return (0, cells_x);
                }
                let (mut holes, mut valid) = (0, 0);
                for (ci, cell) in row[..cells_x].iter_mut().enumerate() {
                    let corners = [below[ci], below[ci + 1], above[ci], above[ci + 1]];
                    let mut m = f64::NEG_INFINITY;
                    let mut hole = false;
                    for c in corners {
                        if c.is_finite() {
                            m = m.max(c);
                        } else {
                            hole = true;
                        }
                    }
                    if hole {
                        holes += 1;
                    } else {
                        valid += 1;
                    }
                    if m.is_finite() {
                        *cell = round_up_f32(m);
                    }
                }
                (holes, valid)
            })
            .collect();
        let hole_cells: usize = counts.iter().map(|c| c.0).sum();
        let valid_cells: usize = counts.iter().map(|c| c.1).sum();
        if valid_cells == 0 {
            return Err(HeightfieldError::NoSurface(
                "every cell touches a masked point".into(),
            ));
        }
        for k in 1..levels.len() {
            let (child, parent) = (levels[k - 1], levels[k]);
            let (done, rest) = pyramid.split_at_mut(parent.offset);
            for by in 0..parent.height {
                // Children 2 b + 1 past the last block are the -infinity padding.
                let upper = &done[child.index(0, 2 * by)..child.index(0, 2 * by + 2)];
                let (row0, row1) = upper.split_at(child.stride());
                let out = &mut rest[by * parent.stride()..by * parent.stride() + parent.width];
                for (bx, value) in out.iter_mut().enumerate() {
                    let (a, b) = (
                        row0[2 * bx].max(row0[2 * bx + 1]),
                        row1[2 * bx].max(row1[2 * bx + 1]),
                    );
                    *value = a.max(b);
                }
            }
        }
        let local_maximum = (levels.len() > LOCAL_LEVEL + 1).then(|| {
            LocalMaximum::new(
                &pyramid,
                levels[LOCAL_LEVEL],
                (&z, z_stride),
                (cells_x, cells_y),
                (map.dx(), map.dy()),
                edges == EdgeMode::Periodic,
            )
        });
        let slab_pad = 1e-9 * (z_max - z_min) + 1e-6 * map.dx().max(map.dy());
        let (slab_min, slab_max) = (z_min - slab_pad, z_max + slab_pad);
        Ok(Self {
            cells_x,
            cells_y,
            dx: map.dx(),
            dy: map.dy(),
            half_x: (px - 1) as f64 * map.dx() / 2.0,
            half_y: (py - 1) as f64 * map.dy() / 2.0,
            inv_dx: 1.0 / map.dx(),
            inv_dy: 1.0 / map.dy(),
            z,
            z_stride,
            mean_height,
            z_min,
            z_max,
            slab_min,
            slab_max,
            edges,
            pyramid,
            levels,
            hole_cells,
            thin_slab: slab_max - slab_min <= THIN_SLAB_CELLS * map.dx().min(map.dy()),
            local_maximum,
        })
    }

    /// Edge mode the field was built for.
    pub fn edges(&self) -> EdgeMode {
        self.edges
    }
    /// Width of the traced footprint along x, metres (cells x dx).
    pub fn footprint_x(&self) -> f64 {
        self.cells_x as f64 * self.dx
    }
    /// Width of the traced footprint along y, metres.
    pub fn footprint_y(&self) -> f64 {
        self.cells_y as f64 * self.dy
    }
    /// Lowest and highest height relative to the mean, metres.
    pub fn height_slab(&self) -> (f64, f64) {
        (self.z_min, self.z_max)
    }
    /// Mean height of the source map (subtracted from every height here).
    pub fn mean_height(&self) -> f64 {
        self.mean_height
    }
    /// Number of cells that touch a masked point (rays fall through them).
    pub fn hole_cells(&self) -> usize {
        self.hole_cells
    }
    /// Bytes held by the heights and the pyramid.
    pub fn memory_bytes(&self) -> usize {
        let local = self
            .local_maximum
            .as_ref()
            .map_or(0, LocalMaximum::memory_bytes);
        self.z.len() * 8 + self.pyramid.len() * 4 + local
    }

    /// The four corners (z00, z10, z01, z11) of cell (ci, cj).
    #[inline(always)]
    pub(crate) fn cell_corners(&self, ci: usize, cj: usize) -> [f64; 4] {
        let base = cj * self.z_stride + ci;
        let last = base + self.z_stride + 1;
        assert!(last < self.z.len());
        // SAFETY: the assertion above bounds the largest of the four indices.
        unsafe {
            [
                *self.z.get_unchecked(base),
                *self.z.get_unchecked(base + 1),
                *self.z.get_unchecked(base + self.z_stride),
                *self.z.get_unchecked(last),
            ]
        }
    }

    /// Highest point touching block (bx, by) of level `k` (-infinity past the map's last block).
    #[cfg(test)]
    pub(crate) fn block_max(&self, k: usize, bx: usize, by: usize) -> f32 {
        self.pyramid[self.levels[k].index(bx, by)]
    }

    /// Slopes (dz/dx, dz/dy) of one facet: `upper` is the triangle (i,j)(i+1,j+1)(i,j+1).
    #[inline(always)]
    pub(crate) fn facet_slopes(&self, corners: &[f64; 4], upper: bool) -> (f64, f64) {
        let [z00, z10, z01, z11] = *corners;
        if upper {
            ((z11 - z01) / self.dx, (z01 - z00) / self.dy)
        } else {
            ((z10 - z00) / self.dx, (z11 - z10) / self.dy)
        }
    }

    /// Root-mean-square slope of the facets, `sqrt(<|grad z|^2>)` over valid facets: the Beckmann
    /// alpha that the traced surface actually has.
    pub fn facet_rms_slope(&self) -> f64 {
        let mut sum = 0.0;
        let mut count = 0usize;
        for cj in 0..self.cells_y {
            for ci in 0..self.cells_x {
                let c = self.cell_corners(ci, cj);
                if c.iter().all(|v| v.is_finite()) {
                    for upper in [false, true] {
                        let (sx, sy) = self.facet_slopes(&c, upper);
                        sum += sx * sx + sy * sy;
                        count += 1;
                    }
                }
            }
        }
        if count == 0 {
            0.0
        } else {
            (sum / count as f64).sqrt()
        }
    }
}

/// Level 0 of one row of cells of a map without masked points: the highest of each cell's four
/// corners. Branch-free, so that it vectorises; the rounding up to f32 follows.
fn level0_row_without_holes(cells: &mut [f32], below: &[f64], above: &[f64]) {
    let higher = |a: f64, b: f64| if a > b { a } else { b };
    let pairs = below.windows(2).zip(above.windows(2));
    for (cell, (b, a)) in cells.iter_mut().zip(pairs) {
        *cell = round_up_f32(higher(higher(b[0], b[1]), higher(a[0], a[1])));
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn pyramid_bounds_every_point() {
        let map = HeightMap::from_fn(37, 21, 1.0, 1.0, |x, y| (x * 0.3).sin() + (y * 0.17).cos())
            .unwrap();
        for edges in [EdgeMode::Clip, EdgeMode::Periodic] {
            let hf = Heightfield::new(&map, edges).unwrap();
            let top = hf.levels.len() - 1;
            assert_eq!((hf.levels[top].width, hf.levels[top].height), (1, 1));
            assert!(hf.block_max(top, 0, 0) as f64 >= hf.z_max);
            for k in 0..hf.levels.len() {
                let level = hf.levels[k];
                for b in 0..=level.width {
                    assert_eq!(hf.block_max(k, b, level.height), f32::NEG_INFINITY);
                }
                for b in 0..=level.height {
                    assert_eq!(hf.block_max(k, level.width, b), f32::NEG_INFINITY);
                }
                for cj in 0..hf.cells_y {
                    for ci in 0..hf.cells_x {
                        let block = hf.block_max(k, ci >> k, cj >> k) as f64;
                        for c in hf.cell_corners(ci, cj) {
                            assert!(block >= c, "level {k} cell {ci},{cj}");
                        }
                    }
                }
            }
        }
    }

    #[test]
    fn rejects_maps_without_surface() {
        let map = HeightMap::new(1, 3, 1.0, 1.0, vec![0.0; 3]).unwrap();
        assert!(Heightfield::new(&map, EdgeMode::Clip).is_err());
        let nan = f64::NAN;
        let map = HeightMap::new(2, 2, 1.0, 1.0, vec![0.0, nan, 0.0, 0.0]).unwrap();
        assert!(Heightfield::new(&map, EdgeMode::Clip).is_err());
    }
}
