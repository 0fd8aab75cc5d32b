//! Lobe shapes, not only moments: the traced indicatrix on smooth Gaussian maps against the
//! single-bounce facet model point by point, where the two must agree and where they must part;
//! and the exit hemisphere's total against the reflectance.

use gonio::optics::{facet_indicatrix, Material};
use gonio::surface::synthesis::{gaussian, GaussianSpec};
use gonio::trace::{trace, EdgeMode, Heightfield, Lamp, Receptor, TraceConfig, TraceResult};

/// A periodic Gaussian map of total rms slope about `alpha` (Sdq = 2 Sq / Lc) and its measured
/// facet slope.
fn gaussian_field(alpha: f64, seed: u64) -> (Heightfield, f64) {
    let lc = 2.0e-6;
    let map = gaussian(&GaussianSpec {
        nx: 512,
        ny: 512,
        dx: 0.25e-6,
        sq_m: alpha * lc / 2.0,
        lc_x_m: lc,
        lc_y_m: lc,
        seed,
    })
    .unwrap();
    let field = Heightfield::new(&map, EdgeMode::Periodic).unwrap();
    let alpha = field.facet_rms_slope();
    (field, alpha)
}

const RAYS: usize = 100_000;

fn lobe_trace(field: &Heightfield, theta_deg: f64, material: Material) -> TraceResult {
    let config = TraceConfig {
        lamp: Lamp {
            theta: theta_deg.to_radians(),
            radius: 50e-6,
            ..Lamp::default()
        },
        receptor: Receptor {
            hemisphere: None,
            ..Receptor::default()
        },
        rays: RAYS,
        material,
        edges: EdgeMode::Periodic,
        ..TraceConfig::default()
    };
    trace(field, &config).unwrap()
}

/// The traced indicatrix averaged over `seeds` maps, the standard error of that mean at each
/// viewing angle (the maps' spread over sqrt(seeds): it holds both the Monte-Carlo noise of the
/// rays and the realisation noise of the maps, whose 64 x 64 correlation areas each give a
/// slope distribution a few per cent from the Beckmann one), the mean single-scatter
/// indicatrix, the maps' mean measured slope, and the mean share of multiple scattering.
struct MeanLobe {
    views: Vec<f64>,
    aperture: f64,
    whole: Vec<f64>,
    error: Vec<f64>,
    single: Vec<f64>,
    alpha: f64,
    multiple: f64,
}

fn mean_lobe(alpha_wanted: f64, theta: f64, material: Material, seeds: u64) -> MeanLobe {
    let runs: Vec<(TraceResult, f64)> = (0..seeds)
        .map(|seed| {
            let (field, alpha) = gaussian_field(alpha_wanted, 100 + seed);
            (lobe_trace(&field, theta, material), alpha)
        })
        .collect();
    let n = seeds as f64;
    let points = runs[0].0.indicatrix.len();
    let mean = |f: &dyn Fn(&TraceResult) -> &Vec<f64>| -> Vec<f64> {
        (0..points)
            .map(|k| runs.iter().map(|(r, _)| f(r)[k]).sum::<f64>() / n)
            .collect()
    };
    let whole = mean(&|r| &r.indicatrix);
    let single = mean(&|r| &r.single_scatter_indicatrix);
    let error = (0..points)
        .map(|k| {
            let spread = runs
                .iter()
                .map(|(r, _)| (r.indicatrix[k] - whole[k]).powi(2))
                .sum::<f64>()
                / (n - 1.0);
            (spread / n).sqrt()
        })
        .collect();
    MeanLobe {
        views: runs[0].0.view_angles_deg.clone(),
        aperture: runs[0].0.aperture_deg.to_radians(),
        whole,
        error,
        single,
        alpha: runs.iter().map(|r| r.1).sum::<f64>() / n,
        multiple: runs
            .iter()
            .map(|(r, _)| 1.0 - r.bounce_fractions[0] / r.reflectance)
            .sum::<f64>()
            / n,
    }
}

/// The L2 distance between two indicatrices.
fn l2(a: &[f64], b: &[f64]) -> f64 {
    a.iter()
        .zip(b)
        .map(|(x, y)| (x - y).powi(2))
        .sum::<f64>()
        .sqrt()
}

/// The bound on the L2 distance between the mean traced lobe and the model when the model is
/// right: the expected squared distance is the sum of the squared standard errors, and over the
/// ~20-90 viewing angles in a lobe the distance scatters little about its expectation, so three
/// times its root stays out of reach of chance.
fn bound(lobe: &MeanLobe) -> f64 {
    3.0 * lobe.error.iter().map(|e| e * e).sum::<f64>().sqrt()
}

/// On smooth maps (alpha 0.05 - 0.2) at moderate incidence almost all the light reflects once, and
/// the single-bounce facet model (Beckmann, height-correlated Smith) at the maps' own slope is the
/// traced indicatrix point by point, within the statistics of the traces (see [`bound`]: 3-8 %
/// of the lobe's L2 norm here; the distances measured are 0.6-1.8 % of it, and 5 % for alpha 0.2
/// at 60 deg, where masking and a second bounce begin to matter). The bound tells wrong lobes
/// apart: the model 10 % wider, shifted by a third of its width, or 15 % higher lies outside it
/// (checked on the model itself).
#[test]
fn smooth_gaussian_lobes_are_the_facet_models_point_by_point() {
    let glass = Material::dielectric(1.5).unwrap();
    for (alpha_wanted, theta, material) in [
        (0.05, 30.0, Material::perfect_mirror()),
        (0.05, 60.0, glass),
        (0.1, 30.0, glass),
        (0.1, 60.0, Material::perfect_mirror()),
        (0.2, 30.0, Material::perfect_mirror()),
        (0.2, 60.0, glass),
    ] {
        let lobe = mean_lobe(alpha_wanted, theta, material, 6);
        let model_at = |alpha: f64| {
            facet_indicatrix(
                f64::to_radians(theta),
                alpha,
                &material,
                lobe.aperture,
                &lobe.views,
            )
        };
        let model = model_at(lobe.alpha);
        let (distance, bound) = (l2(&lobe.whole, &model), bound(&lobe));
        let norm = l2(&model, &vec![0.0; model.len()]);
        assert!(
            distance < bound,
            "alpha {:.3} theta {theta} {material:?}: L2 {distance:.3e} vs bound {bound:.3e} \
             (lobe norm {norm:.3e})",
            lobe.alpha
        );
        // Shifted by a third of the lobe's standard deviation sqrt(2) alpha (at least a step).
        let steps = ((2f64.sqrt() * lobe.alpha).to_degrees() / 3.0)
            .round()
            .max(1.0) as usize;
        let mut shifted = model.clone();
        shifted.rotate_right(steps);
        for (name, wrong) in [
            ("wider", model_at(1.1 * lobe.alpha)),
            ("shifted", shifted),
            ("higher", model.iter().map(|v| 1.15 * v).collect()),
        ] {
            let wrong_distance = l2(&lobe.whole, &wrong);
            assert!(
                wrong_distance > bound,
                "alpha {:.3} theta {theta}: a {name} lobe passes ({wrong_distance:.3e} vs \
                 {bound:.3e})",
                lobe.alpha
            );
        }
    }
}

/// Where the model must part from the trace: on steep maps (alpha 1), where a third to a half of
/// the light reflects more than once (docs/physics.md V6), the whole traced lobe lies outside the
/// bound, while its single-scatter part, which is what the model describes, is within a fraction
/// of that distance (measured: the whole lobe 5 and 3 bounds away at 0 and 45 deg, the single
/// scatter 0.2 and 0.3 bounds). Near grazing incidence (85 deg, alpha 0.3) the lobe departs from
/// the model by 10-20 % of its norm (light one bounce would send below the horizon reflects
/// again, and a real map's masking is not Smith's), but four maps' realisation noise is as
/// large, so that case is not asserted.
#[test]
fn the_facet_model_parts_from_the_trace_where_light_reflects_again() {
    let mirror = Material::perfect_mirror();
    for (alpha_wanted, theta) in [(1.0, 0.0), (1.0, 45.0)] {
        let lobe = mean_lobe(alpha_wanted, theta, mirror, 4);
        let model = facet_indicatrix(
            f64::to_radians(theta),
            lobe.alpha,
            &mirror,
            lobe.aperture,
            &lobe.views,
        );
        let (whole, single) = (l2(&lobe.whole, &model), l2(&lobe.single, &model));
        let bound = bound(&lobe);
        assert!(
            whole > bound,
            "alpha {:.3} theta {theta}: the lobe ({whole:.3e}) should part from one bounce \
             (bound {bound:.3e})",
            lobe.alpha
        );
        if alpha_wanted > 0.5 {
            assert!(lobe.multiple > 0.3, "multiple scattering {}", lobe.multiple);
            assert!(
                single < 0.5 * whole,
                "single scattering {single:.3e} vs the whole lobe {whole:.3e}"
            );
        }
    }
}

/// The exit hemisphere bins every escaped ray (and the Lambertian term) exactly once: its total
/// is the reflectance, not merely at most it.
#[test]
fn the_exit_hemisphere_holds_the_whole_reflectance() {
    let (field, _) = gaussian_field(0.5, 13);
    for (theta, albedo) in [(0.0, 0.0), (45.0, 0.0), (75.0, 0.4), (88.0, 0.0)] {
        let config = TraceConfig {
            lamp: Lamp {
                theta: f64::to_radians(theta),
                radius: 10e-6,
                ..Lamp::default()
            },
            rays: 20_000,
            diffuse_albedo: albedo,
            edges: EdgeMode::Periodic,
            ..TraceConfig::default()
        };
        let result = trace(&field, &config).unwrap();
        let total: f64 = result.hemisphere.as_ref().unwrap().energy.iter().sum();
        assert!(result.reflectance > 0.02);
        assert!(
            (total - result.reflectance).abs() < 1e-12,
            "theta {theta} albedo {albedo}: hemisphere {total} vs reflectance {}",
            result.reflectance
        );
    }
}
