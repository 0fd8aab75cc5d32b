//! The height map as a triangulated surface with a maximum-mipmap acceleration structure.
//!
//! Each cell `[i, i+1] x [j, j+1]` holds two planar facets (conventions.md):
//! lower `(i,j)(i+1,j)(i+1,j+1)` where `u >= v` and upper `(i,j)(i+1,j+1)(i,j+1)` where `u <= v`
//! (u, v the position inside the cell in cell units). The paper reconstructs the surface "using linear
//! interpolation" between measured points; this is that surface.
//!
//! The acceleration structure is a pyramid of maximum heights (a "maximum mipmap", Tevs et al. 2008):
//! level `k` stores, for each block of `2^k x 2^k` cells, the highest valid point touching the block,
//! rounded up to f32. A ray is skipped over a whole block when its lowest point over the block's span is
//! above the block's maximum, so a ray only visits cells near the surface.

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
    /// Points along x and y.
    pub(crate) points_x: usize,
    pub(crate) points_y: usize,
    /// Cells along x and y (points - 1 for clip, points for periodic).
    pub(crate) cells_x: usize,
    pub(crate) cells_y: usize,
    pub(crate) dx: f64,
    pub(crate) dy: f64,
    /// Heights relative to the mean height, metres, row-major, NaN where masked.
    pub(crate) z: Vec<f64>,
    /// Mean height of the map that was subtracted (the lamp aims at c = (0, 0, mean height)).
    pub(crate) mean_height: f64,
    /// Lowest and highest valid height (relative to the mean): the slab rays are clipped to.
    pub(crate) z_min: f64,
    pub(crate) z_max: f64,
    /// Margin added above and below the slab so that a flat map is a slab of non-zero thickness.
    pub(crate) slab_pad: f64,
    pub(crate) edges: EdgeMode,
    /// `levels[k]` holds the block maxima of level `k` (level 0: cells), row-major with
    /// `level_dims[k].0` blocks per row.
    pub(crate) levels: Vec<Vec<f32>>,
    pub(crate) level_dims: Vec<(usize, usize)>,
    /// Fraction of cells that are holes (touch a masked point).
    pub(crate) hole_cells: usize,
}

/// Errors raised when a map cannot be traced.
#[derive(Debug, thiserror::Error, Clone, PartialEq)]
pub enum HeightfieldError {
    /// Fewer than 2 x 2 points, or no valid cell.
    #[error("the map has no surface to trace: {0}")]
    NoSurface(String),
}

fn round_up_f32(value: f64) -> f32 {
    let v = value as f32;
    if (v as f64) < value {
        v.next_up()
    } else {
        v
    }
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
        let mean_height = map
            .mean_height()
            .ok_or_else(|| HeightfieldError::NoSurface("no valid point".into()))?;
        let z: Vec<f64> = map.heights().iter().map(|h| h - mean_height).collect();
        let (cells_x, cells_y) = match edges {
            EdgeMode::Clip => (px - 1, py - 1),
            EdgeMode::Periodic => (px, py),
        };
        let mut z_min = f64::INFINITY;
        let mut z_max = f64::NEG_INFINITY;
        for &h in z.iter().filter(|h| h.is_finite()) {
            z_min = z_min.min(h);
            z_max = z_max.max(h);
        }
        // Level 0: the maximum of each cell's valid corners (a hole cell still bounds its valid corners,
        // so a block is never skipped while the ray is below a point on its border).
        let mut level0 = vec![f32::NEG_INFINITY; cells_x * cells_y];
        let counts: Vec<(usize, usize)> = level0
            .par_chunks_mut(cells_x)
            .enumerate()
            .map(|(cj, row)| {
                let j1 = if cj + 1 == py { 0 } else { cj + 1 };
                let (below, above) = (&z[cj * px..(cj + 1) * px], &z[j1 * px..(j1 + 1) * px]);
                let (mut holes, mut valid) = (0, 0);
                for (ci, cell) in row.iter_mut().enumerate() {
                    let i1 = if ci + 1 == px { 0 } else { ci + 1 };
                    let corners = [below[ci], below[i1], above[ci], above[i1]];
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
                    *cell = if m.is_finite() {
                        round_up_f32(m)
                    } else {
                        f32::NEG_INFINITY
                    };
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
        let mut levels = vec![level0];
        let mut level_dims = vec![(cells_x, cells_y)];
        while {
            let (w, h) = level_dims[level_dims.len() - 1];
            w > 1 || h > 1
        } {
            let (w, h) = level_dims[level_dims.len() - 1];
            let (nw, nh) = (w.div_ceil(2), h.div_ceil(2));
            let prev = &levels[levels.len() - 1];
            let mut next = vec![f32::NEG_INFINITY; nw * nh];
            for bj in 0..nh {
                for bi in 0..nw {
                    let mut m = f32::NEG_INFINITY;
                    for cj in (2 * bj)..(2 * bj + 2).min(h) {
                        for ci in (2 * bi)..(2 * bi + 2).min(w) {
                            m = m.max(prev[cj * w + ci]);
                        }
                    }
                    next[bj * nw + bi] = m;
                }
            }
            levels.push(next);
            level_dims.push((nw, nh));
        }
        Ok(Self {
            points_x: px,
            points_y: py,
            cells_x,
            cells_y,
            dx: map.dx(),
            dy: map.dy(),
            z,
            mean_height,
            z_min,
            z_max,
            slab_pad: 1e-9 * (z_max - z_min) + 1e-6 * map.dx().max(map.dy()),
            edges,
            levels,
            level_dims,
            hole_cells,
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
        self.z.len() * 8 + self.levels.iter().map(|l| l.len() * 4).sum::<usize>()
    }

    /// Height of point (i, j) (wrapped in periodic mode), relative to the mean.
    #[inline(always)]
    pub(crate) fn point(&self, i: usize, j: usize) -> f64 {
        // i < points_x + 1 and j < points_y + 1 always hold for callers (cell index + 1).
        let i = if i == self.points_x { 0 } else { i };
        let j = if j == self.points_y { 0 } else { j };
        self.z[j * self.points_x + i]
    }

    /// The four corners (z00, z10, z01, z11) of cell (ci, cj).
    #[inline(always)]
    pub(crate) fn cell_corners(&self, ci: usize, cj: usize) -> [f64; 4] {
        [
            self.point(ci, cj),
            self.point(ci + 1, cj),
            self.point(ci, cj + 1),
            self.point(ci + 1, cj + 1),
        ]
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

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn pyramid_bounds_every_point() {
        let map = HeightMap::from_fn(37, 21, 1.0, 1.0, |x, y| (x * 0.3).sin() + (y * 0.17).cos())
            .unwrap();
        for edges in [EdgeMode::Clip, EdgeMode::Periodic] {
            let hf = Heightfield::new(&map, edges).unwrap();
            let top = hf.levels.last().unwrap();
            assert_eq!(top.len(), 1);
            assert!(top[0] as f64 >= hf.z_max);
            for (k, level) in hf.levels.iter().enumerate() {
                let (w, _) = hf.level_dims[k];
                for cj in 0..hf.cells_y {
                    for ci in 0..hf.cells_x {
                        let block = level[(cj >> k) * w + (ci >> k)] as f64;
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
