//! The bounce loop (paper Section 4B) and the parallel, deterministic, progressive driver.
//!
//! Each lamp ray is followed through its reflections: at each hit the facet normal gives the mirror
//! direction (Snell's first law) and Fresnel's equations (Eq. 1) the weight, until the ray escapes, is
//! lost through the side, falls through a hole, reaches the bounce limit (trapped) or is ended by
//! Russian roulette (survivors are re-weighted, so the estimate stays unbiased).
//!
//! Rays are traced in fixed chunks of `CHUNK_RAYS`, each with its own random stream derived from the
//! seed and the chunk index, and chunk tallies are summed in chunk order: the same seed gives
//! bit-identical results whatever the number of threads.

use super::config::TraceConfig;
use super::error::TraceError;
use super::heightfield::{EdgeMode, Heightfield};
use super::intersect::{FacetId, GridRay, Traversal};
use super::lamp::{AngularOrder, LatticeShare, GOLDEN_ANGLE};
use super::receptor::ReceptorGeometry;
use super::reflection::{material_amplitudes, reflect_about, Field, Polarisation};
use super::result::TraceResult;
use super::tally::Tally;
use glam::DVec3;
use rand::Rng;
use rand_pcg::Pcg64;
use rayon::prelude::*;
use std::sync::atomic::{AtomicBool, Ordering};
use std::time::Instant;

/// Rays per deterministic chunk.
pub const CHUNK_RAYS: usize = 2048;

/// The random stream of one chunk.
pub(crate) fn chunk_rng(seed: u64, chunk: usize) -> Pcg64 {
    // SplitMix64 of (seed, chunk) gives well-separated streams.
    let mut z = seed ^ (chunk as u64).wrapping_mul(0x9E37_79B9_7F4A_7C15);
    z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
    z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
    z ^= z >> 31;
    Pcg64::new(
        ((z as u128) << 64) | chunk as u128,
        0xa02b_dbf7_bb3c_0a7a_c28f_a16a_64ab_f96d,
    )
}

/// Traces `config.rays` rays over `field` and returns the full result.
///
/// Nobody watches its progress, so it ignores `config.batch_rays` and `config.batch_seconds`: its
/// batches hold as many chunk tallies as fit in 16 MiB (and at least one chunk per thread), since
/// every batch ends with the threads waiting for its last chunk. The result is the same to the last bit:
/// chunks are summed in chunk order whatever the batches.
pub fn trace(field: &Heightfield, config: &TraceConfig) -> Result<TraceResult, TraceError> {
    let geometry = checked_geometry(field, config)?;
    run_batches(
        field,
        config,
        &geometry,
        Batches::Unreported(unreported_batch_chunks(&geometry, config)),
        &AtomicBool::new(false),
        &mut |_| {},
    )
}

/// The chunk tallies [`trace`] holds at once at most (at least one chunk per thread).
pub(crate) const UNREPORTED_BATCH_BYTES: usize = 16 << 20;

/// Chunks per batch in [`trace`]: as many tallies as fit [`UNREPORTED_BATCH_BYTES`], and at least
/// one per thread.
fn unreported_batch_chunks(geometry: &ReceptorGeometry, config: &TraceConfig) -> usize {
    let tally_bytes = Tally::new(geometry, config.max_bounces).memory_bytes();
    (UNREPORTED_BATCH_BYTES / tally_bytes.max(1)).max(rayon::current_num_threads())
}

/// Checks a request against its heightfield and returns the receptor geometry it traces into.
pub(crate) fn checked_geometry(
    field: &Heightfield,
    config: &TraceConfig,
) -> Result<ReceptorGeometry, TraceError> {
    config.validate()?;
    if field.edges() != config.edges {
        return Err(TraceError::InvalidParameter(
            "the heightfield was built for another edge mode".into(),
        ));
    }
    Ok(ReceptorGeometry::new(
        &config.receptor,
        config.lamp.theta,
        config.lamp.phi,
    ))
}

/// Traces in batches, calling `on_batch` with the result so far after each batch, and stops with
/// `TraceError::Cancelled` as soon as `cancel` is set (checked between batches).
pub fn trace_progressive(
    field: &Heightfield,
    config: &TraceConfig,
    cancel: &AtomicBool,
    mut on_batch: impl FnMut(&TraceResult),
) -> Result<TraceResult, TraceError> {
    let geometry = checked_geometry(field, config)?;
    run_batches(
        field,
        config,
        &geometry,
        Batches::Reported,
        cancel,
        &mut on_batch,
    )
}

/// How [`run_batches`] cuts the chunks into batches.
enum Batches {
    /// As `config.batch_rays` and `config.batch_seconds` say, with a result after each batch.
    Reported,
    /// This many chunks per batch, and only the final result.
    Unreported(usize),
}

/// The driver of [`trace`] and [`trace_progressive`]: the chunks in batches, each traced in
/// parallel and summed in chunk order.
fn run_batches(
    field: &Heightfield,
    config: &TraceConfig,
    geometry: &ReceptorGeometry,
    batches: Batches,
    cancel: &AtomicBool,
    on_batch: &mut dyn FnMut(&TraceResult),
) -> Result<TraceResult, TraceError> {
    let chunks = config.rays.div_ceil(CHUNK_RAYS);
    let (mut chunks_per_batch, reported) = match batches {
        Batches::Reported => (whole_groups(config.batch_rays.div_ceil(CHUNK_RAYS)), true),
        Batches::Unreported(chunks) => (chunks.max(1), false),
    };
    let started = Instant::now();
    let mut total = Tally::new(geometry, config.max_bounces);
    let mut next = 0;
    while next < chunks {
        if cancel.load(Ordering::Relaxed) {
            return Err(TraceError::Cancelled);
        }
        let end = (next + chunks_per_batch).min(chunks);
        let batch_started = Instant::now();
        let tallies: Vec<Tally> = (next..end)
            .into_par_iter()
            .map(|chunk| trace_chunk(field, config, geometry, chunk))
            .collect();
        for t in &tallies {
            total.merge(t);
        }
        if reported && config.batch_seconds > 0.0 {
            chunks_per_batch = whole_groups(next_batch_chunks(
                end - next,
                batch_started.elapsed().as_secs_f64(),
                config.batch_seconds,
            ));
        }
        next = end;
        if !reported && next < chunks {
            continue;
        }
        let result = TraceResult::from_tally(
            &total,
            config,
            geometry,
            started.elapsed().as_secs_f64(),
            next == chunks,
        );
        on_batch(&result);
        if next == chunks {
            return Ok(result);
        }
    }
    Ok(TraceResult::from_tally(
        &total,
        config,
        geometry,
        started.elapsed().as_secs_f64(),
        true,
    ))
}

/// `chunks` rounded up to whole groups (at least one): a reported batch ends where a group does,
/// so that every partial result samples the whole lamp disk.
fn whole_groups(chunks: usize) -> usize {
    chunks.max(1).div_ceil(GROUP_CHUNKS) * GROUP_CHUNKS
}

/// Chunks in the next batch so that it takes about `target_s`, from the last batch's speed; grows
/// at most fourfold per batch and keeps every worker thread busy.
fn next_batch_chunks(last_chunks: usize, last_s: f64, target_s: f64) -> usize {
    let threads = rayon::current_num_threads().max(1);
    let per_chunk = last_s.max(1e-6) / last_chunks.max(1) as f64;
    let wanted = (target_s / per_chunk).round() as usize;
    wanted.clamp(threads, (last_chunks * 4).max(threads))
}

/// Traces one chunk. On x86-64 CPUs the same code is compiled twice more and chosen at run time: for
/// x86-64-v3 (AVX2, BMI2, FMA: three-operand instructions and shifts by a register shorten the
/// traversal) and for x86-64-v4 (AVX-512: 32 vector registers instead of 16, so the walk's state
/// spills less). Results are bit-identical either way (Rust never fuses a multiply and an add on its
/// own, and every other instruction rounds the same).
fn trace_chunk(
    field: &Heightfield,
    config: &TraceConfig,
    geometry: &ReceptorGeometry,
    chunk: usize,
) -> Tally {
    #[cfg(target_arch = "x86_64")]
    match x86_64_level() {
        // SAFETY: the CPU has every feature the function is compiled for (checked by the level).
        4 => return unsafe { trace_chunk_x86_64_v4(field, config, geometry, chunk) },
        // SAFETY: as above.
        3 => return unsafe { trace_chunk_x86_64_v3(field, config, geometry, chunk) },
        _ => {}
    }
    trace_chunk_body(field, config, geometry, chunk)
}

/// The x86-64 micro-architecture level whose compilation of the chunk loop this CPU runs: 4 when it
/// has every feature [`trace_chunk_x86_64_v4`] is compiled for, 3 for [`trace_chunk_x86_64_v3`],
/// otherwise 1 (the baseline).
#[cfg(target_arch = "x86_64")]
fn x86_64_level() -> u8 {
    let v3 = std::is_x86_feature_detected!("avx2")
        && std::is_x86_feature_detected!("bmi1")
        && std::is_x86_feature_detected!("bmi2")
        && std::is_x86_feature_detected!("fma")
        && std::is_x86_feature_detected!("lzcnt");
    let v4 = v3
        && std::is_x86_feature_detected!("avx512f")
        && std::is_x86_feature_detected!("avx512vl")
        && std::is_x86_feature_detected!("avx512dq")
        && std::is_x86_feature_detected!("avx512bw");
    if v4 {
        4
    } else if v3 {
        3
    } else {
        1
    }
}

/// [`trace_chunk_body`] compiled for x86-64-v3.
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2,bmi1,bmi2,fma,lzcnt")]
fn trace_chunk_x86_64_v3(
    field: &Heightfield,
    config: &TraceConfig,
    geometry: &ReceptorGeometry,
    chunk: usize,
) -> Tally {
    trace_chunk_body(field, config, geometry, chunk)
}

/// [`trace_chunk_body`] compiled for x86-64-v4.
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx512f,avx512vl,avx512dq,avx512bw,avx2,bmi1,bmi2,fma,lzcnt")]
fn trace_chunk_x86_64_v4(
    field: &Heightfield,
    config: &TraceConfig,
    geometry: &ReceptorGeometry,
    chunk: usize,
) -> Tally {
    trace_chunk_body(field, config, geometry, chunk)
}

/// The chunk loop, with the edge mode chosen once outside it: each loop holds the traversal of
/// one edge mode only, half the code (and the hot part fits the CPU's caches of decoded
/// instructions better).
#[inline(always)]
fn trace_chunk_body(
    field: &Heightfield,
    config: &TraceConfig,
    geometry: &ReceptorGeometry,
    chunk: usize,
) -> Tally {
    match field.edges() {
        EdgeMode::Clip => trace_chunk_edges::<false>(field, config, geometry, chunk),
        EdgeMode::Periodic => trace_chunk_edges::<true>(field, config, geometry, chunk),
    }
}

#[inline(always)]
fn trace_chunk_edges<const PERIODIC: bool>(
    field: &Heightfield,
    config: &TraceConfig,
    geometry: &ReceptorGeometry,
    chunk: usize,
) -> Tally {
    let mut rng = chunk_rng(config.seed, chunk);
    let mut tally = Tally::new(geometry, config.max_bounces);
    let mut feed = LampFeed::new(config, chunk);
    while let Some((origin, direction)) = feed.next_ray(&mut rng) {
        trace_ray::<PERIODIC>(
            field, config, geometry, origin, direction, &mut rng, &mut tally, None,
        );
    }
    tally
}

/// The chunk's lamp rays: a run of consecutive points of its group's lattice ([`LatticeShare`]),
/// which lie in a thin annulus of the disk, in the order of their angles (see [`AngularOrder`]):
/// consecutive rays land next to each other on the surface, so the cells one ray reads are still
/// in the cache for the next (in lattice order they are a golden angle apart). The chunk holds the
/// same rays in either order.
struct LampFeed<'a> {
    lamp: &'a super::lamp::Lamp,
    frame: super::lamp::LampFrame,
    share: LatticeShare,
    /// The chunk's first lattice point and its number of points.
    first: usize,
    count: usize,
    /// Rays fed so far, and the index in the chunk of the next.
    fed: usize,
    next: usize,
    order: AngularOrder,
    /// (sin, cos) of the lattice angle of the next ray, stepped by a rotation (no sine and
    /// cosine per ray): by the angle of the move [`AngularOrder::after`] takes.
    lattice: (f64, f64),
    rotations: [(f64, f64); 3],
}

impl<'a> LampFeed<'a> {
    fn new(config: &'a TraceConfig, chunk: usize) -> Self {
        let (share, points) = chunk_points(config.rays, chunk);
        let order = AngularOrder::new(points.len());
        LampFeed {
            lamp: &config.lamp,
            frame: config.lamp.frame(),
            share,
            first: points.start,
            count: points.len(),
            fed: 0,
            next: 0,
            order,
            lattice: (share.rotation + points.start as f64 * GOLDEN_ANGLE).sin_cos(),
            rotations: order
                .moves()
                .map(|points| (points * GOLDEN_ANGLE).sin_cos()),
        }
    }

    /// The next lamp ray (physical origin, unit direction), if the chunk has one left.
    #[inline(always)]
    fn next_ray(&mut self, rng: &mut Pcg64) -> Option<(DVec3, DVec3)> {
        if self.fed >= self.count {
            return None;
        }
        let (sin_k, cos_k) = self.lattice;
        let ray = self.lamp.ray_at_angle(
            &self.frame,
            &self.share,
            self.first + self.next,
            Some((cos_k, sin_k)),
            rng,
        );
        let (next, taken) = self.order.after(self.next);
        let (step_sin, step_cos) = self.rotations[taken];
        self.lattice = (
            sin_k * step_cos + cos_k * step_sin,
            cos_k * step_cos - sin_k * step_sin,
        );
        self.next = next;
        self.fed += 1;
        Some(ray)
    }
}

/// Chunks per group of lamp rays: each group is a whole lattice over the lamp disk (see
/// [`LatticeShare`]), so the progressive trace reports after whole groups only.
pub const GROUP_CHUNKS: usize = 256;

/// Rays per group of lamp rays.
pub const GROUP_RAYS: usize = GROUP_CHUNKS * CHUNK_RAYS;

/// The lattice of group `group` of a trace of `rays` rays: [`GROUP_RAYS`] points (fewer in the last
/// group) over the whole disk.
pub(crate) fn group_share(rays: usize, group: usize) -> LatticeShare {
    let first = group * GROUP_RAYS;
    let count = (first + GROUP_RAYS).min(rays).saturating_sub(first);
    LatticeShare::of_group(group, count)
}

/// Chunk `chunk`'s lamp points: its group's lattice and the run of its points it traces.
pub(crate) fn chunk_points(rays: usize, chunk: usize) -> (LatticeShare, std::ops::Range<usize>) {
    let share = group_share(rays, chunk / GROUP_CHUNKS);
    let first = (chunk % GROUP_CHUNKS) * CHUNK_RAYS;
    let end = (first + CHUNK_RAYS).min(share.count);
    (share, first.min(end)..end)
}

/// How one ray's path ended.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum PathEnd {
    /// Left the surface upwards in this direction after at least one reflection.
    Escaped(DVec3),
    /// Never touched the map (passed beside it), or left it through the side.
    LostSide,
    /// Fell through a masked point.
    ThroughHole,
    /// Would have reflected once more than the bounce limit allows.
    Trapped,
    /// Ended by Russian roulette.
    Extinguished,
}

/// One lamp ray on its way through its reflections: what the bounce loop carries from one straight
/// segment to the next.
#[derive(Clone, Copy)]
pub(crate) struct LightPath {
    direction: DVec3,
    field_vector: Option<Field>,
    weight: f64,
    bounces: u32,
    last_point: DVec3,
    /// The lamp ray started below the mean plane (a lamp disk reaching under the map).
    from_below: bool,
}

/// What follows a segment of a light path.
pub(crate) enum Next {
    /// Another straight segment (the ray, and the facet it leaves).
    Segment(GridRay, FacetId),
    /// The path ended (already added to the tally).
    End(PathEnd),
}

impl LightPath {
    /// A lamp ray (physical origin, unit direction), counted in `tally`; returns it with its first
    /// segment in grid space.
    #[inline(always)]
    pub(crate) fn start(
        field: &Heightfield,
        config: &TraceConfig,
        geometry: &ReceptorGeometry,
        origin: DVec3,
        direction: DVec3,
        tally: &mut Tally,
    ) -> (Self, GridRay) {
        tally.rays += 1;
        let path = LightPath {
            direction,
            // The receptors' axis across the plane of incidence is the lamp's.
            field_vector: Field::incident(direction, config.polarisation, geometry.across),
            weight: 1.0,
            bounces: 0,
            last_point: DVec3::ZERO,
            from_below: origin.z < 0.0,
        };
        let ray = GridRay {
            origin: field.to_grid(origin),
            direction,
        };
        (path, ray)
    }

    /// Applies how the current segment ended: at a hit, the mirror direction (Snell's first law),
    /// the Fresnel weight (Eq. 1), the bounce limit and Russian roulette, and the next segment;
    /// otherwise the ray's end, added to `tally`. When `points` is given, the physical position of a
    /// hit is appended to it.
    #[inline(always)]
    #[allow(clippy::too_many_arguments)]
    pub(crate) fn advance(
        &mut self,
        traversal: Traversal,
        field: &Heightfield,
        config: &TraceConfig,
        geometry: &ReceptorGeometry,
        rng: &mut Pcg64,
        tally: &mut Tally,
        points: Option<&mut Vec<DVec3>>,
    ) -> Next {
        let end = match traversal {
            // The limit's (N+1)-th reflection does not happen: what reaches it is trapped.
            Traversal::Hit(_) if self.bounces >= config.max_bounces => {
                tally.trapped += self.weight;
                PathEnd::Trapped
            }
            Traversal::Hit(hit) => {
                self.bounces += 1;
                if let Some(points) = points {
                    points.push(field.to_physical(hit.point));
                }
                let direction = self.direction;
                let cos_i = -direction.dot(hit.normal);
                let outgoing = reflect_about(direction, hit.facet_normal);
                let new_weight = match (&mut self.field_vector, config.polarisation) {
                    (Some(f), Polarisation::S | Polarisation::P) => {
                        *f = f.reflected(
                            direction,
                            outgoing,
                            hit.normal,
                            material_amplitudes(&config.material, cos_i),
                        );
                        f.intensity()
                    }
                    _ => {
                        self.weight
                            * config
                                .material
                                .reflectance(cos_i, Polarisation::Unpolarised)
                    }
                };
                let entering = (self.weight - new_weight).max(0.0);
                tally.diffuse += entering * config.diffuse_albedo;
                tally.absorbed += entering * (1.0 - config.diffuse_albedo);
                self.weight = new_weight;
                self.direction = outgoing;
                self.last_point = hit.point;
                if self.weight < config.roulette_threshold && !self.survives_roulette(config, rng) {
                    tally.roulette_killed += 1;
                    PathEnd::Extinguished
                } else {
                    let ray = GridRay {
                        origin: hit.point,
                        direction: outgoing,
                    };
                    return Next::Segment(ray, hit.facet);
                }
            }
            Traversal::Escaped => {
                if self.bounces == 0 {
                    // Passed beside the map without touching it.
                    tally.missed += 1;
                    tally.below_plane += u64::from(self.from_below);
                    tally.lost_side += self.weight;
                    PathEnd::LostSide
                } else {
                    // Only a disk receptor needs to know where the ray left the surface.
                    let point = if geometry.disk.is_some() {
                        field.to_physical(self.last_point)
                    } else {
                        DVec3::ZERO
                    };
                    tally.escape(geometry, self.direction, point, self.weight, self.bounces);
                    PathEnd::Escaped(self.direction)
                }
            }
            Traversal::LostSide => {
                if self.bounces == 0 {
                    tally.missed += 1;
                    tally.below_plane += u64::from(self.from_below);
                }
                tally.lost_side += self.weight;
                PathEnd::LostSide
            }
            Traversal::ThroughHole => {
                tally.through_holes += self.weight;
                PathEnd::ThroughHole
            }
        };
        let b = (self.bounces as usize).min(tally.bounce_histogram.len() - 1);
        tally.bounce_histogram[b] += 1;
        Next::End(end)
    }

    /// Russian roulette for a weight under the threshold: the ray survives with probability
    /// weight / threshold and then carries the threshold weight, so the estimate stays unbiased.
    fn survives_roulette(&mut self, config: &TraceConfig, rng: &mut Pcg64) -> bool {
        let survive = self.weight / config.roulette_threshold;
        if self.weight <= 0.0 || rng.random::<f64>() >= survive {
            return false;
        }
        let boost = config.roulette_threshold / self.weight;
        if let Some(f) = &mut self.field_vector {
            f.scale(boost.sqrt());
        }
        self.weight = config.roulette_threshold;
        true
    }
}

/// Follows one lamp ray (physical origin, unit direction) through its reflections, adding it to
/// `tally`. When `path` is given, the physical positions of the lamp point and of every hit are
/// appended to it. `PERIODIC` must be the field's edge mode (see [`trace_chunk_body`]).
#[allow(clippy::too_many_arguments)]
#[inline(always)]
pub(crate) fn trace_ray<const PERIODIC: bool>(
    field: &Heightfield,
    config: &TraceConfig,
    geometry: &ReceptorGeometry,
    origin: DVec3,
    direction: DVec3,
    rng: &mut Pcg64,
    tally: &mut Tally,
    mut path: Option<&mut Vec<DVec3>>,
) -> PathEnd {
    if let Some(points) = path.as_deref_mut() {
        points.push(origin);
    }
    let (mut light, mut ray) = LightPath::start(field, config, geometry, origin, direction, tally);
    let mut exclude = None;
    loop {
        let traversal = field.traverse::<PERIODIC>(&ray, exclude);
        match light.advance(
            traversal,
            field,
            config,
            geometry,
            rng,
            tally,
            path.as_deref_mut(),
        ) {
            Next::Segment(next, facet) => {
                ray = next;
                exclude = Some(facet);
            }
            Next::End(end) => return end,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The chunks of a group feed each point of the group's lattice once, where the lattice puts
    /// it (the stepped rotation stays within rounding of the direct sine and cosine); the chunks
    /// of a group share its lattice and split it into consecutive runs, and the groups cover the
    /// trace's rays.
    #[test]
    fn the_chunks_feed_every_point_of_their_group_lattice_once() {
        use crate::trace::Lamp;
        use rand::SeedableRng;
        let by_position = |a: &DVec3, b: &DVec3| {
            a.x.total_cmp(&b.x)
                .then(a.y.total_cmp(&b.y))
                .then(a.z.total_cmp(&b.z))
        };
        for rays in [1, 2047, 2048, 2048 + 700, GROUP_RAYS + 3000] {
            let config = TraceConfig {
                rays,
                lamp: Lamp {
                    radius: 1.0,
                    distance: 10.0,
                    ..Lamp::default()
                },
                ..TraceConfig::default()
            };
            let chunks = rays.div_ceil(CHUNK_RAYS);
            let frame = config.lamp.frame();
            let mut rng = Pcg64::seed_from_u64(1);
            let mut total = 0;
            for group in 0..rays.div_ceil(GROUP_RAYS) {
                let share = group_share(rays, group);
                total += share.count;
                let mut covered = 0;
                for chunk in group * GROUP_CHUNKS..((group + 1) * GROUP_CHUNKS).min(chunks) {
                    let (chunk_share, points) = chunk_points(rays, chunk);
                    assert_eq!(chunk_share, share);
                    assert_eq!(points.start, covered, "rays {rays} chunk {chunk}");
                    covered = points.end;
                    let mut expected: Vec<DVec3> = points
                        .clone()
                        .map(|k| config.lamp.ray_of_share(&frame, &share, k, &mut rng).0)
                        .collect();
                    let mut feed = LampFeed::new(&config, chunk);
                    let mut fed: Vec<DVec3> =
                        std::iter::from_fn(|| feed.next_ray(&mut rng).map(|r| r.0)).collect();
                    assert_eq!(fed.len(), points.len(), "rays {rays} chunk {chunk}");
                    expected.sort_by(by_position);
                    fed.sort_by(by_position);
                    for (a, b) in fed.iter().zip(&expected) {
                        assert!((*a - *b).length() < 1e-9, "rays {rays} chunk {chunk}");
                    }
                }
                assert_eq!(covered, share.count, "rays {rays} group {group}");
            }
            assert_eq!(total, rays);
        }
    }
    use crate::surface::synthesis::{gaussian, GaussianSpec};
    use crate::trace::{EdgeMode, HemisphereBins, Lamp, Polarisation};

    /// trace()'s batches hold at most UNREPORTED_BATCH_BYTES of chunk tallies, and at least one
    /// chunk per thread however large a tally is.
    #[test]
    fn unreported_batches_hold_a_bounded_number_of_tallies() {
        let mut config = TraceConfig::default();
        let geometry = |config: &TraceConfig| {
            ReceptorGeometry::new(&config.receptor, config.lamp.theta, config.lamp.phi)
        };
        let tally =
            |config: &TraceConfig| Tally::new(&geometry(config), config.max_bounces).memory_bytes();
        // The default receptor (its hemisphere map included): hundreds of chunks, within the bound.
        let chunks = unreported_batch_chunks(&geometry(&config), &config);
        assert!(chunks > 100, "{chunks}");
        assert!(chunks * tally(&config) <= UNREPORTED_BATCH_BYTES);
        // A hemisphere map of 4 000 000 bins (32 MB a tally): one chunk per thread.
        config.receptor.hemisphere = Some(HemisphereBins {
            polar_bins: 2000,
            azimuth_bins: 2000,
        });
        assert!(tally(&config) > UNREPORTED_BATCH_BYTES);
        assert_eq!(
            unreported_batch_chunks(&geometry(&config), &config),
            rayon::current_num_threads()
        );
    }

    /// The instruction set changes no bit of any tally: the x86-64-v3 and v4 compilations (each
    /// where the CPU has it) and the run-time choice, compared with the baseline compilation chunk
    /// by chunk, for both edge modes, with polarisation, a disk receptor and Russian roulette at
    /// work.
    #[test]
    fn every_instruction_set_gives_the_same_bits() {
        let map = gaussian(&GaussianSpec {
            nx: 96,
            ny: 80,
            dx: 0.2e-6,
            sq_m: 0.3e-6,
            lc_x_m: 1.0e-6,
            lc_y_m: 1.0e-6,
            seed: 3,
        })
        .unwrap();
        for edges in [EdgeMode::Clip, EdgeMode::Periodic] {
            let field = Heightfield::new(&map, edges).unwrap();
            let config = TraceConfig {
                rays: 3 * CHUNK_RAYS,
                edges,
                polarisation: Polarisation::S,
                lamp: Lamp {
                    radius: 4e-6,
                    ..Lamp::default()
                },
                receptor: crate::trace::Receptor {
                    disk: Some(crate::trace::DiskReceptor {
                        radius: 50e-6,
                        distance: 1000e-6,
                        position: None,
                    }),
                    ..Default::default()
                },
                roulette_threshold: 0.05,
                ..TraceConfig::default()
            };
            let geometry = checked_geometry(&field, &config).unwrap();
            for chunk in 0..3 {
                let baseline = trace_chunk_body(&field, &config, &geometry, chunk);
                assert!(baseline.escaped > 0.0 && baseline.disk_signal > 0.0);
                let mut compiled =
                    vec![("dispatched", trace_chunk(&field, &config, &geometry, chunk))];
                #[cfg(target_arch = "x86_64")]
                {
                    let level = x86_64_level();
                    if level >= 3 {
                        // SAFETY: the CPU has the features (level 3 or more).
                        let v3 =
                            unsafe { trace_chunk_x86_64_v3(&field, &config, &geometry, chunk) };
                        compiled.push(("x86-64-v3", v3));
                    }
                    if level >= 4 {
                        // SAFETY: the CPU has the features (level 4).
                        let v4 =
                            unsafe { trace_chunk_x86_64_v4(&field, &config, &geometry, chunk) };
                        compiled.push(("x86-64-v4", v4));
                    }
                }
                for (name, tally) in compiled {
                    assert_eq!(
                        format!("{tally:?}"),
                        format!("{baseline:?}"),
                        "{name}, {edges:?} chunk {chunk}"
                    );
                }
            }
        }
    }
}
