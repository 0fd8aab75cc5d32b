//! Options shared by every command that reads a height map.

use crate::formats::{self, ReadOptions};
use crate::surface::{HeightMap, Levelling};
use anyhow::Context;
use std::path::Path;

#[derive(Debug, Clone, Default, clap::Args)]
pub struct InputOptions {
    /// Lateral spacing in µm for files that store none (ASCII matrix, images): DX or DX,DY.
    #[arg(long, value_name = "DX[,DY]")]
    pub spacing_um: Option<String>,
    /// Metres per height unit for files that store no height scale (ASCII matrix, images).
    #[arg(long, value_name = "METRES")]
    pub z_scale: Option<f64>,
    /// Channel of a multi-channel file (AFM images): its index from 0 or its name, as
    /// `gonio stats FILE --list-channels` shows them. Default: the first topography channel.
    #[arg(long, value_name = "N|NAME")]
    pub channel: Option<String>,
}

impl InputOptions {
    /// Reader options from the command line.
    pub fn read_options(&self) -> anyhow::Result<ReadOptions> {
        let spacing = match &self.spacing_um {
            None => None,
            Some(text) => {
                let parts: Vec<f64> = text
                    .split(',')
                    .map(|p| p.trim().parse::<f64>())
                    .collect::<Result<_, _>>()
                    .with_context(|| format!("--spacing-um {text:?} is not DX or DX,DY"))?;
                match parts.as_slice() {
                    [d] => Some((d * 1e-6, d * 1e-6)),
                    [dx, dy] => Some((dx * 1e-6, dy * 1e-6)),
                    _ => anyhow::bail!("--spacing-um takes one or two numbers"),
                }
            }
        };
        Ok(ReadOptions {
            spacing,
            z_scale: self.z_scale,
            channel: match &self.channel {
                Some(text) => text.parse().unwrap_or_default(),
                None => formats::ChannelChoice::Default,
            },
            ..ReadOptions::default()
        })
    }

    /// Loads a map with these options.
    pub fn load(&self, path: &Path) -> anyhow::Result<HeightMap> {
        let options = self.read_options()?;
        formats::load(path, &options).with_context(|| format!("cannot read {}", path.display()))
    }
}

/// Levelling as a command-line value.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, clap::ValueEnum)]
pub enum LevelArg {
    #[default]
    Plane,
    None,
}

impl From<LevelArg> for Levelling {
    fn from(value: LevelArg) -> Self {
        match value {
            LevelArg::Plane => Levelling::Plane,
            LevelArg::None => Levelling::None,
        }
    }
}

/// Prints a value as pretty JSON on stdout.
pub fn print_json(value: &impl serde::Serialize) -> anyhow::Result<()> {
    println!("{}", serde_json::to_string_pretty(value)?);
    Ok(())
}

/// Runs `work` on a pool of `threads` worker threads (`--threads`, 1 to 1024), or on the default
/// pool (all cores) when none is asked for.
pub fn with_threads<T: Send>(
    threads: Option<usize>,
    work: impl FnOnce() -> anyhow::Result<T> + Send,
) -> anyhow::Result<T> {
    match threads {
        Some(threads) => {
            anyhow::ensure!(
                (1..=1024).contains(&threads),
                "--threads must be between 1 and 1024"
            );
            rayon::ThreadPoolBuilder::new()
                .num_threads(threads)
                .build()?
                .install(work)
        }
        None => work(),
    }
}
