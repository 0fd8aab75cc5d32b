//! A sample of traced ray paths, for drawing in the 3D view (coloured by bounce order).
//!
//! The paths are produced by the same bounce loop as [`super::trace`] (same lamp points, same
//! Fresnel weights, same random streams), so what is drawn is what was counted.

use super::config::TraceConfig;
use super::error::TraceError;
use super::heightfield::{EdgeMode, Heightfield};
use super::tally::Tally;
use super::tracer::{checked_geometry, chunk_rng, group_share, trace_ray, PathEnd, CHUNK_RAYS};
use glam::DVec3;

/// Most paths one call returns (a drawing aid, not a measurement).
pub const MAX_PATHS: usize = 10_000;

/// One lamp ray followed through its reflections.
#[derive(Clone, Debug, PartialEq)]
pub struct RayPath {
    /// Physical positions (metres, map centre at x = y = 0): the lamp point, then every hit.
    pub points: Vec<DVec3>,
    /// How the path ended.
    pub end: PathEnd,
}

impl RayPath {
    /// Number of reflections on the surface.
    pub fn bounces(&self) -> usize {
        self.points.len().saturating_sub(1)
    }
}

/// Traces `count` of the lamp's `config.rays` rays, evenly spread over the lamp disk, and returns
/// their paths: points of the first group's lattice, which covers the whole disk. Each uses the
/// random stream of its chunk, so for Fibonacci sampling without spread or roulette its path is
/// exactly the one the full trace follows.
pub fn trace_paths(
    field: &Heightfield,
    config: &TraceConfig,
    count: usize,
) -> Result<Vec<RayPath>, TraceError> {
    let geometry = checked_geometry(field, config)?;
    if count > MAX_PATHS {
        return Err(TraceError::TooManyPaths { requested: count });
    }
    let frame = config.lamp.frame();
    // The first group's lattice covers the whole lamp disk: evenly spaced points of it keep the
    // draw even.
    let share = group_share(config.rays, 0);
    let count = count.min(share.count);
    let mut tally = Tally::new(&geometry, config.max_bounces);
    let mut paths = Vec::with_capacity(count);
    let trace_one = match field.edges() {
        EdgeMode::Clip => trace_ray::<false>,
        EdgeMode::Periodic => trace_ray::<true>,
    };
    for sample in 0..count {
        let index = (sample * share.count) / count.max(1);
        let mut rng = chunk_rng(config.seed, index / CHUNK_RAYS);
        let mut points = Vec::with_capacity(4);
        let (origin, direction) = config.lamp.ray_of_share(&frame, &share, index, &mut rng);
        let end = trace_one(
            field,
            config,
            &geometry,
            origin,
            direction,
            &mut rng,
            &mut tally,
            Some(&mut points),
        );
        paths.push(RayPath { points, end });
    }
    Ok(paths)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::surface::HeightMap;
    use crate::trace::{EdgeMode, TraceConfig};

    fn flat_field() -> Heightfield {
        let map = HeightMap::new(64, 64, 1e-6, 1e-6, vec![0.0; 64 * 64]).unwrap();
        Heightfield::new(&map, EdgeMode::Clip).unwrap()
    }

    #[test]
    fn flat_map_paths_reflect_once_into_the_specular_direction() {
        let field = flat_field();
        let mut config = TraceConfig::default();
        config.lamp.theta = 60f64.to_radians();
        config.lamp.radius = 10e-6;
        config.lamp.distance = 1e-3;
        config.rays = 1000;
        let paths = trace_paths(&field, &config, 50).unwrap();
        assert_eq!(paths.len(), 50);
        let specular = config.lamp.specular();
        for path in &paths {
            assert_eq!(path.bounces(), 1);
            // The hit lies on the plane z = 0 within the lamp's spot.
            assert!(path.points[1].z.abs() < 1e-12);
            assert!(path.points[1].truncate().length() < 30e-6);
            match path.end {
                PathEnd::Escaped(direction) => assert!((direction - specular).length() < 1e-9),
                other => panic!("expected an escape, got {other:?}"),
            }
        }
    }

    #[test]
    fn a_v_groove_path_has_two_hits_on_opposite_walls() {
        // 45 deg V-grooves along y: a ray at normal incidence hits one wall, then the other.
        let (nx, ny, dx) = (65, 16, 1e-6);
        let period = 16;
        let heights: Vec<f64> = (0..ny)
            .flat_map(|_| {
                (0..nx).map(move |i| {
                    let phase = (i % period) as f64;
                    let half = period as f64 / 2.0;
                    (half - (phase - half).abs()) * dx
                })
            })
            .collect();
        let map = HeightMap::new(nx, ny, dx, dx, heights).unwrap();
        let field = Heightfield::new(&map, EdgeMode::Periodic).unwrap();
        let mut config = TraceConfig {
            edges: EdgeMode::Periodic,
            ..TraceConfig::default()
        };
        config.lamp.theta = 0.0;
        config.lamp.radius = 5e-6;
        config.rays = 200;
        let paths = trace_paths(&field, &config, 20).unwrap();
        let two = paths.iter().filter(|p| p.bounces() == 2).count();
        assert!(two >= 18, "only {two} of 20 paths bounced twice");
        for path in paths.iter().filter(|p| p.bounces() == 2) {
            let a = path.points[1];
            let b = path.points[2];
            assert!(
                (a.z - b.z).abs() < 1e-9,
                "hits at equal heights for a 45 deg groove"
            );
            if let PathEnd::Escaped(direction) = path.end {
                assert!(direction.z > 0.999, "returns straight back up");
            }
        }
    }

    #[test]
    fn too_many_paths_is_an_error() {
        let field = flat_field();
        let config = TraceConfig::default();
        assert!(trace_paths(&field, &config, MAX_PATHS + 1).is_err());
    }
}
