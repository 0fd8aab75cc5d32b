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

use super::fast_math::fast_floor;
use super::heightfield::{EdgeMode, Heightfield};
use super::pyramid::LOCAL_LEVEL;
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
    /// The same normal before normalisation, (-dz/dx, -dz/dy, 1): the reflected direction is
    /// computed from it (see [`reflect_about`](super::reflection::reflect_about)).
    pub facet_normal: DVec3,
    pub facet: FacetId,
}

/// Paths through the slab that cross at most this many cells are walked cell by cell, on maps whose
/// slab is thin (see [`THIN_SLAB_CELLS`](super::pyramid::THIN_SLAB_CELLS)).
const SHORT_WALK_CELLS: f64 = 32.0;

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
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Below {
    No,
    Hole,
    Side,
}

/// A traversal in progress (see [`Heightfield::begin_walk`] and [`Heightfield::walk_step`]): the
/// ray in grid space, moved into the stored tile in periodic mode, and the pyramid node it is in.
#[derive(Debug, Clone, Copy)]
pub(crate) struct Walk {
    /// Physical unit direction.
    direction: DVec3,
    /// Grid-space origin, minus `shift`.
    origin: DVec3,
    /// Whole map periods the ray was moved by (periodic edges; zero for clip).
    shift: DVec3,
    /// Grid-space direction and the inverses of its x and y components.
    grid: (f64, f64, f64),
    inverse: (f64, f64),
    /// Where the ray is (the start of the current node) and where it leaves the slab or footprint.
    t: f64,
    t_hi: f64,
    face: ExitFace,
    level: usize,
    ix: i64,
    iy: i64,
    /// Index step (+1 or -1) along x and y, and 1 or 0: the node border crossed along each axis.
    step: (i64, i64),
    border: (i64, i64),
    below: Below,
    exclude: Option<FacetId>,
    /// The path through a thin slab crosses at most [`SHORT_WALK_CELLS`] cells: it is walked cell
    /// by cell at level 0 (see [`Heightfield::walk_step`]).
    short: bool,
    /// Node visits left before a skimming ray is given up.
    steps_left: u64,
}

#[derive(Debug, Clone, Copy, PartialEq)]
enum ExitFace {
    Top,
    Bottom,
    Side,
}

impl Heightfield {
    /// Grid-space x, y of a physical position (map centre at 0).
    pub(crate) fn to_grid(&self, physical: DVec3) -> DVec3 {
        DVec3::new(
            (physical.x + self.half_x) / self.dx,
            (physical.y + self.half_y) / self.dy,
            physical.z,
        )
    }

    /// Physical position of a grid-space point.
    pub(crate) fn to_physical(&self, grid: DVec3) -> DVec3 {
        DVec3::new(
            grid.x * self.dx - self.half_x,
            grid.y * self.dy - self.half_y,
            grid.z,
        )
    }

    /// Traces one straight ray segment until it meets the surface or leaves the map.
    /// `exclude` is the facet the ray has just left (none for a lamp ray).
    #[inline(always)]
    pub(crate) fn intersect(&self, ray: &GridRay, exclude: Option<FacetId>) -> Traversal {
        match self.edges {
            EdgeMode::Clip => self.traverse::<false>(ray, exclude),
            EdgeMode::Periodic => self.traverse::<true>(ray, exclude),
        }
    }

    /// The traversal, compiled once per edge mode: [`Heightfield::begin_walk`], then
    /// [`Heightfield::walk_step`] until it ends.
    #[inline(always)]
    pub(crate) fn traverse<const PERIODIC: bool>(
        &self,
        ray: &GridRay,
        exclude: Option<FacetId>,
    ) -> Traversal {
        let mut walk = match self.begin_walk::<PERIODIC>(ray, exclude, None) {
            Ok(walk) => walk,
            Err(end) => return end,
        };
        if walk.short {
            return self.walk_cells::<PERIODIC>(walk);
        }
        loop {
            if let Some(end) = self.walk_step::<PERIODIC, false>(&mut walk) {
                return end;
            }
        }
    }

    /// A short walk cell by cell to its end: [`Heightfield::walk_step`] with `CELLS`, repeated, to
    /// the last bit, but with what one cell hands to the next carried instead of recomputed: the
    /// cell's index in the pyramid and the parameters where the ray crosses the cell's borders (the
    /// one not crossed stays valid in the next cell; the one crossed is computed by the same
    /// expression as in walk_step).
    #[inline(always)]
    pub(crate) fn walk_cells<const PERIODIC: bool>(&self, walk: Walk) -> Traversal {
        let gz = walk.grid.2;
        let (inv_gx, inv_gy) = walk.inverse;
        let (step_x, step_y) = walk.step;
        let cells = self.levels[0];
        let stride = cells.stride() as i64;
        let t_hi = walk.t_hi;
        let (mut ix, mut iy) = (walk.ix, walk.iy);
        let (mut o, mut shift) = (walk.origin, walk.shift);
        let (mut t, mut below, mut steps_left) = (walk.t, walk.below, walk.steps_left);
        // Level 0: the node borders are cell borders, within 0..=cells in periodic mode too.
        let mut tx = ((ix + walk.border.0) as f64 - o.x) * inv_gx;
        let mut ty = ((iy + walk.border.1) as f64 - o.y) * inv_gy;
        let mut index = cells.offset as i64 + iy * stride + ix;
        loop {
            if steps_left == 0 {
                return classify(ExitFace::Side, gz);
            }
            steps_left -= 1;
            let t_node_exit = if tx < ty { tx } else { ty };
            let t_end = if t_node_exit < t_hi {
                t_node_exit
            } else {
                t_hi
            };
            debug_assert_eq!(index as usize, cells.index(ix as usize, iy as usize));
            // SAFETY: as in walk_step: ix, iy stay in 0..=width, 0..=height (checked when they
            // move), and every such index lies inside the pyramid.
            let block_max = unsafe { *self.pyramid.get_unchecked(index as usize) } as f64;
            let z_low = o.z + gz * if gz < 0.0 { t_end } else { t };
            if z_low > block_max {
                below = Below::No;
            } else {
                // Kept apart from walk_step: a shared function does not inline here
                // (docs/performance.md).
                match self.cell_test(
                    walk.direction,
                    o,
                    walk.grid,
                    (ix, iy),
                    t,
                    t_end,
                    walk.exclude,
                    below,
                ) {
                    CellOutcome::Hit(mut hit) => {
                        hit.point += shift;
                        return Traversal::Hit(hit);
                    }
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
                return classify(walk.face, gz);
            }
            t = t_node_exit;
            let left = if tx <= ty {
                self.next_cell::<PERIODIC>(
                    (&mut ix, step_x, walk.border.0),
                    (cells.width, self.cells_x),
                    (&mut o.x, &mut shift.x, inv_gx),
                    (&mut index, 1),
                    &mut tx,
                )
            } else {
                self.next_cell::<PERIODIC>(
                    (&mut iy, step_y, walk.border.1),
                    (cells.height, self.cells_y),
                    (&mut o.y, &mut shift.y, inv_gy),
                    (&mut index, stride),
                    &mut ty,
                )
            };
            if left {
                return classify(ExitFace::Side, gz);
            }
        }
    }

    /// [`Heightfield::walk_cells`]'s move to the next cell along one axis: the cell index (with its
    /// step and the border it leaves through), the pyramid index (moved by the cell's, `index_step`
    /// per cell; also when a periodic ray wraps, along its row or column), and the parameter where
    /// the ray crosses the next border along that axis. True when the ray leaves a clipped map.
    #[inline(always)]
    fn next_cell<const PERIODIC: bool>(
        &self,
        (cell, step, border): (&mut i64, i64, i64),
        (nodes, cells): (usize, usize),
        (origin, shift, inverse): (&mut f64, &mut f64, f64),
        (index, index_step): (&mut i64, i64),
        t_cross: &mut f64,
    ) -> bool {
        let before = *cell;
        if step_node::<PERIODIC>(cell, step, nodes, cells, origin, shift).is_none() {
            return true;
        }
        *index += (*cell - before) * index_step;
        *t_cross = ((*cell + border) as f64 - *origin) * inverse;
        false
    }

    /// Sets up the traversal of one ray segment: its interval inside the slab (and the footprint for
    /// clip edges) and the pyramid node it starts in, or how it ends at once (it misses the map's
    /// box). In periodic mode the ray is moved by whole map periods so that it always runs over the
    /// stored tile (the walk's `shift` remembers by how much). `cells` chooses the walk cell by cell
    /// (true) or through the hierarchy (false); None chooses by the length of the path.
    #[inline(always)]
    pub(crate) fn begin_walk<const PERIODIC: bool>(
        &self,
        ray: &GridRay,
        exclude: Option<FacetId>,
        cells: Option<bool>,
    ) -> Result<Walk, Traversal> {
        let d = ray.direction;
        // Grid-space direction; -0 becomes +0 so that a zero component never produces a NaN below.
        let gx = d.x * self.inv_dx + 0.0;
        let gy = d.y * self.inv_dy + 0.0;
        let gz = d.z;
        let (inv_gx, inv_gy) = (1.0 / gx, 1.0 / gy);
        let mut o = ray.origin;

        // Interval of the ray inside the slab (and the footprint for clip edges).
        let (mut t_lo, mut t_hi, mut face) = (0.0f64, f64::INFINITY, ExitFace::Side);
        let mut entered_side = false;
        if gz != 0.0 {
            let t_bottom = (self.slab_min - o.z) / gz;
            let t_top = (self.slab_max - o.z) / gz;
            let (enter, exit, exit_face) = if gz > 0.0 {
                (t_bottom, t_top, ExitFace::Top)
            } else {
                (t_top, t_bottom, ExitFace::Bottom)
            };
            t_lo = t_lo.max(enter);
            if exit < t_hi {
                t_hi = exit;
                face = exit_face;
            }
        } else if o.z < self.slab_min || o.z > self.slab_max {
            return Err(if o.z > self.slab_max {
                Traversal::Escaped
            } else {
                Traversal::ThroughHole
            });
        }
        if !PERIODIC {
            for (origin, inv, extent) in [
                (o.x, inv_gx, self.cells_x as f64),
                (o.y, inv_gy, self.cells_y as f64),
            ] {
                if inv.is_infinite() {
                    if origin < 0.0 || origin > extent {
                        return Err(classify(ExitFace::Side, gz));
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
            return Err(classify(
                if gz > 0.0 {
                    ExitFace::Top
                } else {
                    ExitFace::Side
                },
                gz,
            ));
        }

        // A reflected ray that leaves the slab or the map before it leaves the blocks of its own
        // and those ahead of it (see local_maximum.rs) escapes at once when it climbs faster than
        // any facet there (it starts on the surface, so it stays above it), and otherwise once it
        // is above their highest point. Lamp rays do not use the same bound the other way: their
        // walk's start would wait for a division (docs/performance.md). With periodic edges the
        // bounds and the walk take the stored copy of the cell a reflected ray leaves: this many
        // whole periods from its origin.
        let facet_shift = match (PERIODIC, exclude) {
            (true, Some(facet)) => DVec3::new(
                ((o.x - facet.cell_x as f64 - 0.5) / self.cells_x as f64).round()
                    * self.cells_x as f64,
                ((o.y - facet.cell_y as f64 - 0.5) / self.cells_y as f64).round()
                    * self.cells_y as f64,
                0.0,
            ),
            _ => DVec3::ZERO,
        };
        if let (Some(facet), Some(local)) = (exclude, &self.local_maximum) {
            if gz > 0.0 {
                let block = (
                    facet.cell_x as usize >> LOCAL_LEVEL,
                    facet.cell_y as usize >> LOCAL_LEVEL,
                );
                let (t_region, bound) =
                    local.around(block, o - facet_shift, (gx, gy), (inv_gx, inv_gy));
                if t_hi <= t_region {
                    // (1 + 1e-6: a margin far above the rounding of the direction and the walk.)
                    let across = d.x * d.x + d.y * d.y;
                    if d.z * d.z > f64::from(bound.steepest_squared) * across * (1.0 + 1e-6) {
                        return Err(Traversal::Escaped);
                    }
                    let t_local = (f64::from(bound.highest) - o.z) / gz;
                    if t_local < t_hi {
                        t_hi = t_local.max(t_lo);
                        face = ExitFace::Top;
                    }
                }
            }
        }

        let top = self.levels.len() - 1;
        let (cells_x, cells_y) = (self.cells_x as i64, self.cells_y as i64);
        // Cells the ray's path through the slab crosses at most (one per unit of |gx| + |gy|, plus
        // the first): few enough over a thin slab, and a walk cell by cell costs less than
        // climbing the pyramid.
        let short = cells.unwrap_or_else(|| {
            self.thin_slab && (gx.abs() + gy.abs()) * (t_hi - t_lo) <= SHORT_WALK_CELLS
        });
        // Where the traversal starts: a ray leaving the surface in the cell of the facet it left (the
        // blocks above would be descended through at once; it climbs as it crosses block borders); a
        // lamp ray at the level whose blocks are about an eighth of its path through the slab (the
        // bit length of extent / 8: the path crosses a handful of them, and the levels above would
        // only be descended through).
        let mut shift = DVec3::ZERO;
        let (level, ix, iy) = match exclude {
            Some(facet) => {
                shift = facet_shift;
                (0, facet.cell_x as i64, facet.cell_y as i64)
            }
            None => {
                let extent = gx.abs().max(gy.abs()) * (t_hi - t_lo);
                let level = if short {
                    0
                } else if extent.is_finite() && extent < 1e15 {
                    (64 - ((extent as u64) >> 3).leading_zeros() as usize).min(top)
                } else {
                    top
                };
                let (sx, sy) = (o.x + gx * t_lo, o.y + gy * t_lo);
                if PERIODIC {
                    shift.x = (sx / self.cells_x as f64).floor() * self.cells_x as f64;
                    shift.y = (sy / self.cells_y as f64).floor() * self.cells_y as f64;
                }
                let cell_x = fast_floor(sx - shift.x).clamp(0, cells_x - 1);
                let cell_y = fast_floor(sy - shift.y).clamp(0, cells_y - 1);
                (level, cell_x >> level, cell_y >> level)
            }
        };
        o.x -= shift.x;
        o.y -= shift.y;

        // The node border the ray leaves through is (i + 1) << level along an axis it moves up (or
        // does not move) along, i << level along an axis it moves down.
        let (step_x, border_x) = if gx >= 0.0 { (1i64, 1i64) } else { (-1, 0) };
        let (step_y, border_y) = if gy >= 0.0 { (1i64, 1i64) } else { (-1, 0) };
        Ok(Walk {
            direction: d,
            origin: o,
            shift,
            grid: (gx, gy, gz),
            inverse: (inv_gx, inv_gy),
            t: t_lo,
            t_hi,
            face,
            level,
            ix,
            iy,
            step: (step_x, step_y),
            border: (border_x, border_y),
            // Below the surface is only possible after falling into a hole, or when a lamp ray comes
            // in through the side of the map's block (it meets the sample's edge, not its top).
            below: if entered_side { Below::Side } else { Below::No },
            exclude,
            short,
            steps_left: 64 * (self.cells_x + self.cells_y) as u64 + 4096,
        })
    }

    /// One node of a traversal: skips it when the ray passes over its block, descends into the child
    /// holding the ray, or tests the facets of a cell; then moves to the next node. Returns how the
    /// ray ended, or None while it goes on.
    ///
    /// `CELLS` walks a short path cell by cell: the walk stays at level 0 (it neither climbs nor
    /// descends). It tests the same cells with the same ray intervals as the hierarchical walk: a
    /// block is only passed over there where each of its cells would be here (its maximum bounds
    /// theirs, and the ray's lowest point over the block is at most its lowest over any of them),
    /// and node borders are cell borders, crossed at a parameter computed by the same expression;
    /// so both end alike, to the last bit. Where the path crosses few cells, climbing and
    /// descending saves no visits and each visit costs more.
    #[inline(always)]
    pub(crate) fn walk_step<const PERIODIC: bool, const CELLS: bool>(
        &self,
        walk: &mut Walk,
    ) -> Option<Traversal> {
        let (gx, gy, gz) = walk.grid;
        let (inv_gx, inv_gy) = walk.inverse;
        let (cells_x, cells_y) = (self.cells_x as i64, self.cells_y as i64);
        if walk.steps_left == 0 {
            // A ray skimming the surface for an absurd distance (periodic maps): decide by its
            // direction.
            return Some(classify(ExitFace::Side, gz));
        }
        walk.steps_left -= 1;
        let (level, ix, iy) = (if CELLS { 0 } else { walk.level }, walk.ix, walk.iy);
        let o = walk.origin;
        let node = self.levels[level];
        let (mut edge_x, mut edge_y) =
            ((ix + walk.border.0) << level, (iy + walk.border.1) << level);
        if PERIODIC {
            // The last block of a level may be narrower than 2^level cells.
            edge_x = edge_x.min(cells_x);
            edge_y = edge_y.min(cells_y);
        }
        let tx = (edge_x as f64 - o.x) * inv_gx;
        let ty = (edge_y as f64 - o.y) * inv_gy;
        let t_node_exit = if tx < ty { tx } else { ty };
        let t_end = if t_node_exit < walk.t_hi {
            t_node_exit
        } else {
            walk.t_hi
        };
        let t = walk.t;
        // ix, iy lie in 0..=width, 0..=height (checked when they move), so the index is stored.
        let index = node.index(ix as usize, iy as usize);
        debug_assert!(index < self.pyramid.len());
        // SAFETY: every level's (height + 1) rows of width + 1 values lie inside the pyramid
        // (Heightfield::new), and ix, iy never leave 0..=width, 0..=height (begin_walk clamps them,
        // step_node ends the walk or wraps before they would).
        let block_max = unsafe { *self.pyramid.get_unchecked(index) } as f64;
        let z_low = o.z + gz * if gz < 0.0 { t_end } else { t };
        let clear = z_low > block_max;
        if clear {
            walk.below = Below::No;
        } else if !CELLS && level > 0 {
            // Descend into the child that holds the ray at t: the second child starts at cell
            // (2 i + 1) << (level - 1), and floor(c) >= m exactly when c >= m for an integer m.
            let level = level - 1;
            let (second_x, second_y) = (2 * ix + 1, 2 * iy + 1);
            let child = self.levels[level];
            let (px, py) = (o.x + gx * t, o.y + gy * t);
            // Never into the padding past the last block: the ray is over the footprint (where it
            // is a hair beyond the border by rounding, it stays in the last block, as the start
            // cell of a walk is clamped to the footprint).
            let beyond_x = second_x >= child.width as i64;
            let beyond_y = second_y >= child.height as i64;
            walk.ix = if !beyond_x && px >= (second_x << level) as f64 {
                second_x
            } else {
                second_x - 1
            };
            walk.iy = if !beyond_y && py >= (second_y << level) as f64 {
                second_y
            } else {
                second_y - 1
            };
            walk.level = level;
            return None;
        } else {
            match self.cell_test(
                walk.direction,
                o,
                walk.grid,
                (ix, iy),
                t,
                t_end,
                walk.exclude,
                walk.below,
            ) {
                CellOutcome::Hit(mut hit) => {
                    hit.point += walk.shift;
                    return Some(Traversal::Hit(hit));
                }
                CellOutcome::Below => {
                    return Some(if walk.below == Below::Side {
                        Traversal::LostSide
                    } else {
                        Traversal::ThroughHole
                    })
                }
                CellOutcome::Hole => walk.below = Below::Hole,
                CellOutcome::Miss => walk.below = Below::No,
            }
        }
        if t_end >= walk.t_hi {
            return Some(classify(walk.face, gz));
        }
        walk.t = t_node_exit;
        let crossed_parent = if tx <= ty {
            step_node::<PERIODIC>(
                &mut walk.ix,
                walk.step.0,
                node.width,
                self.cells_x,
                &mut walk.origin.x,
                &mut walk.shift.x,
            )
        } else {
            step_node::<PERIODIC>(
                &mut walk.iy,
                walk.step.1,
                node.height,
                self.cells_y,
                &mut walk.origin.y,
                &mut walk.shift.y,
            )
        };
        let Some(crossed_parent) = crossed_parent else {
            return Some(classify(ExitFace::Side, gz));
        };
        // Climb only after a block the ray passed over: next to the surface, the parent would be
        // descended into again at once.
        if !CELLS && crossed_parent && clear && level < self.levels.len() - 1 {
            walk.level = level + 1;
            walk.ix >>= 1;
            walk.iy >>= 1;
        }
        None
    }

    /// The facets of cell (ci, cj) against the ray piece [ta, tb]; `o` and `g` are the ray's
    /// grid-space origin and direction, `direction` its physical direction.
    #[allow(clippy::too_many_arguments)]
    #[inline(always)]
    fn cell_test(
        &self,
        direction: DVec3,
        o: DVec3,
        (gx, gy, gz): (f64, f64, f64),
        (ci, cj): (i64, i64),
        ta: f64,
        tb: f64,
        exclude: Option<FacetId>,
        below: Below,
    ) -> CellOutcome {
        let (ci, cj) = (ci as usize, cj as usize);
        let [z00, z10, z01, z11] = self.cell_corners(ci, cj);
        // NaN (a masked corner) makes the sum NaN.
        if !(z00 + z10 + z01 + z11).is_finite() {
            return CellOutcome::Hole;
        }
        let (u0, v0) = (o.x - ci as f64, o.y - cj as f64);
        // Split at the diagonal u = v where the ray crosses it inside [ta, tb] (never when it runs
        // parallel to it: then td is infinite or NaN).
        let e0 = u0 - v0;
        let de = gx - gy;
        let td = -e0 / de;
        let split = td > ta && td < tb;
        for piece in 0..1 + split as usize {
            let (a, b) = match (piece, split) {
                (0, true) => (ta, td),
                (0, false) => (ta, tb),
                _ => (td, tb),
            };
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
            let f = |t: f64| o.z + gz * t - (z00 + p * (u0 + gx * t) + q * (v0 + gy * t));
            let fa = f(a);
            let n_unnormalised = DVec3::new(-p * self.inv_dx, -q * self.inv_dy, 1.0);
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
                if direction.dot(n_unnormalised) >= 0.0 {
                    continue;
                }
                a
            };
            let point = DVec3::new(o.x + gx * t_hit, o.y + gy * t_hit, o.z + gz * t_hit);
            return CellOutcome::Hit(SurfaceHit {
                point,
                normal: n_unnormalised.normalize(),
                facet_normal: n_unnormalised,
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

/// Moves a node index one step (`step` = ±1) along an axis with `nodes` nodes at this level. Returns
/// None when the ray leaves a clipped map (past the padding node), otherwise whether the step crossed
/// into another parent node. A periodic ray entering the next copy of the map wraps the index, and
/// its grid-space `origin` moves back by one period of `cells` while `shift` records it.
#[inline(always)]
fn step_node<const PERIODIC: bool>(
    index: &mut i64,
    step: i64,
    nodes: usize,
    cells: usize,
    origin: &mut f64,
    shift: &mut f64,
) -> Option<bool> {
    let old = *index;
    *index += step;
    let nodes = nodes as i64;
    if *index < 0 || *index > nodes || (PERIODIC && *index == nodes) {
        if !PERIODIC {
            return None;
        }
        let period = step as f64 * cells as f64;
        *origin -= period;
        *shift += period;
        *index = if step > 0 { 0 } else { nodes - 1 };
        return Some(true);
    }
    Some(*index >> 1 != old >> 1)
}

fn classify(face: ExitFace, gz: f64) -> Traversal {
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

#[cfg(test)]
mod tests {
    use super::*;
    use crate::surface::HeightMap;
    use crate::trace::local_maximum::LocalMaximum;
    use rand::{Rng, SeedableRng};
    use rand_pcg::Pcg64;

    /// The first front-facing facet the ray meets, by testing every facet of every tile within
    /// `tiles` periods (Möller-Trumbore in grid space, where the ray parameter is unchanged):
    /// (t, point, facet), never the excluded facet and only for t > 0.
    fn brute_force(
        field: &Heightfield,
        ray: &GridRay,
        exclude: Option<FacetId>,
        tiles: i64,
    ) -> Option<(f64, DVec3, FacetId)> {
        let d = ray.direction;
        let g = DVec3::new(d.x / field.dx, d.y / field.dy, d.z);
        let mut best: Option<(f64, DVec3, FacetId)> = None;
        for ty in -tiles..=tiles {
            for tx in -tiles..=tiles {
                for cj in 0..field.cells_y {
                    for ci in 0..field.cells_x {
                        let [z00, z10, z01, z11] = field.cell_corners(ci, cj);
                        let (x, y) = (
                            (ci as i64 + tx * field.cells_x as i64) as f64,
                            (cj as i64 + ty * field.cells_y as i64) as f64,
                        );
                        let p00 = DVec3::new(x, y, z00);
                        let p10 = DVec3::new(x + 1.0, y, z10);
                        let p01 = DVec3::new(x, y + 1.0, z01);
                        let p11 = DVec3::new(x + 1.0, y + 1.0, z11);
                        for (upper, triangle) in [(false, [p00, p10, p11]), (true, [p00, p11, p01])]
                        {
                            let facet = FacetId {
                                cell_x: ci as u32,
                                cell_y: cj as u32,
                                upper,
                            };
                            if exclude == Some(facet) {
                                continue;
                            }
                            let [a, b, c] = triangle;
                            let (e1, e2) = (b - a, c - a);
                            // Front facing: the ray moves against the upward normal.
                            if g.dot(e1.cross(e2)) >= 0.0 {
                                continue;
                            }
                            let h = g.cross(e2);
                            let det = e1.dot(h);
                            let s = ray.origin - a;
                            let u = s.dot(h) / det;
                            let q = s.cross(e1);
                            let v = g.dot(q) / det;
                            let t = e2.dot(q) / det;
                            let tol = 1e-12;
                            let inside = u >= -tol && v >= -tol && u + v <= 1.0 + tol;
                            if inside && t > 1e-12 && best.is_none_or(|(bt, _, _)| t < bt) {
                                best = Some((t, ray.origin + g * t, facet));
                            }
                        }
                    }
                }
            }
        }
        best
    }

    /// A lamp ray (downward unit `direction`) that starts above the slab and passes through the
    /// grid-space point `target`.
    fn lamp_ray_to(field: &Heightfield, target: DVec3, direction: DVec3) -> GridRay {
        let g = DVec3::new(direction.x / field.dx, direction.y / field.dy, direction.z);
        let lift = (field.slab_max + 0.1 - target.z) / -direction.z;
        GridRay {
            origin: target - g * lift,
            direction,
        }
    }

    /// A lamp ray at a random point of the footprint, from 2 to 89.5 deg off the normal in any
    /// azimuth.
    fn random_lamp_ray(rng: &mut Pcg64, field: &Heightfield) -> GridRay {
        let target = DVec3::new(
            rng.random_range(0.0..field.cells_x as f64),
            rng.random_range(0.0..field.cells_y as f64),
            0.0,
        );
        let polar: f64 = rng.random_range(2f64.to_radians()..89.5f64.to_radians());
        let azimuth: f64 = rng.random_range(0.0..std::f64::consts::TAU);
        let direction = DVec3::new(
            polar.sin() * azimuth.cos(),
            polar.sin() * azimuth.sin(),
            -polar.cos(),
        );
        lamp_ray_to(field, target, direction)
    }

    /// The segment after `hit`: from the hit point, mirror-reflected about the facet.
    fn reflected_ray(ray: &GridRay, hit: &SurfaceHit) -> GridRay {
        GridRay {
            origin: hit.point,
            direction: super::super::reflection::reflect(ray.direction, hit.normal),
        }
    }

    /// One straight segment traced to its end by the walk cell by cell (`cells`, as the tracer
    /// runs it: [`Heightfield::walk_cells`]) or the hierarchical one, whatever the length of its
    /// path.
    fn forced_walk(
        field: &Heightfield,
        ray: &GridRay,
        exclude: Option<FacetId>,
        cells: bool,
    ) -> Traversal {
        walk_by(
            field,
            ray,
            exclude,
            if cells {
                Walker::CarriedCells
            } else {
                Walker::Hierarchy
            },
        )
    }

    #[derive(Clone, Copy, Debug)]
    enum Walker {
        /// [`Heightfield::walk_cells`].
        CarriedCells,
        /// [`Heightfield::walk_step`] with `CELLS`, one cell per call.
        SteppedCells,
        /// [`Heightfield::walk_step`] through the pyramid.
        Hierarchy,
    }

    fn walk_by(
        field: &Heightfield,
        ray: &GridRay,
        exclude: Option<FacetId>,
        walker: Walker,
    ) -> Traversal {
        fn run<const PERIODIC: bool>(
            field: &Heightfield,
            ray: &GridRay,
            exclude: Option<FacetId>,
            walker: Walker,
        ) -> Traversal {
            let cells = !matches!(walker, Walker::Hierarchy);
            let mut walk = match field.begin_walk::<PERIODIC>(ray, exclude, Some(cells)) {
                Ok(walk) => walk,
                Err(end) => return end,
            };
            if let Walker::CarriedCells = walker {
                return field.walk_cells::<PERIODIC>(walk);
            }
            loop {
                let end = if cells {
                    field.walk_step::<PERIODIC, true>(&mut walk)
                } else {
                    field.walk_step::<PERIODIC, false>(&mut walk)
                };
                if let Some(end) = end {
                    return end;
                }
            }
        }
        match field.edges {
            EdgeMode::Clip => run::<false>(field, ray, exclude, walker),
            EdgeMode::Periodic => run::<true>(field, ray, exclude, walker),
        }
    }

    /// The walk cell by cell ends exactly like the hierarchical one and like the same walk taken
    /// one [`Heightfield::walk_step`] at a time (the same hit point, normal and facet to the last
    /// bit, or the same way out), on maps large enough for several pyramid
    /// levels, for lamp rays from steep to grazing and the rays they reflect into.
    #[test]
    fn the_walk_cell_by_cell_ends_like_the_hierarchical_walk() {
        let mut rng = Pcg64::seed_from_u64(11);
        let (mut segments, mut hits, mut long) = (0, 0, 0);
        for map_index in 0..24 {
            let edges = if map_index % 2 == 0 {
                EdgeMode::Clip
            } else {
                EdgeMode::Periodic
            };
            let (nx, ny) = (rng.random_range(20..70usize), rng.random_range(20..50usize));
            let amplitude = rng.random_range(0.05..4.0);
            let heights: Vec<f64> = (0..nx * ny)
                .map(|i| {
                    // A masked point now and then.
                    if i % 97 == 13 && map_index % 3 == 0 {
                        f64::NAN
                    } else {
                        rng.random_range(-amplitude..amplitude)
                    }
                })
                .collect();
            let map = HeightMap::new(nx, ny, 1.0, 0.8, heights).unwrap();
            let field = Heightfield::new(&map, edges).unwrap();
            assert!(field.levels.len() >= 5);
            for _ in 0..200 {
                let mut ray = random_lamp_ray(&mut rng, &field);
                let mut exclude = None;
                for _ in 0..4 {
                    let by_cells = forced_walk(&field, &ray, exclude, true);
                    let hierarchical = forced_walk(&field, &ray, exclude, false);
                    let stepped = walk_by(&field, &ray, exclude, Walker::SteppedCells);
                    assert_eq!(
                        format!("{by_cells:?}"),
                        format!("{hierarchical:?}"),
                        "{edges:?} map {map_index}: {ray:?}"
                    );
                    assert_eq!(
                        format!("{by_cells:?}"),
                        format!("{stepped:?}"),
                        "{edges:?} map {map_index}: {ray:?}"
                    );
                    segments += 1;
                    // Cells crossed by the path through the whole slab.
                    let (gx, gy) = (ray.direction.x / field.dx, ray.direction.y / field.dy);
                    let path = (field.slab_max - field.slab_min) / ray.direction.z.abs();
                    if (gx.abs() + gy.abs()) * path > SHORT_WALK_CELLS {
                        long += 1;
                    }
                    let Traversal::Hit(hit) = by_cells else {
                        break;
                    };
                    hits += 1;
                    ray = reflected_ray(&ray, &hit);
                    exclude = Some(hit.facet);
                }
            }
        }
        eprintln!("{segments} segments, {hits} hits, {long} long paths");
        assert!(
            segments > 6000 && hits > 2000 && long > 1000,
            "{segments} segments, {hits} hits, {long} long paths"
        );
    }

    /// A ray reflected into the other facet of its cell meets it there when the cell folds up
    /// across its diagonal (a valley), and the first facet it meets matches brute force whether
    /// the cell is a valley or a ridge (checkerboard heights: every cell is one or the other).
    #[test]
    fn a_reflected_ray_meets_the_other_facet_of_a_valley_cell() {
        let n = 12;
        let heights: Vec<f64> = (0..n * n).map(|k| ((k % n + k / n) % 2) as f64).collect();
        let map = HeightMap::new(n, n, 1.0, 1.0, heights).unwrap();
        for edges in [EdgeMode::Clip, EdgeMode::Periodic] {
            let field = Heightfield::new(&map, edges).unwrap();
            let mut twins = 0;
            for (ci, cj) in [(4, 4), (5, 4), (6, 6), (3, 6)] {
                for (u, v) in [(0.7, 0.3), (0.3, 0.7), (0.9, 0.2), (0.45, 0.55)] {
                    let target = DVec3::new(ci as f64 + u, cj as f64 + v, 0.0);
                    let lamp_ray = lamp_ray_to(&field, target, DVec3::new(0.0, 0.0, -1.0));
                    let arrival = field.intersect(&lamp_ray, None);
                    let Traversal::Hit(first) = arrival else {
                        panic!("{edges:?}: the lamp ray missed cell ({ci}, {cj}): {arrival:?}");
                    };
                    assert_eq!((first.facet.cell_x, first.facet.cell_y), (ci, cj));
                    let ray = reflected_ray(&lamp_ray, &first);
                    let next = field.intersect(&ray, Some(first.facet));
                    let expected = brute_force(&field, &ray, Some(first.facet), 1);
                    match (next, expected) {
                        (Traversal::Hit(hit), Some((_, point, facet))) => {
                            assert_eq!(hit.facet, facet, "{edges:?} cell ({ci}, {cj})");
                            assert!((hit.point - point).length() < 1e-9);
                            let valley = (ci + cj) % 2 == 0;
                            if (facet.cell_x, facet.cell_y) == (ci, cj) {
                                assert!(valley, "the other facet of a ridge was met");
                                twins += 1;
                            }
                        }
                        (Traversal::Hit(hit), None) => {
                            panic!("{edges:?} cell ({ci}, {cj}): hit {hit:?}, brute force none")
                        }
                        (end, Some(found)) => {
                            panic!("{edges:?} cell ({ci}, {cj}): {end:?}, brute force {found:?}")
                        }
                        (_, None) => {}
                    }
                }
            }
            // A vertical ray onto either facet of a valley cell is reflected across the diagonal
            // into the other facet.
            assert_eq!(twins, 8, "{edges:?}");
        }
    }

    /// On a periodic map whose last block is narrower than the others (34 cells along x: the
    /// last block holds 2), the neighbourhood of a ray leaving the last block forward ends where
    /// the next copy's first block ends, and that of a ray leaving the first block backward where
    /// the previous copy's last block begins: a ray that climbs out of the flat floor and leaves
    /// the slab just past them meets the wall there (in the next copy's second block, or the
    /// previous copy's fourth), with the bounds as without them.
    #[test]
    fn periodic_neighbourhoods_end_past_a_narrow_last_block() {
        let slope = 0.5f64;
        let direction = |sign: f64| DVec3::new(sign, 0.0, slope).normalize();
        // (wall cells along x, wall height, start x, direction along x)
        for (wall, height, start, sign) in [(10..13, 7.0, 33.5, 1.0), (26..29, 4.0, 1.5, -1.0)] {
            let (nx, ny) = (34, 20);
            let heights = (0..nx * ny)
                .map(|i| {
                    if wall.contains(&(i % nx)) {
                        height
                    } else {
                        0.0
                    }
                })
                .collect();
            let map = HeightMap::new(nx, ny, 1.0, 1.0, heights).unwrap();
            let field = Heightfield::new(&map, EdgeMode::Periodic).unwrap();
            assert_eq!(field.cells_x, 34);
            let mut uncut = field.clone();
            uncut.local_maximum = None;
            let ray = GridRay {
                // On the floor (heights are relative to the mean).
                origin: DVec3::new(start, 10.2, field.z_min),
                direction: direction(sign),
            };
            let facet = FacetId {
                cell_x: start as u32,
                cell_y: 10,
                upper: false,
            };
            let with_bounds = field.intersect(&ray, Some(facet));
            assert!(matches!(with_bounds, Traversal::Hit(_)), "{with_bounds:?}");
            assert_eq!(
                format!("{with_bounds:?}"),
                format!("{:?}", uncut.intersect(&ray, Some(facet)))
            );
        }
    }

    /// Ending a reflected walk at the neighbourhood bounds (local_maximum.rs: at once when the ray
    /// climbs faster than any facet, otherwise at the highest point) changes no outcome: the same
    /// hits, escapes and losses, to the last bit, as the walk to the slab's top, on smooth and
    /// rough maps with masked points and walls, clipped and periodic, from grazing to steep rays.
    #[test]
    fn reflected_walks_cut_at_the_local_maximum_end_alike() {
        let mut rng = Pcg64::seed_from_u64(23);
        let (mut reflected, mut escaped, mut cut, mut steep) = (0, 0, 0, 0);
        for map_index in 0..16 {
            let (nx, ny) = (
                rng.random_range(40..120usize),
                rng.random_range(40..90usize),
            );
            // Spiky noise on a smooth swell: the local maximum is well below the map's top. Every
            // other map is smooth, so that most rays leave it climbing faster than any facet near
            // them.
            let smooth = map_index % 2 == 0;
            let amplitude = rng.random_range(0.02..if smooth { 0.3 } else { 3.0 });
            let noise = if smooth { 0.02 } else { 1.0 };
            // Half the maps also have walls a few cells thick, 24 to 40 cells apart along x or y,
            // so that the blocks ahead of a ray are often much higher and steeper than those
            // behind it, or than those it is over.
            let walls = map_index % 4 == 1 || map_index % 4 == 2;
            let spacing = rng.random_range(24..40usize);
            let heights: Vec<f64> = (0..nx * ny)
                .map(|i| {
                    let (x, y) = ((i % nx) as f64, (i / nx) as f64);
                    let wall = walls
                        && if map_index % 4 == 1 {
                            (i % nx) % spacing < 3
                        } else {
                            (i / nx) % spacing < 3
                        };
                    if i % 89 == 7 && map_index % 3 == 0 {
                        f64::NAN
                    } else {
                        amplitude
                            * (noise * rng.random_range(-1.0..1.0)
                                + 3.0 * (x * 0.05).sin() * (y * 0.07).cos()
                                + if wall { 12.0 } else { 0.0 })
                    }
                })
                .collect();
            let map = HeightMap::new(nx, ny, 1.0, 0.8, heights).unwrap();
            // Half the maps tile the plane (and their sizes are seldom multiples of a block).
            let edges = if (map_index / 2) % 2 == 1 {
                EdgeMode::Periodic
            } else {
                EdgeMode::Clip
            };
            let field = Heightfield::new(&map, edges).unwrap();
            let Some(local) = &field.local_maximum else {
                panic!("a {nx} x {ny} map has the local maxima");
            };
            let mut uncut = field.clone();
            uncut.local_maximum = None;
            for _ in 0..300 {
                let mut ray = random_lamp_ray(&mut rng, &field);
                let mut exclude = None;
                for _ in 0..6 {
                    let with_local = field.intersect(&ray, exclude);
                    let without = uncut.intersect(&ray, exclude);
                    assert_eq!(
                        format!("{with_local:?}"),
                        format!("{without:?}"),
                        "map {map_index}: {ray:?} leaving {exclude:?}"
                    );
                    if let Some(facet) = exclude {
                        reflected += 1;
                        let block = (facet.cell_y as usize >> LOCAL_LEVEL) * local.width
                            + (facet.cell_x as usize >> LOCAL_LEVEL);
                        let quadrant = LocalMaximum::quadrant((ray.direction.x, ray.direction.y));
                        let bound = local.values[block][quadrant];
                        let highest = f64::from(bound.highest);
                        let d = ray.direction;
                        if d.z * d.z > f64::from(bound.steepest_squared) * (d.x * d.x + d.y * d.y) {
                            steep += 1;
                        }
                        if matches!(with_local, Traversal::Escaped) && ray.origin.z + 1e-9 < highest
                        {
                            escaped += 1;
                        }
                        if highest < field.z_max - 1e-9 {
                            cut += 1;
                        }
                    }
                    let Traversal::Hit(hit) = with_local else {
                        break;
                    };
                    ray = reflected_ray(&ray, &hit);
                    exclude = Some(hit.facet);
                }
            }
        }
        eprintln!("{reflected} reflected, {escaped} escaped from below, {cut} cut, {steep} steep");
        assert!(
            reflected > 3000 && escaped > 1000 && cut > 2000 && steep > 1000,
            "{reflected} reflected segments, {escaped} escaped from below their local maximum, \
             {cut} under a local maximum below the map's top, {steep} climbing faster than any \
             facet near them"
        );
    }

    /// A lamp ray that comes in through a side of the map's box below the map's edge meets the
    /// sample's edge, not its top: it is lost through the side, on each of the four sides and
    /// wherever rounding puts its entry point (a hair inside or outside the border).
    #[test]
    fn a_ray_entering_below_the_edge_is_lost_through_the_side() {
        let mut rng = Pcg64::seed_from_u64(5);
        let (nx, ny) = (48, 40);
        let mut lost = 0;
        // The map rises towards the side the rays come in from (dx = 0.7, dy = 1.1 in grid
        // units), so they enter the box below its highest edge.
        for (side_x, side_y) in [(1.0, 0.0), (-1.0, 0.0), (0.0, 1.0), (0.0, -1.0)] {
            let map = HeightMap::from_fn(nx, ny, 0.7, 1.1, |x, y| {
                0.05 * (side_x * x + side_y * y) + 0.001 * (x * 1.7 + y * 2.3).sin()
            })
            .unwrap();
            for cells in [true, false] {
                let field = Heightfield::new(&map, EdgeMode::Clip).unwrap();
                for _ in 0..500 {
                    // Aim at a point inside the map near the side, coming from beyond it, downwards.
                    let depth = rng.random_range(0.05..0.95);
                    let along = rng.random_range(0.1..0.9);
                    let (cx, cy) = (field.cells_x as f64, field.cells_y as f64);
                    let entry = match (side_x as i32, side_y as i32) {
                        (1, _) => DVec3::new(cx, along * cy, 0.0),
                        (-1, _) => DVec3::new(0.0, along * cy, 0.0),
                        (_, 1) => DVec3::new(along * cx, cy, 0.0),
                        _ => DVec3::new(along * cx, 0.0, 0.0),
                    };
                    let edge_height = field.z_max;
                    let entry_z = field.z_min + depth * (edge_height - field.z_min);
                    let horizontal = DVec3::new(-side_x * field.dx, -side_y * field.dy, 0.0)
                        + DVec3::new(side_y * field.dx, side_x * field.dy, 0.0)
                            * rng.random_range(-0.3..0.3);
                    let direction = (horizontal.normalize() - DVec3::Z * 0.2).normalize();
                    let g = DVec3::new(direction.x / field.dx, direction.y / field.dy, direction.z);
                    let ray = GridRay {
                        origin: DVec3::new(entry.x, entry.y, entry_z) - g * 3.0,
                        direction,
                    };
                    let end = forced_walk(&field, &ray, None, cells);
                    assert!(
                        matches!(end, Traversal::LostSide),
                        "side ({side_x}, {side_y}), cells {cells}: {end:?} for {ray:?}"
                    );
                    lost += 1;
                }
            }
        }
        assert_eq!(lost, 4000);
    }

    fn random_field(rng: &mut Pcg64, edges: EdgeMode) -> Heightfield {
        let (nx, ny) = (rng.random_range(2..14usize), rng.random_range(2..11usize));
        let amplitude = rng.random_range(0.05..0.4);
        let heights: Vec<f64> = (0..nx * ny)
            .map(|_| rng.random_range(-amplitude..amplitude))
            .collect();
        let map = HeightMap::new(nx, ny, 1.0, 1.3, heights).unwrap();
        Heightfield::new(&map, edges).unwrap()
    }

    fn random_direction(rng: &mut Pcg64, upwards: bool) -> DVec3 {
        // Elevation of at least 30 deg, so that periodic rays stay within one tile of the map.
        let z: f64 = rng.random_range(0.5..1.0);
        let a: f64 = rng.random_range(0.0..std::f64::consts::TAU);
        let h = (1.0 - z * z).sqrt();
        DVec3::new(h * a.cos(), h * a.sin(), if upwards { z } else { -z })
    }

    /// Every traversal agrees with testing all facets: the same first hit (point and facet), and a
    /// miss exactly when there is nothing to hit, for lamp rays and for rays leaving a facet.
    #[test]
    fn traversal_finds_the_first_facet_like_brute_force() {
        let mut rng = Pcg64::seed_from_u64(7);
        let (mut hits, mut misses) = (0, 0);
        for map_index in 0..60 {
            let edges = if map_index % 2 == 0 {
                EdgeMode::Clip
            } else {
                EdgeMode::Periodic
            };
            let field = random_field(&mut rng, edges);
            let tiles = if edges == EdgeMode::Periodic { 2 } else { 0 };
            for _ in 0..40 {
                // A lamp ray from above the slab, aimed inside the footprint.
                let target = DVec3::new(
                    rng.random_range(0.0..field.cells_x as f64),
                    rng.random_range(0.0..field.cells_y as f64),
                    0.0,
                );
                let direction = random_direction(&mut rng, false);
                let mut ray = lamp_ray_to(&field, target, direction);
                let mut exclude = None;
                // Follow up to three reflections, checking every segment.
                for step in 0..3 {
                    let expected = brute_force(&field, &ray, exclude, tiles);
                    // The walk cell by cell and the hierarchical one, in turn.
                    let found = forced_walk(&field, &ray, exclude, (map_index / 2 + step) % 2 == 0);
                    match (found, expected) {
                        (Traversal::Hit(hit), Some((_, point, facet))) => {
                            assert!(
                                (hit.point - point).length() < 1e-9,
                                "{edges:?}: hit {:?} expected {point:?}",
                                hit.point
                            );
                            assert_eq!(hit.facet, facet, "{edges:?} at {point:?}");
                            hits += 1;
                            ray = reflected_ray(&ray, &hit);
                            exclude = Some(hit.facet);
                            if ray.direction.z.abs() < 0.5 {
                                break;
                            }
                        }
                        (Traversal::Hit(hit), None) => {
                            panic!(
                                "{edges:?}: traversal hit {:?}, brute force nothing",
                                hit.point
                            )
                        }
                        (other, Some((_, point, _))) => {
                            panic!("{edges:?}: traversal {other:?}, brute force hit {point:?}")
                        }
                        (_, None) => {
                            misses += 1;
                            break;
                        }
                    }
                }
            }
        }
        eprintln!("hits {hits} misses {misses}");
        assert!(hits > 1000 && misses > 300, "hits {hits} misses {misses}");
    }
}
