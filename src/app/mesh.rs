//! The triangle mesh the 3D view draws: the height map decimated to at most [`MAX_MESH_POINTS`]
//! points per side (level of detail), with per-vertex normals and a false colour by height.
//!
//! Coordinates are "view units": the map's larger half-width is 1, x and y centred on the map centre
//! (the lamp's aim point c), z the height above the mean in the same unit, unexaggerated. The view
//! multiplies z by its exaggeration in the shader.

/// Largest number of mesh points along either side (keeps frames well under 16 ms).
pub const MAX_MESH_POINTS: usize = 512;

/// One vertex: position (view units), normal (of the unexaggerated surface) and height fraction
/// in [0, 1] for the colour map (negative: a masked point, drawn grey).
#[derive(Debug, Clone, Copy, PartialEq)]
#[repr(C)]
pub struct MeshVertex {
    pub position: [f32; 3],
    pub normal: [f32; 3],
    pub height_fraction: f32,
}

impl MeshVertex {
    /// Bytes per vertex in the GPU buffer.
    pub const STRIDE: usize = 7 * 4;

    fn write(&self, out: &mut Vec<u8>) {
        for value in self
            .position
            .iter()
            .chain(self.normal.iter())
            .chain(std::iter::once(&self.height_fraction))
        {
            out.extend_from_slice(&value.to_le_bytes());
        }
    }
}

/// A decimated, triangulated height map ready for upload.
#[derive(Debug, Clone, PartialEq)]
pub struct MeshData {
    /// Unique per build, so the GPU side knows when to re-upload.
    pub id: u64,
    pub vertices: Vec<MeshVertex>,
    pub indices: Vec<u32>,
    /// Points per side after decimation.
    pub points_x: usize,
    pub points_y: usize,
    /// Metres per view unit (half the larger side of the map).
    pub metres_per_unit: f64,
    /// Half extent of the map along x, view units.
    pub half_x: f32,
    /// Half extent of the map along y, view units.
    pub half_y: f32,
    /// Mean height of the map, metres (view z = (height - mean) / metres_per_unit).
    pub mean_height_m: f64,
    /// Lowest height, metres relative to the mean (the colour bar's bottom).
    pub height_min_m: f64,
    /// Highest height, metres relative to the mean (the colour bar's top).
    pub height_max_m: f64,
    /// z exaggeration that makes the full height range a quarter of the map width.
    pub auto_exaggeration: f32,
}

impl MeshData {
    /// Vertices as little-endian bytes for a vertex buffer.
    pub fn vertex_bytes(&self) -> Vec<u8> {
        let mut bytes = Vec::with_capacity(self.vertices.len() * MeshVertex::STRIDE);
        for vertex in &self.vertices {
            vertex.write(&mut bytes);
        }
        bytes
    }

    /// Indices as little-endian bytes.
    pub fn index_bytes(&self) -> Vec<u8> {
        self.indices.iter().flat_map(|i| i.to_le_bytes()).collect()
    }
}

/// Builds the mesh of a map (heights in metres, row-major `nx` x `ny`, NaN masked).
/// Returns `None` when the map has fewer than 2 x 2 points or no valid point.
pub fn build_mesh(
    id: u64,
    nx: usize,
    ny: usize,
    dx: f64,
    dy: f64,
    heights: &[f64],
) -> Option<MeshData> {
    if nx < 2 || ny < 2 || heights.len() != nx * ny {
        return None;
    }
    let step = nx.max(ny).div_ceil(MAX_MESH_POINTS).max(1);
    let columns: Vec<usize> = (0..nx).step_by(step).collect();
    let rows: Vec<usize> = (0..ny).step_by(step).collect();
    let (points_x, points_y) = (columns.len(), rows.len());
    if points_x < 2 || points_y < 2 {
        return None;
    }
    let valid: Vec<f64> = heights.iter().copied().filter(|h| h.is_finite()).collect();
    if valid.is_empty() {
        return None;
    }
    let mean = valid.iter().sum::<f64>() / valid.len() as f64;
    let (low, high) = valid
        .iter()
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), &h| {
            (lo.min(h - mean), hi.max(h - mean))
        });
    let width = (nx - 1) as f64 * dx;
    let depth = (ny - 1) as f64 * dy;
    let metres_per_unit = (0.5 * width.max(depth)).max(f64::MIN_POSITIVE);
    let range = (high - low).max(f64::MIN_POSITIVE);
    let height_at = |i: usize, j: usize| -> f64 {
        let h = heights.get(j * nx + i).copied().unwrap_or(f64::NAN);
        if h.is_finite() {
            h - mean
        } else {
            f64::NAN
        }
    };
    let mut vertices = Vec::with_capacity(points_x * points_y);
    for (b, &j) in rows.iter().enumerate() {
        for (a, &i) in columns.iter().enumerate() {
            let h = height_at(i, j);
            let (z, fraction) = if h.is_finite() {
                (h, ((h - low) / range) as f32)
            } else {
                (low, -1.0)
            };
            // Central differences on the decimated grid, masked neighbours replaced by the point.
            let neighbour = |a2: usize, b2: usize| -> f64 {
                let value = height_at(columns[a2], rows[b2]);
                if value.is_finite() {
                    value
                } else {
                    z
                }
            };
            let (a0, a1) = (a.saturating_sub(1), (a + 1).min(points_x - 1));
            let (b0, b1) = (b.saturating_sub(1), (b + 1).min(points_y - 1));
            let slope_x = (neighbour(a1, b) - neighbour(a0, b))
                / ((columns[a1] as f64 - columns[a0] as f64).max(1.0) * dx);
            let slope_y = (neighbour(a, b1) - neighbour(a, b0))
                / ((rows[b1] as f64 - rows[b0] as f64).max(1.0) * dy);
            let norm = (1.0 + slope_x * slope_x + slope_y * slope_y).sqrt();
            vertices.push(MeshVertex {
                position: [
                    ((i as f64 * dx - 0.5 * width) / metres_per_unit) as f32,
                    ((j as f64 * dy - 0.5 * depth) / metres_per_unit) as f32,
                    (z / metres_per_unit) as f32,
                ],
                normal: [
                    (-slope_x / norm) as f32,
                    (-slope_y / norm) as f32,
                    (1.0 / norm) as f32,
                ],
                height_fraction: fraction,
            });
        }
    }
    let mut indices = Vec::with_capacity((points_x - 1) * (points_y - 1) * 6);
    for b in 0..points_y - 1 {
        for a in 0..points_x - 1 {
            let v00 = (b * points_x + a) as u32;
            let v10 = v00 + 1;
            let v01 = v00 + points_x as u32;
            let v11 = v01 + 1;
            // The two facets of docs/conventions.md: lower (00, 10, 11), upper (00, 11, 01).
            indices.extend_from_slice(&[v00, v10, v11, v00, v11, v01]);
        }
    }
    let auto_exaggeration = (0.5 * metres_per_unit / range) as f32;
    Some(MeshData {
        id,
        vertices,
        indices,
        points_x,
        points_y,
        metres_per_unit,
        half_x: (0.5 * width / metres_per_unit) as f32,
        half_y: (0.5 * depth / metres_per_unit) as f32,
        mean_height_m: mean,
        height_min_m: low,
        height_max_m: high,
        auto_exaggeration: auto_exaggeration.clamp(1.0, 1e6),
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn plane_mesh_has_the_planes_normal_and_two_facets_per_cell() {
        // z = 0.1 x: normal (-0.1, 0, 1) / |.|
        let (nx, ny, dx) = (5, 4, 1e-6);
        let heights: Vec<f64> = (0..nx * ny).map(|k| 0.1 * (k % nx) as f64 * dx).collect();
        let mesh = build_mesh(1, nx, ny, dx, dx, &heights).unwrap();
        assert_eq!(mesh.indices.len(), (nx - 1) * (ny - 1) * 6);
        let expected = [-0.1 / 1.01f64.sqrt(), 0.0, 1.0 / 1.01f64.sqrt()];
        for vertex in &mesh.vertices {
            for (axis, value) in expected.iter().enumerate() {
                assert!((vertex.normal[axis] as f64 - value).abs() < 1e-5);
            }
        }
        assert!(
            (mesh.half_x - 1.0).abs() < 1e-6,
            "larger side spans [-1, 1]"
        );
    }

    #[test]
    fn large_maps_are_decimated() {
        let n = 1500;
        let heights: Vec<f64> = (0..n * n).map(|k| (k % 7) as f64 * 1e-9).collect();
        let mesh = build_mesh(2, n, n, 1e-6, 1e-6, &heights).unwrap();
        assert!(mesh.points_x <= MAX_MESH_POINTS && mesh.points_y <= MAX_MESH_POINTS);
        assert_eq!(mesh.vertices.len(), mesh.points_x * mesh.points_y);
        assert_eq!(
            mesh.vertex_bytes().len(),
            mesh.vertices.len() * MeshVertex::STRIDE
        );
    }

    #[test]
    fn masked_points_are_flagged() {
        let mut heights = vec![0.0, 1e-6, 2e-6, 3e-6];
        heights[1] = f64::NAN;
        let mesh = build_mesh(3, 2, 2, 1e-6, 1e-6, &heights).unwrap();
        assert!(mesh.vertices[1].height_fraction < 0.0);
        assert!(build_mesh(4, 2, 2, 1e-6, 1e-6, &[f64::NAN; 4]).is_none());
    }
}
