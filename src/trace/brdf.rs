//! The BRDF of a traced hemisphere: the energy fractions of [`HemisphereMap`]'s equal-solid-angle
//! bins turned into `f = e / (dOmega <cos theta_o>)` in sr^-1 (docs/physics.md, "BRDF"), for one
//! trace or as the mean of independent traces with the standard error of that mean.
//!
//! The bins are bands uniform in u = 1 - cos(theta_o): cos theta_o is linear in u, so its average
//! over a bin's solid angle is exactly its value at the band's central u, the bin's reported
//! direction. f cos theta_o dOmega summed over the bins is then the bins' total energy, the
//! trace's reflectance, and a Lambertian emitter of albedo a gives f = a / pi in every bin.

use super::error::TraceError;
use super::receptor::{HemisphereBins, HemisphereMap};

/// The BRDF in one exit bin.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize)]
pub struct BrdfSample {
    /// Polar angle of the bin's direction from the normal, degrees (the band's central
    /// cos theta_o, which is also the band's mean cosine).
    pub theta_o_deg: f64,
    /// Azimuth of the bin's centre from +x towards +y in the map's axes, degrees in [0, 360),
    /// measured like the lamp's phi (the forward, specular side of a lamp at phi is phi + 180).
    pub phi_o_deg: f64,
    /// f = reflected power per solid angle and projected area over incident irradiance, sr^-1.
    pub brdf_per_sr: f64,
    /// Solid angle of the bin, sr.
    pub solid_angle_sr: f64,
    /// Standard error of `brdf_per_sr` from the spread of independent traces; None from a single
    /// trace (no honest error exists then).
    pub standard_error: Option<f64>,
}

/// The traced BRDF for one lamp direction.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct BrdfIncidence {
    /// Lamp polar angle from the normal, degrees.
    pub theta_i_deg: f64,
    /// Lamp azimuth from +x towards +y, degrees.
    pub phi_i_deg: f64,
    /// The mean reflectance of the traces (TraceResult::reflectance; for a table built from maps
    /// alone, the energy of their bins). Sum of f cos theta_o dOmega equals it to rounding.
    pub reflectance: f64,
    /// Independent traces averaged (1: a single trace, no standard error).
    pub traces: usize,
    /// The hemisphere's binning.
    pub bins: HemisphereBins,
    /// One sample per bin, row-major (polar band from the zenith, azimuth sector from +x).
    pub samples: Vec<BrdfSample>,
}

impl HemisphereMap {
    /// Mean of cos(theta_o) over bin `index`'s solid angle (the band's central 1 - u: cos is linear
    /// in u and u is uniform over the band).
    pub fn bin_mean_cos(&self, index: usize) -> f64 {
        let band = index / self.bins.azimuth_bins;
        1.0 - (band as f64 + 0.5) / self.bins.polar_bins as f64
    }

    /// f per bin, sr^-1: the bin's energy fraction over its solid angle and mean cosine.
    pub fn brdf(&self) -> Vec<f64> {
        let solid_angle = self.bin_solid_angle();
        (0..self.energy.len())
            .map(|k| self.energy[k] / (solid_angle * self.bin_mean_cos(k)))
            .collect()
    }
}

impl BrdfIncidence {
    /// The BRDF of one trace's hemisphere for a lamp at (`theta_i_deg`, `phi_i_deg`), with no
    /// standard error.
    pub fn from_map(map: &HemisphereMap, theta_i_deg: f64, phi_i_deg: f64) -> Self {
        Self::build(map, theta_i_deg, phi_i_deg, map.brdf(), None, 1)
    }

    /// The BRDF of one trace's hemisphere, with its reflectance; None when the trace had no
    /// hemisphere map.
    pub fn from_trace(result: &super::TraceResult, phi_i_deg: f64) -> Option<Self> {
        let map = result.hemisphere.as_ref()?;
        let mut brdf = Self::from_map(map, result.theta_deg, phi_i_deg);
        brdf.reflectance = result.reflectance;
        Some(brdf)
    }

    /// The mean BRDF of independent traces of the same lamp (maps of the same bins, from equal
    /// ray counts), with the standard error of the mean from their spread: sqrt(sum (f_k -
    /// f)^2 / (K (K - 1))) over the K traces. Errors without two maps or with maps of different
    /// bins.
    pub fn from_independent_maps(
        maps: &[HemisphereMap],
        theta_i_deg: f64,
        phi_i_deg: f64,
    ) -> Result<Self, TraceError> {
        let bad = |s: &str| Err(TraceError::InvalidParameter(s.into()));
        let Some(first) = maps.first() else {
            return bad("a BRDF's standard error needs at least two independent traces");
        };
        if maps.len() < 2 {
            return bad("a BRDF's standard error needs at least two independent traces");
        }
        if maps
            .iter()
            .any(|m| m.bins != first.bins || m.energy.len() != first.energy.len())
        {
            return bad("the traces of one BRDF must share their hemisphere bins");
        }
        let k = maps.len() as f64;
        let values: Vec<Vec<f64>> = maps.iter().map(HemisphereMap::brdf).collect();
        let bins = first.energy.len();
        let mut mean = vec![0.0; bins];
        for v in &values {
            for (m, x) in mean.iter_mut().zip(v) {
                *m += x / k;
            }
        }
        let mut spread = vec![0.0; bins];
        for v in &values {
            for ((s, x), m) in spread.iter_mut().zip(v).zip(&mean) {
                *s += (x - m) * (x - m);
            }
        }
        let errors = spread
            .iter()
            .map(|s| (s / (k * (k - 1.0))).sqrt())
            .collect();
        let averaged = HemisphereMap {
            bins: first.bins,
            energy: (0..bins)
                .map(|b| maps.iter().map(|m| m.energy[b]).sum::<f64>() / k)
                .collect(),
        };
        Ok(Self::build(
            &averaged,
            theta_i_deg,
            phi_i_deg,
            mean,
            Some(errors),
            maps.len(),
        ))
    }

    fn build(
        map: &HemisphereMap,
        theta_i_deg: f64,
        phi_i_deg: f64,
        values: Vec<f64>,
        errors: Option<Vec<f64>>,
        traces: usize,
    ) -> Self {
        let solid_angle = map.bin_solid_angle();
        let azimuth_bins = map.bins.azimuth_bins;
        let samples = values
            .iter()
            .enumerate()
            .map(|(k, &f)| {
                let sector = k % azimuth_bins;
                BrdfSample {
                    theta_o_deg: map.bin_mean_cos(k).clamp(-1.0, 1.0).acos().to_degrees(),
                    phi_o_deg: (sector as f64 + 0.5) / azimuth_bins as f64 * 360.0,
                    brdf_per_sr: f,
                    solid_angle_sr: solid_angle,
                    standard_error: errors.as_ref().map(|e| e[k]),
                }
            })
            .collect();
        BrdfIncidence {
            theta_i_deg,
            phi_i_deg,
            reflectance: map.energy.iter().sum(),
            traces,
            bins: map.bins,
            samples,
        }
    }

    /// Sum of f cos(theta_o) dOmega over the bins: the reflectance the BRDF holds.
    pub fn integrated_reflectance(&self) -> f64 {
        self.samples
            .iter()
            .map(|s| s.brdf_per_sr * s.theta_o_deg.to_radians().cos() * s.solid_angle_sr)
            .sum()
    }

    /// The sample of the bin holding the direction (`theta_o_deg`, `phi_o_deg`), if those angles
    /// are on the upper hemisphere.
    pub fn sample_at(&self, theta_o_deg: f64, phi_o_deg: f64) -> Option<&BrdfSample> {
        if !(phi_o_deg.is_finite() && (0.0..90.0).contains(&theta_o_deg)) {
            return None;
        }
        let direction = super::lamp::direction(theta_o_deg.to_radians(), phi_o_deg.to_radians());
        self.samples
            .get(HemisphereMap::bin_of(&self.bins, direction))
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::f64::consts::PI;

    fn lambertian_map(bins: HemisphereBins, albedo: f64) -> HemisphereMap {
        // The engine's own Lambertian share per band (result.rs): a (mu_hi^2 - mu_lo^2) / sectors.
        let mut energy = Vec::new();
        for band in 0..bins.polar_bins {
            let hi = 1.0 - band as f64 / bins.polar_bins as f64;
            let lo = 1.0 - (band + 1) as f64 / bins.polar_bins as f64;
            for _ in 0..bins.azimuth_bins {
                energy.push(albedo * (hi * hi - lo * lo) / bins.azimuth_bins as f64);
            }
        }
        HemisphereMap { bins, energy }
    }

    #[test]
    fn a_lambertian_map_gives_albedo_over_pi_in_every_bin() {
        let bins = HemisphereBins {
            polar_bins: 7,
            azimuth_bins: 5,
        };
        let albedo = 0.63;
        let brdf = BrdfIncidence::from_map(&lambertian_map(bins, albedo), 30.0, 0.0);
        for s in &brdf.samples {
            assert!((s.brdf_per_sr - albedo / PI).abs() < 1e-14, "{s:?}");
            assert_eq!(s.standard_error, None);
        }
        assert!((brdf.integrated_reflectance() - albedo).abs() < 1e-13);
        assert!((brdf.reflectance - albedo).abs() < 1e-13);
    }

    #[test]
    fn bin_directions_and_solid_angles_tile_the_hemisphere() {
        let bins = HemisphereBins {
            polar_bins: 4,
            azimuth_bins: 3,
        };
        let brdf = BrdfIncidence::from_map(&lambertian_map(bins, 1.0), 0.0, 0.0);
        let total: f64 = brdf.samples.iter().map(|s| s.solid_angle_sr).sum();
        assert!((total - 2.0 * PI).abs() < 1e-12);
        // Band 0's central u is 1/8: theta = acos(7/8); sector 1's centre is at 180 deg.
        assert!((brdf.samples[1].theta_o_deg - (7.0f64 / 8.0).acos().to_degrees()).abs() < 1e-12);
        assert!((brdf.samples[1].phi_o_deg - 180.0).abs() < 1e-12);
        let found = brdf.sample_at(61.0, 181.0).unwrap();
        // u = 1 - cos 61 deg = 0.515 is in band 2 (u from 0.5 to 0.75); azimuth 181 in sector 1.
        assert_eq!(found, &brdf.samples[2 * 3 + 1]);
        assert!(brdf.sample_at(95.0, 0.0).is_none());
        assert!(brdf.sample_at(f64::NAN, 0.0).is_none());
    }

    #[test]
    fn independent_maps_give_their_mean_and_the_standard_error_of_the_mean() {
        let bins = HemisphereBins {
            polar_bins: 2,
            azimuth_bins: 1,
        };
        let maps: Vec<HemisphereMap> = [0.1, 0.2, 0.6]
            .iter()
            .map(|&e| HemisphereMap {
                bins,
                energy: vec![e, 0.0],
            })
            .collect();
        let brdf = BrdfIncidence::from_independent_maps(&maps, 10.0, 0.0).unwrap();
        let scale = 1.0 / (PI * 0.75); // dOmega = pi, mean cos of band 0 = 3/4
        let f: Vec<f64> = [0.1, 0.2, 0.6].iter().map(|e| e * scale).collect();
        let mean = f.iter().sum::<f64>() / 3.0;
        let variance = f.iter().map(|x| (x - mean).powi(2)).sum::<f64>() / 2.0;
        let s = &brdf.samples[0];
        assert!((s.brdf_per_sr - mean).abs() < 1e-14);
        assert!((s.standard_error.unwrap() - (variance / 3.0).sqrt()).abs() < 1e-14);
        assert_eq!(brdf.samples[1].standard_error, Some(0.0));
        assert!((brdf.reflectance - 0.3).abs() < 1e-14);
        assert_eq!(brdf.traces, 3);
        assert!(BrdfIncidence::from_independent_maps(&maps[..1], 10.0, 0.0).is_err());
        let other = HemisphereMap {
            bins: HemisphereBins {
                polar_bins: 1,
                azimuth_bins: 2,
            },
            energy: vec![0.0; 2],
        };
        assert!(
            BrdfIncidence::from_independent_maps(&[maps[0].clone(), other], 10.0, 0.0).is_err()
        );
    }
}
