//! Properties that hold for every input, checked on generated ones (proptest): where the other
//! tests pin values at chosen points, these sweep the input space and shrink any failure to a
//! small case. Each property is a law of the physics or of the format, not a restatement of the
//! code: Fresnel's bounds and Abelès' relation, a flat surface's reflectance at any incidence, the
//! least-squares plane's indifference to an added plane, the symmetries of the slope parameters,
//! and the X3P writer's exact round trip. The inputs come from a fixed seed: the same on every
//! run.

use crate::common::transposed;
use gonio::formats::{read_format, x3p_bytes, Format, FormatError, ReadOptions};
use gonio::optics::{fresnel_complex, fresnel_p, fresnel_s, ComplexIndex, Material, Polarisation};
use gonio::roughness::{amplitude, slopes};
use gonio::surface::HeightMap;
use gonio::trace::{trace, EdgeMode, Heightfield, Lamp, Receptor, TraceConfig};
use proptest::prelude::*;
use proptest::test_runner::{Config, RngSeed};

/// `cases` generated from a fixed seed, so that every run (and CI) sees the same inputs, and no
/// file of past failures written into the source tree: a failure prints its shrunk input.
fn fixed(cases: u32) -> Config {
    Config {
        cases,
        rng_seed: RngSeed::Fixed(0x67_6f6e_696f),
        failure_persistence: None,
        ..Config::default()
    }
}

/// Heights in [-1, 1] µm, a share of them masked (NaN), with three corners that are never masked
/// so that the valid points span a plane.
fn masked_heights(nx: usize, ny: usize) -> impl Strategy<Value = Vec<f64>> {
    prop::collection::vec(
        prop_oneof![9 => -1e-6..1e-6f64, 1 => Just(f64::NAN)],
        nx * ny,
    )
    .prop_map(move |mut heights| {
        for k in [0, 1, nx] {
            if heights[k].is_nan() {
                heights[k] = 0.25e-6;
            }
        }
        heights
    })
}

/// A map of 2-24 x 2-16 points with spacings of 0.1-10 µm, masked points included.
fn any_map() -> impl Strategy<Value = HeightMap> {
    (2usize..24, 2usize..16, 0.1e-6..10e-6f64, 0.1e-6..10e-6f64).prop_flat_map(
        |(nx, ny, dx, dy)| {
            masked_heights(nx, ny)
                .prop_map(move |heights| HeightMap::new(nx, ny, dx, dy, heights).unwrap())
        },
    )
}

/// The map turned by 180 degrees in its plane (point (i, j) becomes (nx-1-i, ny-1-j)).
fn turned(map: &HeightMap) -> HeightMap {
    let mut heights = map.heights().to_vec();
    heights.reverse();
    HeightMap::new(map.nx(), map.ny(), map.dx(), map.dy(), heights).unwrap()
}

fn close(a: f64, b: f64, relative: f64) -> bool {
    (a - b).abs() <= relative * a.abs().max(b.abs()).max(f64::MIN_POSITIVE)
}

proptest! {
    #![proptest_config(fixed(256))]

    /// Fresnel for any passive medium (n >= 1, k >= 0) at any incidence: 0 <= Rp <= Rs <= 1 (from
    /// Abelès' relation, |rp| = |rs| |rs - cos 2t| / |1 - rs cos 2t| <= |rs| whenever |rs| <= 1);
    /// Rp(45) = Rs(45)^2 exactly; at normal incidence both are |(N - 1)/(N + 1)|^2; with k = 0 the
    /// complex form is Eq. 1.
    #[test]
    fn fresnel_obeys_its_bounds_and_abeles_relation(
        n in 1.0..8.0f64,
        k in prop_oneof![Just(0.0), 0.0..10.0f64],
        cos in 0.0..=1.0f64,
    ) {
        let index = ComplexIndex::new(n, k);
        let r = fresnel_complex(cos, index);
        prop_assert!(r.p >= 0.0 && r.s <= 1.0 + 1e-12, "{r:?}");
        prop_assert!(r.p <= r.s + 1e-12, "Rp {} above Rs {}", r.p, r.s);
        let at45 = fresnel_complex(std::f64::consts::FRAC_1_SQRT_2, index);
        prop_assert!((at45.p - at45.s * at45.s).abs() <= 1e-12, "{at45:?}");
        let normal = fresnel_complex(1.0, index);
        let expected = ((n - 1.0).powi(2) + k * k) / ((n + 1.0).powi(2) + k * k);
        prop_assert!(close(normal.s, expected, 1e-12) && close(normal.p, expected, 1e-12));
        if k == 0.0 {
            prop_assert!((r.s - fresnel_s(cos, n)).abs() <= 1e-12);
            prop_assert!((r.p - fresnel_p(cos, n)).abs() <= 1e-12);
        }
    }

    /// Below the critical angle of a medium of lower index (n < 1) every polarisation is totally
    /// reflected, and above it none is.
    #[test]
    fn total_internal_reflection_starts_at_the_critical_angle(
        n in 0.2..0.99f64,
        past in 0.001..0.999f64,
    ) {
        let critical_cos = (1.0 - n * n).sqrt();
        // A cosine a share `past` of the way from the critical angle to grazing, and one as far
        // the other way towards normal incidence.
        let beyond = critical_cos * (1.0 - past);
        let before = critical_cos + (1.0 - critical_cos) * past;
        prop_assert_eq!((fresnel_s(beyond, n), fresnel_p(beyond, n)), (1.0, 1.0));
        prop_assert!(fresnel_s(before, n) < 1.0 && fresnel_p(before, n) < 1.0);
    }

    /// The least-squares plane of a map plus any plane is the map's own plus that plane, so the
    /// levelled heights do not change (masked points included).
    #[test]
    fn levelling_removes_any_added_plane(
        map in any_map(),
        offset in -1e-3..1e-3f64,
        slope_x in -0.5..0.5f64,
        slope_y in -0.5..0.5f64,
    ) {
        let mut tilted = map.clone();
        let (nx, ny) = (map.nx(), map.ny());
        for j in 0..ny {
            for i in 0..nx {
                tilted.heights_mut()[j * nx + i] +=
                    offset + slope_x * map.x_of(i) + slope_y * map.y_of(j);
            }
        }
        let plain = map.levelled().unwrap();
        let levelled = tilted.levelled().unwrap();
        // The added plane reaches |offset| + 0.5 (width + height), and rounding of that size is
        // all that may differ.
        let reach = offset.abs() + 0.5 * (map.width() + map.height()) + 1e-6;
        for (k, (a, b)) in plain.heights().iter().zip(levelled.heights()).enumerate() {
            prop_assert_eq!(a.is_nan(), b.is_nan());
            if a.is_finite() {
                prop_assert!((a - b).abs() <= 1e-9 * reach, "point {}: {} vs {}", k, a, b);
            }
        }
    }

    /// Sdq and Sdr are properties of the surface, not of how its grid is laid out: the same map
    /// transposed (with dx and dy swapped) or turned by 180 degrees has the same slopes; scaling
    /// the heights by c scales Sdq by |c|.
    #[test]
    fn slopes_do_not_depend_on_the_grids_orientation(map in any_map(), c in 0.1..10.0f64) {
        let Ok(reference) = slopes(&map) else {
            // No valid pair in one direction: the layouts below must fail alike.
            prop_assert!(slopes(&transposed(&map)).is_err());
            return Ok(());
        };
        for (what, other) in [("transposed", transposed(&map)), ("turned", turned(&map))] {
            let s = slopes(&other).unwrap();
            prop_assert!(close(s.sdq, reference.sdq, 1e-12), "{what}: Sdq {} vs {}", s.sdq, reference.sdq);
            prop_assert!(
                (s.sdr_percent - reference.sdr_percent).abs() <= 1e-9 * reference.sdr_percent.max(1.0),
                "{what}: Sdr {} vs {}", s.sdr_percent, reference.sdr_percent
            );
        }
        let scaled = slopes(&map.scaled_heights(-c)).unwrap();
        prop_assert!(close(scaled.sdq, c * reference.sdq, 1e-12));
    }

    /// The amplitude parameters about the mean: Sq and Sa scale with |c| and ignore an offset; a
    /// height reversal swaps Sp and Sv and changes the sign of Ssk; Sku does not change.
    #[test]
    fn amplitude_parameters_scale_and_reverse_as_moments_do(
        map in any_map(),
        c in 0.1..10.0f64,
        offset in -1e-4..1e-4f64,
    ) {
        let Ok(reference) = amplitude(&map) else { return Ok(()); };
        let mut moved = map.scaled_heights(-c);
        moved.heights_mut().iter_mut().for_each(|h| *h += offset);
        let a = amplitude(&moved).unwrap();
        // The offset is up to 100 times the heights: its rounding is what may differ.
        let tolerance = 1e-9 * (offset.abs() / (c * reference.sq_m)).max(1.0);
        prop_assert!(close(a.sq_m, c * reference.sq_m, tolerance), "Sq {} vs {}", a.sq_m, c * reference.sq_m);
        prop_assert!(close(a.sa_m, c * reference.sa_m, tolerance));
        prop_assert!(close(a.sp_m, c * reference.sv_m, tolerance));
        prop_assert!(close(a.sv_m, c * reference.sp_m, tolerance));
        prop_assert!((a.ssk + reference.ssk).abs() <= tolerance * reference.ssk.abs().max(1.0));
        prop_assert!(close(a.sku, reference.sku, tolerance));
    }

    /// Any map written as X3P reads back exactly: its size, its spacings' bits, every height,
    /// its mask and its title (XML's special characters included); a single row or column, which
    /// the reader takes for a profile, is refused.
    #[test]
    fn x3p_round_trip_is_exact_for_any_map(
        nx in 1usize..40,
        ny in 1usize..12,
        dx in 1e-9..1e-3f64,
        dy in 1e-9..1e-3f64,
        seed_heights in prop::collection::vec(
            prop_oneof![
                // Heights of every magnitude a map allows, tiny ones (subnormal included), zero
                // and masked points.
                4 => -1e3..1e3f64,
                4 => -1e-6..1e-6f64,
                1 => (-1e-300..1e-300f64).prop_map(|h| h * 1e-10),
                1 => Just(0.0),
                2 => Just(f64::NAN),
            ],
            40 * 12,
        ),
        title in "t[a-zA-Z0-9 <>&\"'µé]{0,16}",
        synthetic in any::<bool>(),
    ) {
        let heights = seed_heights[..nx * ny].to_vec();
        let mut map = HeightMap::new(nx, ny, dx, dy, heights).unwrap();
        map.metadata.title = Some(title.clone());
        map.metadata.synthetic = synthetic;
        if nx < 2 || ny < 2 {
            // A single line is a profile: refused by the writer as by the reader.
            let refused = matches!(x3p_bytes(&map), Err(FormatError::NotAnArealMap { .. }));
            prop_assert!(refused, "a {} x {} map was written", nx, ny);
            return Ok(());
        }
        let bytes = x3p_bytes(&map).unwrap();
        let back = read_format(Format::X3p, &bytes, &ReadOptions::default()).unwrap();
        prop_assert_eq!((back.nx(), back.ny()), (nx, ny));
        prop_assert_eq!((back.dx().to_bits(), back.dy().to_bits()), (dx.to_bits(), dy.to_bits()));
        for (k, (a, b)) in map.heights().iter().zip(back.heights()).enumerate() {
            // Equal values (0 and -0 alike), or both masked.
            prop_assert!(a == b || (a.is_nan() && b.is_nan()), "point {}: {} vs {}", k, a, b);
        }
        prop_assert_eq!(back.mask(), map.mask());
        prop_assert_eq!(back.metadata.title.as_deref(), Some(title.trim()));
        prop_assert_eq!(back.metadata.synthetic, synthetic);
        prop_assert!(back.metadata.warnings.is_empty(), "{:?}", back.metadata.warnings);
    }
}

proptest! {
    // Each case traces a few thousand rays in a debug build.
    #![proptest_config(fixed(24))]

    /// A flat surface reflects every ray once, at the lamp's angle, whatever the lamp's azimuth:
    /// the traced reflectance is the Fresnel reflectance of the light's polarisation, for a
    /// dielectric or an absorbing medium, and all of it is specular.
    #[test]
    fn a_flat_surface_reflects_the_fresnel_share_at_any_incidence(
        theta_deg in 0.0..75.0f64,
        phi_deg in -180.0..180.0f64,
        n in 1.1..4.0f64,
        k in prop_oneof![Just(0.0), 0.0..4.0f64],
        polarisation in prop_oneof![
            Just(Polarisation::Unpolarised), Just(Polarisation::S), Just(Polarisation::P)
        ],
    ) {
        let map = HeightMap::from_fn(96, 96, 1e-6, 1e-6, |_, _| 0.0).unwrap();
        let field = Heightfield::new(&map, EdgeMode::Clip).unwrap();
        let index = ComplexIndex::new(n, k);
        let config = TraceConfig {
            lamp: Lamp {
                theta: theta_deg.to_radians(),
                phi: phi_deg.to_radians(),
                radius: 5e-6,
                ..Lamp::default()
            },
            receptor: Receptor { hemisphere: None, ..Receptor::default() },
            rays: 2000,
            material: Material::from_index(index).unwrap(),
            polarisation,
            edges: EdgeMode::Clip,
            ..TraceConfig::default()
        };
        let result = trace(&field, &config).unwrap();
        let r = fresnel_complex(theta_deg.to_radians().cos(), index);
        let expected = match polarisation {
            Polarisation::Unpolarised => r.unpolarised(),
            Polarisation::S => r.s,
            Polarisation::P => r.p,
        };
        prop_assert_eq!(result.missed_fraction, 0.0);
        prop_assert!((result.reflectance - expected).abs() <= 1e-9, "{} vs {}", result.reflectance, expected);
        prop_assert!((result.specular_reflectance - expected).abs() <= 1e-9);
        prop_assert!((result.mean_bounces - 1.0).abs() <= 1e-12);
    }
}
