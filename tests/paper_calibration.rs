//! Scratch calibration of the paper model (temporary).
use gonio::surface::synthesis::{paper, PaperGrade, MAGNIFICATIONS};

fn sq(map: &gonio::surface::HeightMap) -> f64 {
    let l = map.levelled().unwrap();
    let h = l.heights();
    (h.iter().map(|v| v * v).sum::<f64>() / h.len() as f64).sqrt()
}

fn env<T: std::str::FromStr>(name: &str, default: T) -> T {
    std::env::var(name)
        .ok()
        .and_then(|s| s.parse().ok())
        .unwrap_or(default)
}

#[test]
#[ignore]
fn calibration_table() {
    let nx: usize = env("CAL_NX", 256);
    let ny = nx * 4 / 5;
    let seeds: u64 = env("CAL_SEEDS", 4);
    let grades: Vec<PaperGrade> = match std::env::var("CAL_GRADES") {
        Ok(s) => s.split(',').map(|g| g.parse().unwrap()).collect(),
        Err(_) => PaperGrade::ALL.to_vec(),
    };
    for grade in grades {
        let mut line = format!("{:5}", grade.name());
        for m in MAGNIFICATIONS.iter() {
            let mm = m.with_points_across(nx);
            let expected = grade.model().expected_sq(nx, ny, mm.spacing_m).unwrap();
            let full = grade.model().expected_sq(1280, 1024, m.spacing_m).unwrap();
            if seeds == 0 {
                line += &format!(
                    " | {}: exp {:6.0} full {:6.0}",
                    m.label,
                    expected * 1e9,
                    full * 1e9
                );
                continue;
            }
            let values: Vec<f64> = (0..seeds)
                .map(|s| sq(&paper(grade, &mm, nx, ny, s).unwrap()))
                .collect();
            let ms = (values.iter().map(|v| v * v).sum::<f64>() / values.len() as f64).sqrt();
            let mean = values.iter().sum::<f64>() / values.len() as f64;
            let sd = (values.iter().map(|v| (v - mean).powi(2)).sum::<f64>() / values.len() as f64)
                .sqrt();
            line += &format!(
                " | {}: {:6.0} rms {:6.0} ±{:4.0} exp {:6.0} full {:6.0}",
                m.label,
                mean * 1e9,
                ms * 1e9,
                sd * 1e9,
                expected * 1e9,
                full * 1e9
            );
        }
        println!("{line}");
    }
}

#[test]
#[ignore]
fn components() {
    use gonio::surface::synthesis::*;
    let nx: usize = env("CAL_NX", 256);
    let ny = nx * 4 / 5;
    let seeds: u64 = env("CAL_SEEDS", 8);
    let grade: PaperGrade = std::env::var("CAL_GRADE")
        .ok()
        .and_then(|g| g.parse().ok())
        .unwrap_or(PaperGrade::QMinus);
    let base = grade.model();
    let zero_vk = VonKarman {
        sigma_m: 0.0,
        ..base.formation
    };
    let zero_f = FibreNetwork {
        coverage: 0.0,
        ..base.fibres
    };
    let zero_g = GaussianRoughness {
        sigma_m: 0.0,
        ..base.fines
    };
    let models = [
        (
            "formation",
            PaperModel {
                fibres: zero_f,
                fines: zero_g,
                ..base
            },
        ),
        (
            "fibres",
            PaperModel {
                formation: zero_vk,
                fines: zero_g,
                ..base
            },
        ),
        (
            "fines",
            PaperModel {
                formation: zero_vk,
                fibres: zero_f,
                ..base
            },
        ),
        (
            "coatonly",
            PaperModel {
                formation: zero_vk,
                fibres: zero_f,
                fines: zero_g,
                ..base
            },
        ),
    ];
    for (name, model) in models {
        let mut line = format!("{name:10}");
        for m in MAGNIFICATIONS.iter() {
            let mm = m.with_points_across(nx);
            let expected = model.expected_sq(nx, ny, mm.spacing_m).unwrap();
            let values: Vec<f64> = (0..seeds)
                .map(|s| sq(&model.generate(nx, ny, mm.spacing_m, s).unwrap()))
                .collect();
            let ms = (values.iter().map(|v| v * v).sum::<f64>() / values.len() as f64).sqrt();
            let raw: Vec<f64> = (0..seeds)
                .map(|s| {
                    let m = model.generate(nx, ny, mm.spacing_m, s).unwrap();
                    let h = m.heights();
                    (h.iter().map(|v| v * v).sum::<f64>() / h.len() as f64).sqrt()
                })
                .collect();
            let raw_ms = (raw.iter().map(|v| v * v).sum::<f64>() / raw.len() as f64).sqrt();
            line += &format!(
                " | {}: rms {:6.0} raw {:6.0} exp {:6.0}",
                m.label,
                ms * 1e9,
                raw_ms * 1e9,
                expected * 1e9
            );
        }
        println!("{line}");
    }
}

#[test]
#[ignore]
fn design_jet_plus() {
    use gonio::surface::synthesis::*;
    let nx = 256;
    let ny = 204;
    let base = PaperGrade::JetPlus.model();
    for sigma in [2.0e-6, 3.0e-6, 4.0e-6] {
        for lc in [300e-6, 400e-6, 600e-6] {
            for order in [2.0, 3.0] {
                for hurst in [0.75, 0.9] {
                    let coating = Coating {
                        levelling_wavelength_m: lc,
                        order,
                        ..base.coating.unwrap()
                    };
                    let model = PaperModel {
                        formation: VonKarman {
                            sigma_m: sigma,
                            hurst,
                            ..base.formation
                        },
                        coating: Some(coating),
                        ..base
                    };
                    let v: Vec<String> = MAGNIFICATIONS
                        .iter()
                        .map(|m| {
                            format!(
                                "{:5.0}",
                                model
                                    .expected_sq(nx, ny, m.with_points_across(nx).spacing_m)
                                    .unwrap()
                                    * 1e9
                            )
                        })
                        .collect();
                    println!(
                        "sigma {:.1} lc {:4.0} n {order} H {hurst}: {}",
                        sigma * 1e6,
                        lc * 1e6,
                        v.join(" ")
                    );
                }
            }
        }
    }
}

#[test]
#[ignore]
fn timing_full() {
    for m in MAGNIFICATIONS.iter() {
        let t = std::time::Instant::now();
        let map = paper(PaperGrade::QMinus, m, 1280, 1024, 1).unwrap();
        let t1 = t.elapsed().as_secs_f64();
        let t = std::time::Instant::now();
        let e = PaperGrade::QMinus
            .model()
            .expected_sq(1280, 1024, m.spacing_m)
            .unwrap();
        println!(
            "{} gen {:.2}s expected {:.2}s sq {:.0} nm exp {:.0}",
            m.label,
            t1,
            t.elapsed().as_secs_f64(),
            sq(&map) * 1e9,
            e * 1e9
        );
    }
}

#[test]
#[ignore]
fn timing_small() {
    use gonio::surface::synthesis::*;
    for grade in [PaperGrade::JetPlus, PaperGrade::QMinus] {
        for m in MAGNIFICATIONS.iter() {
            let mm = m.with_points_across(256);
            let t = std::time::Instant::now();
            let _ = paper(grade, &mm, 256, 204, 1).unwrap();
            let full = t.elapsed().as_secs_f64();
            let mut model = grade.model();
            model.fibres.coverage = 0.0;
            let t = std::time::Instant::now();
            let _ = model.generate(256, 204, mm.spacing_m, 1).unwrap();
            println!(
                "{grade} {} full {:.3}s no-fibres {:.3}s",
                m.label,
                full,
                t.elapsed().as_secs_f64()
            );
        }
    }
}
