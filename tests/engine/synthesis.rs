//! Synthetic surfaces against their closed forms and requested statistics.

use gonio::roughness::{roughness, texture};
use gonio::surface::synthesis::{
    exponential, flat, fractal, gaussian, paper, plane, sine, FractalSpec, GaussianSpec,
    PaperGrade, MAGNIFICATIONS,
};
use gonio::surface::HeightMap;
use rustfft::num_complex::Complex;
use rustfft::FftPlanner;

const UM: f64 = 1e-6;

fn rms_about_mean(map: &HeightMap) -> f64 {
    let h = map.heights();
    let n = h.len() as f64;
    let mean = h.iter().sum::<f64>() / n;
    (h.iter().map(|z| (z - mean) * (z - mean)).sum::<f64>() / n).sqrt()
}

/// Circular (periodic) autocorrelation along x averaged over rows, normalised to 1 at lag 0; or along
/// y with `along_y`. The generated maps are periodic, so this is the exact estimator.
fn periodic_profile_acf(map: &HeightMap, along_y: bool) -> Vec<f64> {
    let (nx, ny) = (map.nx(), map.ny());
    let (len, lines) = if along_y { (ny, nx) } else { (nx, ny) };
    let at = |line: usize, k: usize| {
        if along_y {
            map.get(line, k)
        } else {
            map.get(k, line)
        }
    };
    let mut acf = vec![0.0; len / 2];
    for line in 0..lines {
        for (lag, value) in acf.iter_mut().enumerate() {
            *value += (0..len)
                .map(|k| at(line, k) * at(line, (k + lag) % len))
                .sum::<f64>();
        }
    }
    let zero = acf[0];
    acf.iter().map(|v| v / zero).collect()
}

/// First lag (linearly interpolated, metres) where `acf` falls to `threshold`.
fn first_crossing(acf: &[f64], spacing: f64, threshold: f64) -> f64 {
    for k in 1..acf.len() {
        if acf[k] <= threshold {
            let t = (acf[k - 1] - threshold) / (acf[k - 1] - acf[k]);
            return (k as f64 - 1.0 + t) * spacing;
        }
    }
    f64::INFINITY
}

fn gaussian_spec(lc_x: f64, lc_y: f64, seed: u64) -> GaussianSpec {
    GaussianSpec {
        nx: 512,
        ny: 512,
        dx: 1.0 * UM,
        sq_m: 0.1 * UM,
        lc_x_m: lc_x,
        lc_y_m: lc_y,
        seed,
    }
}

#[test]
fn gaussian_sq_is_exactly_the_requested_value() {
    let map = gaussian(&gaussian_spec(6.0 * UM, 6.0 * UM, 1)).unwrap();
    assert!((rms_about_mean(&map) / 0.1e-6 - 1.0).abs() < 1e-12);
    let measured = roughness(&map).unwrap().sq_m;
    assert!((measured / 0.1e-6 - 1.0).abs() < 1e-9, "{measured}");
    assert!(map.metadata.synthetic);
    let title = map.metadata.title.clone().unwrap();
    assert!(
        title.contains("synthetic") && title.contains("Gaussian"),
        "{title}"
    );
}

#[test]
fn gaussian_correlation_length_is_recovered() {
    let requested = 8.0 * UM;
    let map = gaussian(&gaussian_spec(requested, requested, 2)).unwrap();
    // Own periodic ACF, along both axes.
    for along_y in [false, true] {
        let acf = periodic_profile_acf(&map, along_y);
        let lc = first_crossing(&acf, UM, (-1.0f64).exp());
        assert!(
            (lc / requested - 1.0).abs() < 0.06,
            "own ACF ({along_y}): {lc}"
        );
    }
    // The roughness module (non-periodic estimator on the levelled map).
    let r = roughness(&map.levelled().unwrap()).unwrap();
    assert!(
        (r.lc_x_m / requested - 1.0).abs() < 0.08,
        "lc_x {}",
        r.lc_x_m
    );
    assert!(
        (r.lc_y_m / requested - 1.0).abs() < 0.08,
        "lc_y {}",
        r.lc_y_m
    );
    // Gaussian ACF: Sal(0.2) = sqrt(ln 5) Lc = 1.269 Lc (REFERENCE-VALUES.md).
    let t = texture(&map.levelled().unwrap(), 0.2).unwrap();
    assert!(
        (t.sal_m / (1.269 * requested) - 1.0).abs() < 0.10,
        "Sal {}",
        t.sal_m
    );
}

#[test]
fn anisotropic_gaussian_keeps_both_lengths() {
    let (lc_x, lc_y) = (12.0 * UM, 4.0 * UM);
    let map = gaussian(&gaussian_spec(lc_x, lc_y, 3)).unwrap();
    let measured_x = first_crossing(&periodic_profile_acf(&map, false), UM, (-1.0f64).exp());
    let measured_y = first_crossing(&periodic_profile_acf(&map, true), UM, (-1.0f64).exp());
    assert!((measured_x / lc_x - 1.0).abs() < 0.08, "x: {measured_x}");
    assert!((measured_y / lc_y - 1.0).abs() < 0.08, "y: {measured_y}");
    let r = roughness(&map.levelled().unwrap()).unwrap();
    assert!((r.lc_x_m / lc_x - 1.0).abs() < 0.10, "{}", r.lc_x_m);
    assert!((r.lc_y_m / lc_y - 1.0).abs() < 0.10, "{}", r.lc_y_m);
    // Str = shortest / longest 0.2-decay = Lc_y / Lc_x for an elliptical Gaussian ACF.
    assert!(
        (r.str_ratio - lc_y / lc_x).abs() < 0.06,
        "Str {}",
        r.str_ratio
    );
}

#[test]
fn exponential_acf_has_sal_of_ln5_correlation_lengths() {
    let xi = 6.0 * UM;
    let spec = GaussianSpec {
        nx: 1024,
        ny: 1024,
        lc_x_m: xi,
        lc_y_m: xi,
        ..gaussian_spec(xi, xi, 4)
    };
    let map = exponential(&spec).unwrap();
    assert!((rms_about_mean(&map) / spec.sq_m - 1.0).abs() < 1e-12);
    let r = roughness(&map.levelled().unwrap()).unwrap();
    // exp(-r/xi): Sal(0.2) = ln(5) xi = 1.609 xi (REFERENCE-VALUES.md); 1/e length = xi.
    assert!(
        (r.sal_m / (5f64.ln() * xi) - 1.0).abs() < 0.08,
        "Sal {}",
        r.sal_m
    );
    let lc = first_crossing(&periodic_profile_acf(&map, false), UM, (-1.0f64).exp());
    assert!((lc / xi - 1.0).abs() < 0.06, "Lc {lc}");
    // The exponential ACF decays faster than the Gaussian one beyond Lc: ACF(2 xi) = e^-2.
    let acf = periodic_profile_acf(&map, false);
    assert!((acf[12] - (-2.0f64).exp()).abs() < 0.03, "{}", acf[12]);
}

/// Radially binned periodogram of a periodic map: (q, mean |FFT|²) for each integer ring.
fn radial_periodogram(map: &HeightMap) -> Vec<(f64, f64)> {
    let (nx, ny) = (map.nx(), map.ny());
    assert_eq!(nx, ny);
    let mut data: Vec<Complex<f64>> = map
        .heights()
        .iter()
        .map(|&h| Complex::new(h, 0.0))
        .collect();
    let mut planner = FftPlanner::new();
    let fft = planner.plan_fft_forward(nx);
    for row in data.chunks_exact_mut(nx) {
        fft.process(row);
    }
    let mut column = vec![Complex::new(0.0, 0.0); ny];
    for i in 0..nx {
        for j in 0..ny {
            column[j] = data[j * nx + i];
        }
        fft.process(&mut column);
        for j in 0..ny {
            data[j * nx + i] = column[j];
        }
    }
    let signed = |k: usize| {
        if k <= nx / 2 {
            k as f64
        } else {
            k as f64 - nx as f64
        }
    };
    let mut sums = vec![(0.0, 0usize); nx / 2];
    for j in 0..ny {
        for i in 0..nx {
            let ring = (signed(i).hypot(signed(j))).round() as usize;
            if ring > 0 && ring < nx / 2 {
                sums[ring].0 += data[j * nx + i].norm_sqr();
                sums[ring].1 += 1;
            }
        }
    }
    let q_step = 1.0 / (nx as f64 * map.dx());
    sums.iter()
        .enumerate()
        .filter(|(_, (_, c))| *c > 0)
        .map(|(k, (s, c))| (k as f64 * q_step, s / *c as f64))
        .collect()
}

fn loglog_slope(points: &[(f64, f64)]) -> f64 {
    let n = points.len() as f64;
    let (mut sx, mut sy, mut sxx, mut sxy) = (0.0, 0.0, 0.0, 0.0);
    for &(q, p) in points {
        let (x, y) = (q.ln(), p.ln());
        sx += x;
        sy += y;
        sxx += x * x;
        sxy += x * y;
    }
    (n * sxy - sx * sy) / (n * sxx - sx * sx)
}

#[test]
fn fractal_psd_slope_follows_the_hurst_exponent() {
    for hurst in [0.5, 0.8] {
        let spec = FractalSpec {
            nx: 512,
            ny: 512,
            dx: 1.0 * UM,
            sq_m: 0.5 * UM,
            hurst,
            rolloff_wavelength_m: 64.0 * UM,
            seed: 5,
        };
        let map = fractal(&spec).unwrap();
        assert!((rms_about_mean(&map) / spec.sq_m - 1.0).abs() < 1e-12);
        let psd = radial_periodogram(&map);
        // Power-law band: from 2 q0 (ring 16) to a quarter of the sampling frequency (ring 128).
        let q0 = 1.0 / spec.rolloff_wavelength_m;
        let band: Vec<_> = psd
            .iter()
            .copied()
            .filter(|&(q, _)| q >= 2.0 * q0 && q <= 0.25 / spec.dx)
            .collect();
        let slope = loglog_slope(&band);
        let expected = -(2.0 + 2.0 * hurst);
        assert!((slope - expected).abs() < 0.1, "H {hurst}: slope {slope}");
        // Below the roll-off the spectrum is flat.
        let plateau: Vec<_> = psd.iter().copied().filter(|&(q, _)| q < q0).collect();
        assert!(loglog_slope(&plateau).abs() < 0.6);
        // A rougher exponent (smaller H) has relatively more short-wavelength power: larger Sdq.
        let _ = map;
    }
    let smooth = fractal(&FractalSpec {
        nx: 256,
        ny: 256,
        dx: UM,
        sq_m: UM,
        hurst: 1.0,
        rolloff_wavelength_m: 64.0 * UM,
        seed: 9,
    })
    .unwrap();
    let rough = fractal(&FractalSpec {
        hurst: 0.3,
        ..FractalSpec {
            nx: 256,
            ny: 256,
            dx: UM,
            sq_m: UM,
            hurst: 1.0,
            rolloff_wavelength_m: 64.0 * UM,
            seed: 9,
        }
    })
    .unwrap();
    assert!(roughness(&rough).unwrap().sdq > 2.0 * roughness(&smooth).unwrap().sdq);
}

fn bits(map: &HeightMap) -> Vec<u64> {
    map.heights().iter().map(|h| h.to_bits()).collect()
}

#[test]
fn same_seed_same_map_different_seed_different_map() {
    let g = |seed| {
        gaussian(&GaussianSpec {
            nx: 64,
            ny: 48,
            ..gaussian_spec(4.0 * UM, 3.0 * UM, seed)
        })
        .unwrap()
    };
    let e = |seed| {
        exponential(&GaussianSpec {
            nx: 64,
            ny: 48,
            ..gaussian_spec(4.0 * UM, 4.0 * UM, seed)
        })
        .unwrap()
    };
    let f = |seed| {
        fractal(&FractalSpec {
            nx: 64,
            ny: 48,
            dx: UM,
            sq_m: UM,
            hurst: 0.7,
            rolloff_wavelength_m: 20.0 * UM,
            seed,
        })
        .unwrap()
    };
    let x100 = MAGNIFICATIONS[4].with_points_across(64);
    let p = |seed| paper(PaperGrade::Coated, &x100, 64, 51, seed).unwrap();
    let generators: [&dyn Fn(u64) -> HeightMap; 4] = [&g, &e, &f, &p];
    for generate in generators {
        let a = generate(42);
        assert_eq!(bits(&a), bits(&generate(42)));
        assert_ne!(bits(&a), bits(&generate(43)));
        assert!(a.metadata.synthetic);
        assert!(a
            .metadata
            .title
            .as_deref()
            .unwrap_or("")
            .contains("synthetic"));
    }
}

#[test]
fn sine_plane_and_flat_closed_forms() {
    let (amplitude, wavelength) = (0.3 * UM, 32.0 * UM);
    let along_x = sine(128, 20, UM, amplitude, wavelength, 0.0).unwrap();
    for (i, j) in [(0, 0), (17, 3), (127, 19)] {
        let x = along_x.x_of(i);
        let expected = amplitude * (std::f64::consts::TAU * x / wavelength).sin();
        assert!((along_x.get(i, j) - expected).abs() < 1e-18);
    }
    // Four whole periods: Sq = A / sqrt(2).
    let sq = roughness(&along_x).unwrap().sq_m;
    assert!((sq / (amplitude / 2f64.sqrt()) - 1.0).abs() < 1e-9, "{sq}");
    // Rotated by 90 degrees: constant along rows, varies along y.
    let along_y = sine(
        20,
        128,
        UM,
        amplitude,
        wavelength,
        std::f64::consts::FRAC_PI_2,
    )
    .unwrap();
    assert!((along_y.get(0, 40) - along_y.get(19, 40)).abs() < 1e-15);
    assert!((along_y.get(3, 40) - along_y.get(3, 41)).abs() > 1e-9);
    // A plane levels to zero and its slope is what was asked.
    let tilted = plane(30, 20, UM, 0.05, -0.02).unwrap();
    let fitted = tilted.fit_plane().unwrap();
    assert!((fitted.slope_x - 0.05).abs() < 1e-12 && (fitted.slope_y + 0.02).abs() < 1e-12);
    assert!(flat(8, 8, UM).unwrap().heights().iter().all(|&h| h == 0.0));
    for map in [along_x, tilted, flat(4, 4, UM).unwrap()] {
        assert!(map.metadata.synthetic);
        assert!(map.metadata.title.unwrap().contains("synthetic"));
    }
}

#[test]
fn invalid_parameters_are_errors_not_panics() {
    assert!(gaussian(&GaussianSpec {
        lc_y_m: f64::NAN,
        ..gaussian_spec(UM, UM, 0)
    })
    .is_err());
    assert!(exponential(&GaussianSpec {
        lc_x_m: -1.0,
        ..gaussian_spec(UM, UM, 0)
    })
    .is_err());
    assert!(gaussian(&GaussianSpec {
        nx: usize::MAX,
        ny: 2,
        ..gaussian_spec(UM, UM, 0)
    })
    .is_err());
    assert!(sine(8, 8, UM, UM, -1.0, 0.0).is_err());
    assert!(plane(8, 8, UM, f64::INFINITY, 0.0).is_err());
    let bad = gonio::surface::synthesis::Magnification {
        spacing_m: 0.0,
        ..MAGNIFICATIONS[0]
    };
    assert!(paper(PaperGrade::QMinus, &bad, 16, 16, 0).is_err());
    // A 1 x 1 Gaussian map has no variance to scale.
    assert!(gaussian(&GaussianSpec {
        nx: 1,
        ny: 1,
        ..gaussian_spec(UM, UM, 0)
    })
    .is_err());
}
