//! BRDF tables as files: gonio's CSV (one row per incidence and exit bin, angles in degrees) and
//! the ASTM E1392-96 style ASCII layout that BRDF tools read (Cornell's measured-BRDF files,
//! libbsdf): keyword header lines, `NUM_POINTS`, `VARS`, then comma-separated rows theta_i, phi_i,
//! theta_s, phi_s, BRDF with the angles in radians and the azimuths in (-pi, pi].

use crate::trace::BrdfIncidence;
use serde::Serialize;
use std::fmt::Write as _;

/// Which layout [`brdf_bytes`] writes.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize)]
#[serde(rename_all = "lowercase")]
pub enum BrdfFormat {
    /// gonio's CSV: `theta_i_deg, phi_i_deg, theta_o_deg, phi_o_deg, brdf_per_sr,
    /// solid_angle_sr, standard_error`.
    #[default]
    Csv,
    /// ASTM E1392-96 style: `theta_i,phi_i,theta_s,phi_s,BRDF`, radians.
    Astm,
}

/// The columns of the CSV, in order.
pub const BRDF_CSV_COLUMNS: [&str; 7] = [
    "theta_i_deg",
    "phi_i_deg",
    "theta_o_deg",
    "phi_o_deg",
    "brdf_per_sr",
    "solid_angle_sr",
    "standard_error",
];

#[derive(Serialize)]
struct Row {
    theta_i_deg: f64,
    phi_i_deg: f64,
    theta_o_deg: f64,
    phi_o_deg: f64,
    brdf_per_sr: f64,
    solid_angle_sr: f64,
    /// Empty when the table comes from a single trace.
    standard_error: Option<f64>,
}

/// The CSV of `incidences`: a header row, then one row per incidence and bin.
pub fn brdf_csv(incidences: &[BrdfIncidence]) -> Result<Vec<u8>, csv::Error> {
    let mut writer = csv::Writer::from_writer(Vec::new());
    for incidence in incidences {
        for s in &incidence.samples {
            writer.serialize(Row {
                theta_i_deg: incidence.theta_i_deg,
                phi_i_deg: incidence.phi_i_deg,
                theta_o_deg: s.theta_o_deg,
                phi_o_deg: s.phi_o_deg,
                brdf_per_sr: s.brdf_per_sr,
                solid_angle_sr: s.solid_angle_sr,
                standard_error: s.standard_error,
            })?;
        }
    }
    if incidences.iter().all(|i| i.samples.is_empty()) {
        writer.write_record(BRDF_CSV_COLUMNS)?;
    }
    writer
        .into_inner()
        .map_err(|e| csv::Error::from(e.into_error()))
}

/// An angle in radians with the azimuth folded into (-pi, pi].
fn folded_azimuth(degrees: f64) -> f64 {
    let mut a = degrees.rem_euclid(360.0);
    if a > 180.0 {
        a -= 360.0;
    }
    a.to_radians()
}

/// The ASTM E1392-96 style file of `incidences`, naming the sample `sample_name` (one line; line
/// breaks in it become spaces).
pub fn brdf_astm(incidences: &[BrdfIncidence], sample_name: &str) -> String {
    let points: usize = incidences.iter().map(|i| i.samples.len()).sum();
    let mut out = String::new();
    let name: String = sample_name
        .chars()
        .map(|c| if c.is_control() { ' ' } else { c })
        .collect();
    let _ = writeln!(
        out,
        "SOURCE gonio {} (ray-traced)",
        env!("CARGO_PKG_VERSION")
    );
    let _ = writeln!(out, "SAMPLE_NAME {name}");
    let _ = writeln!(out, "FORMAT_VERSION ASTM E1392-96");
    let _ = writeln!(out, "NUM_POINTS {points}");
    let _ = writeln!(out, "VARS theta_i,phi_i,theta_s,phi_s,BRDF");
    for incidence in incidences {
        let theta_i = incidence.theta_i_deg.to_radians();
        let phi_i = folded_azimuth(incidence.phi_i_deg);
        for s in &incidence.samples {
            let _ = writeln!(
                out,
                "{theta_i:.6},{phi_i:.6},{:.6},{:.6},{:.6e}",
                s.theta_o_deg.to_radians(),
                folded_azimuth(s.phi_o_deg),
                s.brdf_per_sr
            );
        }
    }
    out
}

/// The file of `incidences` in `format` (the ASTM layout names the sample `sample_name`).
pub fn brdf_bytes(
    incidences: &[BrdfIncidence],
    format: BrdfFormat,
    sample_name: &str,
) -> Result<Vec<u8>, csv::Error> {
    match format {
        BrdfFormat::Csv => brdf_csv(incidences),
        BrdfFormat::Astm => Ok(brdf_astm(incidences, sample_name).into_bytes()),
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::trace::{HemisphereBins, HemisphereMap};

    fn incidence() -> BrdfIncidence {
        let bins = HemisphereBins {
            polar_bins: 2,
            azimuth_bins: 3,
        };
        let map = HemisphereMap {
            bins,
            energy: vec![0.1, 0.0, 0.2, 0.0, 0.05, 0.0],
        };
        BrdfIncidence::from_map(&map, 20.0, 350.0)
    }

    #[test]
    fn the_csv_has_the_columns_and_one_row_per_bin() {
        let brdf = incidence();
        let bytes = brdf_csv(std::slice::from_ref(&brdf)).unwrap();
        let mut reader = csv::Reader::from_reader(bytes.as_slice());
        let header: Vec<String> = reader.headers().unwrap().iter().map(String::from).collect();
        assert_eq!(header, BRDF_CSV_COLUMNS);
        let rows: Vec<csv::StringRecord> = reader.records().map(Result::unwrap).collect();
        assert_eq!(rows.len(), 6);
        for (row, s) in rows.iter().zip(&brdf.samples) {
            assert_eq!(row[0].parse::<f64>().unwrap(), 20.0);
            assert_eq!(row[2].parse::<f64>().unwrap(), s.theta_o_deg);
            assert_eq!(row[4].parse::<f64>().unwrap(), s.brdf_per_sr);
            assert_eq!(&row[6], "", "one trace: no standard error");
        }
        // An empty table still has its header.
        let empty = String::from_utf8(brdf_csv(&[]).unwrap()).unwrap();
        assert_eq!(empty.trim(), BRDF_CSV_COLUMNS.join(","));
    }

    #[test]
    fn the_astm_layout_counts_its_points_and_writes_radians() {
        let brdf = incidence();
        let text = brdf_astm(&[brdf.clone(), brdf.clone()], "a\nb");
        let lines: Vec<&str> = text.lines().collect();
        assert_eq!(lines[1], "SAMPLE_NAME a b");
        assert!(lines.contains(&"NUM_POINTS 12"));
        assert!(lines.contains(&"VARS theta_i,phi_i,theta_s,phi_s,BRDF"));
        let data: Vec<Vec<f64>> = lines
            .iter()
            .skip_while(|l| !l.starts_with("VARS"))
            .skip(1)
            .map(|l| l.split(',').map(|v| v.parse().unwrap()).collect())
            .collect();
        assert_eq!(data.len(), 12);
        for (row, s) in data.iter().zip(&brdf.samples) {
            assert!((row[0] - 20f64.to_radians()).abs() < 1e-6);
            // Lamp azimuth 350 deg is -10 deg in (-180, 180].
            assert!((row[1] - (-10f64).to_radians()).abs() < 1e-6);
            assert!((row[2] - s.theta_o_deg.to_radians()).abs() < 1e-6);
            let phi = if s.phi_o_deg > 180.0 {
                s.phi_o_deg - 360.0
            } else {
                s.phi_o_deg
            };
            assert!((row[3] - phi.to_radians()).abs() < 1e-6);
            assert!((row[4] - s.brdf_per_sr).abs() <= 1e-6 * s.brdf_per_sr);
        }
    }
}
