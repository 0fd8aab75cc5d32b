//! `gonio model FILE --theta ...`: analytic predictions beside the tracer, and which to trust.

use super::input::{print_json, InputOptions, LevelArg};
use crate::optics::{
    beckmann_davies_specular, facet_indicatrix, fresnel_unpolarised, single_scattering_albedo,
    smith_g1, validity_report, ComplexIndex, Material, ValidityReport,
};
use crate::roughness::roughness;
use crate::trace::MAX_APERTURE_DEG;
use serde::Serialize;
use std::path::PathBuf;

#[derive(Debug, clap::Args)]
pub struct ModelArgs {
    /// Height map file.
    pub file: PathBuf,
    /// Lamp polar angle, degrees.
    #[arg(long, default_value_t = 75.0)]
    pub theta: f64,
    /// Wavelength, nm (the paper's goniometer: 550).
    #[arg(long, default_value_t = 550.0)]
    pub wavelength_nm: f64,
    /// Refractive index n.
    #[arg(long, default_value_t = 1.5)]
    pub n: f64,
    /// Half-angle of the receptor cone, degrees.
    #[arg(long, default_value_t = 2.0)]
    pub aperture_deg: f64,
    /// Levelling.
    #[arg(long, value_enum, default_value_t = LevelArg::Plane)]
    pub level: LevelArg,
    /// JSON on stdout instead of a table.
    #[arg(long)]
    pub json: bool,
    #[command(flatten)]
    pub input: InputOptions,
}

#[derive(Debug, Serialize)]
struct ModelReport {
    file: String,
    theta_deg: f64,
    wavelength_m: f64,
    sq_m: f64,
    lc_m: f64,
    sdq: f64,
    /// Eq. (1): smooth-surface reflectance.
    fresnel: f64,
    /// Eq. (3): coherent specular reflectance (wave optics; not comparable with the tracer).
    beckmann_davies: f64,
    /// Smith masking G1 at the lamp angle.
    smith_g1: f64,
    /// Facet model: fraction leaving after one bounce (R = 1).
    single_scattering_albedo: f64,
    /// Facet-model indicatrix (single bounce, Fresnel), [t_deg, I].
    facet_indicatrix: Vec<[f64; 2]>,
    /// Facet-model angular gloss I(theta).
    facet_gloss: f64,
    validity: ValidityReport,
}

pub fn run(args: &ModelArgs) -> anyhow::Result<()> {
    let map = args
        .input
        .load(&args.file)?
        .into_levelled(args.level.into())?;
    let r = roughness(&map)?;
    let theta = args.theta.to_radians();
    anyhow::ensure!(
        (0.0..90.0).contains(&args.theta),
        "--theta must be in [0, 90) deg"
    );
    anyhow::ensure!(
        (1.0..=1e6).contains(&args.wavelength_nm),
        "--wavelength-nm must be between 1 and 1000000 (1 nm to 1 mm), got {:?}",
        args.wavelength_nm
    );
    anyhow::ensure!(
        args.aperture_deg > 0.0 && args.aperture_deg <= MAX_APERTURE_DEG,
        "--aperture-deg must be in (0, {MAX_APERTURE_DEG}] deg (as for gonio trace), got {:?}",
        args.aperture_deg
    );
    let wavelength = args.wavelength_nm * 1e-9;
    let material = Material::from_index(ComplexIndex::new(args.n, 0.0))?;
    let views: Vec<f64> = (-89..=89).map(f64::from).collect();
    let aperture = args.aperture_deg.to_radians();
    let facet = facet_indicatrix(theta, r.sdq, &material, aperture, &views);
    let facet_gloss = facet_indicatrix(theta, r.sdq, &material, aperture, &[args.theta])
        .first()
        .copied()
        .unwrap_or(0.0);
    let lc = r.lc_min_m.min(r.lc_x_m.min(r.lc_y_m));
    let report = ModelReport {
        file: args.file.display().to_string(),
        theta_deg: args.theta,
        wavelength_m: wavelength,
        sq_m: r.sq_m,
        lc_m: lc,
        sdq: r.sdq,
        fresnel: fresnel_unpolarised(theta.cos(), args.n),
        beckmann_davies: beckmann_davies_specular(theta, r.sq_m, wavelength, args.n),
        smith_g1: smith_g1(theta, r.sdq),
        single_scattering_albedo: single_scattering_albedo(theta, r.sdq),
        facet_indicatrix: views.iter().zip(&facet).map(|(&t, &v)| [t, v]).collect(),
        facet_gloss,
        validity: validity_report(r.sq_m, lc, r.sdq, wavelength, theta),
    };
    if args.json {
        return print_json(&report);
    }
    println!(
        "{} at {} deg, {} nm",
        report.file, report.theta_deg, args.wavelength_nm
    );
    println!(
        "  Sq {}  Lc {}  Sdq {:.4}",
        crate::surface::format_length(report.sq_m),
        crate::surface::format_length(report.lc_m),
        report.sdq
    );
    println!("  Fresnel (Eq. 1)                 {:.5}", report.fresnel);
    println!(
        "  Beckmann-Davies (Eq. 3)         {:.5}  (coherent, wave optics)",
        report.beckmann_davies
    );
    println!(
        "  facet model gloss I(theta)      {:.5}",
        report.facet_gloss
    );
    println!("  Smith G1 at theta               {:.4}", report.smith_g1);
    println!(
        "  single-scattering albedo (R=1)  {:.4}",
        report.single_scattering_albedo
    );
    let v = &report.validity;
    println!(
        "  validity: sigma/lambda {:.2}, tau/lambda {:.2}, Rayleigh exponent {:.3}",
        v.sigma_over_lambda, v.tau_over_lambda, v.rayleigh_exponent
    );
    for (name, verdict) in [
        ("ray tracer (geometric optics)", &v.geometric_optics_tracer),
        ("Beckmann-Davies Eq. 3", &v.beckmann_davies),
        ("facet model, single bounce", &v.facet_single_bounce),
    ] {
        println!("    {name:<32} {:?}: {}", verdict.level, verdict.reason);
    }
    for p in &v.input_problems {
        println!("    problem: {p}");
    }
    Ok(())
}
