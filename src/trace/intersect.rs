//! Exact ray / heightfield intersection with hierarchical traversal of the maximum mipmap.
//!
//! Rays are expressed in grid space: x and y in cell units (point (i, j) at (i, j)), z in metres, and
//! the ray parameter `t` is the physical path length in metres (the map from physical to grid space is
//! affine, so line-plane intersections are preserved). Inside a cell the ray crosses at most two facets
//! (split at the diagonal u = v); along each piece the signed height above the facet,
//! `f(t) = z_ray(t) - h(x(t), y(t))`, is linear, with slope `dir . N` where `N = (-dz/dx, -dz/dy, 1)`:
//! a sign change from positive to non-positive is a hit, computed exactly by linear interpolation.
//!
//! Watertightness: a ray that reaches a cell already at or below its surface (a crossing exactly on a
//! shared edge, rounded to either side) is a hit at the entry point if it moves into the facet, so no
//! crossing is lost between two cells. Self-hits are impossible: after a reflection the facet the ray
//! left is excluded (a ray leaving a plane cannot meet it again), and its neighbours are only hit when
//! the ray moves into them (a concave crease), which is physical.

use super::heightfield::{EdgeMode, Heightfield};
use glam::DVec3;

/// A ray in grid space.
#[derive(Debug, Clone, Copy)]
pub(crate) struct GridRay {
    /// Origin: x, y in cell units (unwrapped in periodic mode), z in metres relative to the mean height.
    pub origin: DVec3,
    /// Physical unit direction.
    pub direction: DVec3,
}

/// A facet identified by its (wrapped) cell and triangle.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(crate) struct FacetId {
    pub cell_x: u32,
    pub cell_y: u32,
    pub upper: bool,
}

/// Where the ray met the surface.
#[derive(Debug, Clone, Copy)]
pub(crate) struct SurfaceHit {
    /// Hit point in grid space (unwrapped).
    pub point: DVec3,
    /// Unit facet normal (physical space, pointing up).
    pub normal: DVec3,
    pub facet: FacetId,
}

/// How a traversal ended.
#[derive(Debug, Clone, Copy)]
pub(crate) enum Traversal {
    Hit(SurfaceHit),
    /// Left the map's bounding box moving upwards (or sideways upwards).
    Escaped,
    /// Left the footprint moving downwards (clip edges only).
    LostSide,
    /// Fell through masked points below the lowest surface point.
    ThroughHole,
}

enum CellOutcome {
    Hit(SurfaceHit),
    /// Under the surface on entry, after a hole or a side entry.
    Below,
    Hole,
    Miss,
}

/// Why a ray may legitimately be under the surface when it reaches a cell.
#[derive(Clone, Copy, PartialEq, Eq)]
enum Below {
    No,
    Hole,
    Side,
}

#[derive(Clone, Copy, PartialEq)]
enum ExitFace {
    Top,
    Bottom,
    Side,
}

impl Heightfield {
    /// Grid-space x, y of a physical position (map centre at 0).
    pub(crate) fn to_grid(&self, physical: DVec3) -> DVec3 {
        let half_x = (self.points_x - 1) as f64 * self.dx / 2.0;
        let half_y = (self.points_y - 1) as f64 * self.dy / 2.0;
        DVec3::new(
            (physical.x + half_x) / self.dx,
            (physical.y + half_y) / self.dy,
            physical.z,
        )
    }

    /// Physical position of a grid-space point.
    pub(crate) fn to_physical(&self, grid: DVec3) -> DVec3 {
        let half_x = (self.points_x - 1) as f64 * self.dx / 2.0;
        let half_y = (self.points_y - 1) as f64 * self.dy / 2.0;
        DVec3::new(grid.x * self.dx - half_x, grid.y * self.dy - half_y, grid.z)
    }

    /// Traces one straight ray segment until it meets the surface or leaves the map.
    /// `exclude` is the facet the ray has just left (none for a lamp ray).
    pub(crate) fn intersect(&self, ray: &GridRay, exclude: Option<FacetId>) -> Traversal {
        let o = ray.origin;
        let d = ray.direction;
        let g = DVec3::new(d.x / self.dx, d.y / self.dy, d.z);
        let inv_gx = 1.0 / g.x;
        let inv_gy = 1.0 / g.y;

        // Interval of the ray inside the slab [z_min, z_max] (and the footprint for clip edges).
        let (mut t_lo, mut t_hi, mut face) = (0.0f64, f64::INFINITY, ExitFace::Side);
        let mut entered_side = false;
        let (slab_min, slab_max) = (self.z_min - self.slab_pad, self.z_max + self.slab_pad);
        if g.z != 0.0 {
            let t_bottom = (slab_min - o.z) / g.z;
            let t_top = (slab_max - o.z) / g.z;
            let (enter, exit, exit_face) = if g.z > 0.0 {
                (t_bottom, t_top, ExitFace::Top)
            } else {
                (t_top, t_bottom, ExitFace::Bottom)
            };
            t_lo = t_lo.max(enter);
            if exit < t_hi {
                t_hi = exit;
                face = exit_face;
            }
        } else if o.z < slab_min || o.z > slab_max {
            return if o.z > slab_max {
                Traversal::Escaped
            } else {
                Traversal::ThroughHole
            };
        }
        if self.edges == EdgeMode::Clip {
            for (origin, inv, extent) in [
                (o.x, inv_gx, self.cells_x as f64),
                (o.y, inv_gy, self.cells_y as f64),
            ] {
                if inv.is_infinite() {
                    if origin < 0.0 || origin > extent {
                        return self.classify(ExitFace::Side, g.z);
                    }
                    continue;
                }
                let (a, b) = ((0.0 - origin) * inv, (extent - origin) * inv);
                let (enter, exit) = if a < b { (a, b) } else { (b, a) };
                if enter > t_lo {
                    t_lo = enter;
                    entered_side = true;
                }
                if exit < t_hi {
                    t_hi = exit;
                    face = ExitFace::Side;
                }
            }
        }
        // Also true when either bound is NaN (a degenerate ray).
        if !matches!(
            t_lo.partial_cmp(&t_hi),
            Some(std::cmp::Ordering::Less | std::cmp::Ordering::Equal)
        ) {
            // Misses the box entirely: it passes beside or above the map.
            return self.classify(
                if g.z > 0.0 {
                    ExitFace::Top
                } else {
                    ExitFace::Side
                },
                g.z,
            );
        }

        let top = self.levels.len() - 1;
        let step_x: i64 = if g.x > 0.0 { 1 } else { -1 };
        let step_y: i64 = if g.y > 0.0 { 1 } else { -1 };
        // Start at the level whose blocks are about as wide as the ray's path through the slab: the
        // levels above would only be descended through.
        let extent = g.x.abs().max(g.y.abs()) * (t_hi - t_lo);
        let mut level = if exclude.is_some() {
            // A ray leaving the surface starts in the cell it left: blocks above would be descended
            // through at once; it climbs the pyramid as it crosses block borders.
            0
        } else if extent.is_finite() && extent < 1e15 {
            // Blocks of about an eighth of the path (the bit length of extent / 8): the path crosses
            // a handful of them, and the levels above would only be descended through.
            (64 - ((extent as u64) >> 3).leading_zeros() as usize).min(top)
        } else {
            top
        };
        let (mut node_x, mut node_y) = match exclude {
            // A ray leaving a facet of a clipped map starts in that facet's cell (level 0).
            Some(facet) if self.edges == EdgeMode::Clip && level == 0 => (
                Node {
                    period: 0,
                    index: facet.cell_x as i64,
                },
                Node {
                    period: 0,
                    index: facet.cell_y as i64,
                },
            ),
            _ => {
                let start = o + g * t_lo;
                (
                    self.node_of(start.x, self.cells_x, level, 0),
                    self.node_of(start.y, self.cells_y, level, 1),
                )
            }
        };
        let mut t = t_lo;
        // Below the surface is only possible after falling into a hole, or when a lamp ray comes in
        // through the side of the map's block (it meets the sample's edge, not its top surface).
        let mut below = if entered_side { Below::Side } else { Below::No };
        let periodic = self.edges == EdgeMode::Periodic;
        let max_steps = 64 * (self.cells_x + self.cells_y) + 4096;
        for _ in 0..max_steps {
            let (nodes_x, nodes_y) = self.level_dims[level];
            let (x_lo, x_hi) = node_x.span(self.cells_x, level);
            let (y_lo, y_hi) = node_y.span(self.cells_y, level);
            let tx = if g.x > 0.0 {
                (x_hi - o.x) * inv_gx
            } else if g.x < 0.0 {
                (x_lo - o.x) * inv_gx
            } else {
                f64::INFINITY
            };
            let ty = if g.y > 0.0 {
                (y_hi - o.y) * inv_gy
            } else if g.y < 0.0 {
                (y_lo - o.y) * inv_gy
            } else {
                f64::INFINITY
            };
            let t_node_exit = tx.min(ty);
            let t_end = t_node_exit.min(t_hi);
            let block_max =
                self.levels[level][node_y.index as usize * nodes_x + node_x.index as usize] as f64;
            let z_low = o.z + g.z * if g.z < 0.0 { t_end } else { t };
            let clear = z_low > block_max;
            if clear {
                below = Below::No;
            } else if level > 0 {
                // Descend into the child that holds the ray at t.
                let p = o + g * t;
                level -= 1;
                let (child_x, child_y) = self.level_dims[level];
                node_x = node_x.child(p.x, self.cells_x, child_x, level);
                node_y = node_y.child(p.y, self.cells_y, child_y, level);
                continue;
            } else {
                let cell = (node_x.index as usize, node_y.index as usize, x_lo, y_lo);
                match self.cell_test(ray, g, cell, t, t_end, exclude, below) {
                    CellOutcome::Hit(hit) => return Traversal::Hit(hit),
                    CellOutcome::Below => {
                        return if below == Below::Side {
                            Traversal::LostSide
                        } else {
                            Traversal::ThroughHole
                        }
                    }
                    CellOutcome::Hole => below = Below::Hole,
                    CellOutcome::Miss => below = Below::No,
                }
            }
            if t_end >= t_hi {
                return self.classify(face, g.z);
            }
            t = t_node_exit;
            let crossed_parent = if tx <= ty {
                node_x.step(step_x, nodes_x, periodic)
            } else {
                node_y.step(step_y, nodes_y, periodic)
            };
            match crossed_parent {
                None => return self.classify(ExitFace::Side, g.z),
                // Climb only after a block the ray passed over: next to the surface, the parent
                // would be descended into again at once.
                Some(true) if clear && level < top => {
                    level += 1;
                    node_x.index >>= 1;
                    node_y.index >>= 1;
                }
                Some(_) => {}
            }
        }
        // A ray skimming the surface for an absurd distance (periodic maps): decide by its direction.
        self.classify(ExitFace::Side, g.z)
    }

    fn classify(&self, face: ExitFace, gz: f64) -> Traversal {
        match face {
            ExitFace::Top => Traversal::Escaped,
            ExitFace::Bottom => Traversal::ThroughHole,
            ExitFace::Side => {
                if gz > 0.0 {
                    Traversal::Escaped
                } else {
                    Traversal::LostSide
                }
            }
        }
    }

    /// The node at `level` holding grid coordinate `coordinate` along one axis.
    fn node_of(&self, coordinate: f64, cells: usize, level: usize, axis: usize) -> Node {
        let nodes = if axis == 0 {
            self.level_dims[level].0
        } else {
            self.level_dims[level].1
        } as i64;
        let cell = fast_floor(coordinate);
        match self.edges {
            EdgeMode::Clip => Node {
                period: 0,
                index: (cell.clamp(0, cells as i64 - 1) >> level).min(nodes - 1),
            },
            EdgeMode::Periodic => Node {
                period: cell.div_euclid(cells as i64),
                index: (cell.rem_euclid(cells as i64) >> level).min(nodes - 1),
            },
        }
    }

    #[allow(clippy::too_many_arguments)]
    #[inline]
    fn cell_test(
        &self,
        ray: &GridRay,
        g: DVec3,
        (ci, cj, x0, y0): (usize, usize, f64, f64),
        ta: f64,
        tb: f64,
        exclude: Option<FacetId>,
        below: Below,
    ) -> CellOutcome {
        let corners = self.cell_corners(ci, cj);
        if corners.iter().any(|c| !c.is_finite()) {
            return CellOutcome::Hole;
        }
        let [z00, z10, z01, z11] = corners;
        let o = ray.origin;
        let (u0, v0) = (o.x - x0, o.y - y0);
        // Split at the diagonal u = v.
        let e0 = u0 - v0;
        let de = g.x - g.y;
        let mut pieces = [(ta, tb), (tb, tb)];
        if de != 0.0 {
            let td = -e0 / de;
            if td > ta && td < tb {
                pieces = [(ta, td), (td, tb)];
            }
        }
        for (a, b) in pieces {
            if b <= a && !(a == ta && b == tb) {
                continue;
            }
            let mid = 0.5 * (a + b);
            let upper = e0 + de * mid < 0.0; // u < v
            if let Some(ex) = exclude {
                if ex.cell_x as usize == ci && ex.cell_y as usize == cj && ex.upper == upper {
                    continue;
                }
            }
            // Facet plane: h(u, v) = z00 + p u + q v.
            let (p, q) = if upper {
                (z11 - z01, z01 - z00)
            } else {
                (z10 - z00, z11 - z10)
            };
            let f = |t: f64| o.z + g.z * t - (z00 + p * (u0 + g.x * t) + q * (v0 + g.y * t));
            let fa = f(a);
            let slope_x = p / self.dx;
            let slope_y = q / self.dy;
            let n_unnormalised = DVec3::new(-slope_x, -slope_y, 1.0);
            let t_hit = if fa > 0.0 {
                let fb = f(b);
                if fb > 0.0 {
                    continue;
                }
                a + (b - a) * (fa / (fa - fb))
            } else {
                if below != Below::No {
                    return CellOutcome::Below;
                }
                if ray.direction.dot(n_unnormalised) >= 0.0 {
                    continue;
                }
                a
            };
            let point = o + g * t_hit;
            return CellOutcome::Hit(SurfaceHit {
                point,
                normal: n_unnormalised.normalize(),
                facet: FacetId {
                    cell_x: ci as u32,
                    cell_y: cj as u32,
                    upper,
                },
            });
        }
        CellOutcome::Miss
    }
}

/// A node of the pyramid along one axis: which copy of the map (`period`, always 0 for clip edges)
/// and its index within the level.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
struct Node {
    period: i64,
    index: i64,
}

impl Node {
    /// Cell span [lo, hi) in unwrapped cell units.
    #[inline(always)]
    fn span(&self, cells: usize, level: usize) -> (f64, f64) {
        // Signed integers convert to f64 in one instruction (usize needs several).
        let cells = cells as i64;
        let base = (self.period * cells) as f64;
        let lo = self.index << level;
        let hi = ((self.index + 1) << level).min(cells);
        (base + lo as f64, base + hi as f64)
    }

    /// The child (at `child_level`, with `child_nodes` per row) that holds `coordinate`.
    #[inline(always)]
    fn child(&self, coordinate: f64, cells: usize, child_nodes: usize, child_level: usize) -> Node {
        // The second child starts at cell (2 index + 1) << child_level: floor(c) >= m exactly when
        // c >= m for an integer m, so one comparison replaces a floor and a shift.
        let second = 2 * self.index + 1;
        let boundary = (self.period * cells as i64 + (second << child_level)) as f64;
        let index = if second < child_nodes as i64 && coordinate >= boundary {
            second
        } else {
            second - 1
        };
        Node {
            period: self.period,
            index,
        }
    }

    /// Moves one node along the axis. Returns None when the ray leaves a clipped map, otherwise
    /// whether the move crossed into another parent node.
    #[inline(always)]
    fn step(&mut self, step: i64, nodes: usize, periodic: bool) -> Option<bool> {
        let old_parent = self.index >> 1;
        self.index += step;
        if self.index < 0 || self.index >= nodes as i64 {
            if !periodic {
                return None;
            }
            self.period += step;
            self.index = if step > 0 { 0 } else { nodes as i64 - 1 };
            return Some(true);
        }
        Some(self.index >> 1 != old_parent)
    }
}

/// floor() without the libm call (the cast truncates towards zero; values here are far below 2^53).
#[inline(always)]
fn fast_floor(x: f64) -> i64 {
    let t = x as i64;
    if (t as f64) > x {
        t - 1
    } else {
        t
    }
}
