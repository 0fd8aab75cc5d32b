//! `gonio synth KIND ... -o OUT.x3p`: synthetic surfaces.

use crate::surface::synthesis::{self, FractalSpec, GaussianSpec, PaperGrade, MAGNIFICATIONS};
use crate::surface::HeightMap;
use anyhow::Context;
use std::path::PathBuf;

#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
pub enum SynthKind {
    Flat,
    Plane,
    Sine,
    Gaussian,
    Exponential,
    Fractal,
    Paper,
}

#[derive(Debug, clap::Args)]
pub struct SynthArgs {
    /// What to generate.
    #[arg(value_enum)]
    pub kind: SynthKind,
    /// Output X3P file.
    #[arg(short, long)]
    pub output: PathBuf,
    /// Points along x [default: 512; paper: 1280, the paper's grid].
    #[arg(long)]
    pub nx: Option<usize>,
    /// Points along y [default: 512; paper: 1024, the paper's grid].
    #[arg(long)]
    pub ny: Option<usize>,
    /// Spacing, µm (paper: the magnification's spacing unless given).
    #[arg(long)]
    pub dx_um: Option<f64>,
    /// Root-mean-square height Sq, µm (gaussian, exponential, fractal).
    #[arg(long, default_value_t = 0.1)]
    pub sq_um: f64,
    /// Correlation length (1/e), µm (gaussian: along x; exponential: isotropic).
    #[arg(long, default_value_t = 2.0)]
    pub lc_um: f64,
    /// Correlation length along y, µm (gaussian; default: = lc).
    #[arg(long)]
    pub lc_y_um: Option<f64>,
    /// Seed of the random generator.
    #[arg(long, default_value_t = 1)]
    pub seed: u64,
    /// Sine amplitude, µm.
    #[arg(long, default_value_t = 0.5)]
    pub amplitude_um: f64,
    /// Sine wavelength, µm.
    #[arg(long, default_value_t = 20.0)]
    pub wavelength_um: f64,
    /// Sine direction from +x, degrees.
    #[arg(long, default_value_t = 0.0)]
    pub direction_deg: f64,
    /// Plane slope dz/dx.
    #[arg(long, default_value_t = 0.01)]
    pub slope_x: f64,
    /// Plane slope dz/dy.
    #[arg(long, default_value_t = 0.0)]
    pub slope_y: f64,
    /// Hurst exponent (fractal), in (0, 1].
    #[arg(long, default_value_t = 0.8)]
    pub hurst: f64,
    /// Roll-off wavelength (fractal), µm.
    #[arg(long, default_value_t = 50.0)]
    pub rolloff_um: f64,
    /// Paper grade: Q-, Q+, C, JET-, JET+.
    #[arg(long, default_value = "JET+")]
    pub grade: String,
    /// Magnification (paper): x5, x10, x20, x50, x100.
    #[arg(long, default_value = "x50")]
    pub magnification: String,
}

/// Builds the requested map.
pub fn generate(args: &SynthArgs) -> anyhow::Result<HeightMap> {
    let um = 1e-6;
    // The paper's grade at an objective is the paper's whole image unless a size is given.
    let (default_nx, default_ny) = match args.kind {
        SynthKind::Paper => (crate::study::PAPER_NX, crate::study::PAPER_NY),
        _ => (512, 512),
    };
    let (nx, ny) = (args.nx.unwrap_or(default_nx), args.ny.unwrap_or(default_ny));
    let dx = args.dx_um.unwrap_or(0.25) * um;
    let gaussian_spec = || GaussianSpec {
        nx,
        ny,
        dx,
        sq_m: args.sq_um * um,
        lc_x_m: args.lc_um * um,
        lc_y_m: args.lc_y_um.unwrap_or(args.lc_um) * um,
        seed: args.seed,
    };
    let map = match args.kind {
        SynthKind::Flat => synthesis::flat(nx, ny, dx)?,
        SynthKind::Plane => synthesis::plane(nx, ny, dx, args.slope_x, args.slope_y)?,
        SynthKind::Sine => synthesis::sine(
            nx,
            ny,
            dx,
            args.amplitude_um * um,
            args.wavelength_um * um,
            args.direction_deg.to_radians(),
        )?,
        SynthKind::Gaussian => synthesis::gaussian(&gaussian_spec())?,
        SynthKind::Exponential => synthesis::exponential(&gaussian_spec())?,
        SynthKind::Fractal => synthesis::fractal(&FractalSpec {
            nx,
            ny,
            dx,
            sq_m: args.sq_um * um,
            hurst: args.hurst,
            rolloff_wavelength_m: args.rolloff_um * um,
            seed: args.seed,
        })?,
        SynthKind::Paper => {
            let grade: PaperGrade = args
                .grade
                .parse()
                .map_err(|e| anyhow::anyhow!("{e:?}"))
                .context("--grade must be one of Q-, Q+, C, JET-, JET+")?;
            let magnification = MAGNIFICATIONS
                .iter()
                .find(|m| m.label.eq_ignore_ascii_case(&args.magnification))
                .with_context(|| {
                    format!(
                        "--magnification {:?} must be one of x5, x10, x20, x50, x100",
                        args.magnification
                    )
                })?;
            let mut magnification = *magnification;
            if let Some(d) = args.dx_um {
                magnification.spacing_m = d * um;
            }
            synthesis::paper(grade, &magnification, nx, ny, args.seed)?
        }
    };
    Ok(map)
}

pub fn run(args: &SynthArgs) -> anyhow::Result<()> {
    let map = generate(args)?;
    crate::formats::write_x3p(&map, &args.output)?;
    println!(
        "wrote {}: {} ({} x {} points)",
        args.output.display(),
        map.metadata.title.as_deref().unwrap_or("synthetic surface"),
        map.nx(),
        map.ny()
    );
    Ok(())
}
