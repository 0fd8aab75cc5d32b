//! The layout of the maximum-mipmap pyramid that [`Heightfield`](super::Heightfield) builds and
//! the traversal and the neighbourhood bounds read: the levels' places, the rounding of heights
//! to f32, and the two constants that decide how the pyramid is used.

/// One level of the maximum mipmap inside [`Heightfield::pyramid`](super::Heightfield::pyramid):
/// `width x height` blocks stored row-major with `stride = width + 1` values per row, plus one
/// more row. The extra column and row hold -infinity (nothing there), so a traversal may look one
/// block past the map's last one without a bounds test and a child index `2 i + 1` is always
/// stored.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(crate) struct Level {
    pub offset: usize,
    pub width: usize,
    pub height: usize,
}

impl Level {
    /// Values per stored row: the blocks and the padding one.
    #[inline(always)]
    pub fn stride(&self) -> usize {
        self.width + 1
    }

    /// Index of block (bx, by) in the pyramid.
    #[inline(always)]
    pub fn index(&self, bx: usize, by: usize) -> usize {
        self.offset + by * self.stride() + bx
    }
}

/// The pyramid level whose blocks are the neighbourhoods' units (8 x 8 cells) of
/// [`LocalMaximum`](super::local_maximum::LocalMaximum).
pub(crate) const LOCAL_LEVEL: usize = 3;

/// A slab at most this many cell widths thick is thin: over a short path the ray's height changes
/// little against the surface's, so the pyramid's blocks are seldom passed over and climbing and
/// descending costs more than it saves (the paper's glossy grade at x50: about 4 cells). Over a
/// thick slab (a rough grade: about 95) a short path is a steep ray, which climbs out of the
/// surface's blocks at once: the hierarchy is cheaper there.
pub(crate) const THIN_SLAB_CELLS: f64 = 16.0;

/// `value` as the nearest f32 at or above it: the pyramid's maxima never fall below a height.
pub(crate) fn round_up_f32(value: f64) -> f32 {
    let v = value as f32;
    if (v as f64) < value {
        v.next_up()
    } else {
        v
    }
}
