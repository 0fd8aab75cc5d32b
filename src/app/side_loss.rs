//! A plain-language warning when much of the lamp misses the map.
//!
//! With the paper's clip edges, a lamp spot larger than the measured field sends part of the light past
//! the map: it is counted as lost through the side, and the indicatrix and gloss shrink with it (the
//! paper's x5-x100 lamp radii were chosen so that the spot fits each objective's field). Users see a
//! low gloss without an obvious reason, so the readouts say what happened and what to change.

/// Fraction of lamp rays missing the map above which the warning is shown.
pub const SIDE_LOSS_THRESHOLD: f64 = 0.02;

/// The lamp spot on the mean plane, µm: (length along the plane of incidence, width across) for a disk
/// lamp of radius `lamp_radius_um` at polar angle `theta_deg` (the disk's projection: 2r / cos θ by 2r).
pub fn spot_size_um(lamp_radius_um: f64, theta_deg: f64) -> (f64, f64) {
    let cos = theta_deg.to_radians().cos().max(1e-6);
    (2.0 * lamp_radius_um / cos, 2.0 * lamp_radius_um)
}

/// The warning for a trace where `missed_fraction` of the lamp rays never touched a map of
/// `field_x_um x field_y_um`, or None when nearly all of them land on it.
pub fn side_loss_warning(
    missed_fraction: f64,
    lamp_radius_um: f64,
    theta_deg: f64,
    field_x_um: f64,
    field_y_um: f64,
) -> Option<String> {
    // NaN (no rays yet) gives no warning either.
    if missed_fraction.is_nan() || missed_fraction < SIDE_LOSS_THRESHOLD {
        return None;
    }
    let (length, width) = spot_size_um(lamp_radius_um, theta_deg);
    Some(format!(
        "{:.0} % of the lamp's rays miss the map: at θ = {theta_deg:.0}° the {lamp_radius_um:.0} µm lamp \
         lights a spot of {length:.0} x {width:.0} µm, the field is {field_x_um:.0} x {field_y_um:.0} µm. \
         The gloss counts only the light that reached the surface; use a smaller lamp radius (the \
         objective presets match the paper's fields), a larger map, or periodic edges.",
        100.0 * missed_fraction
    ))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_spot_is_the_projected_disk() {
        let (length, width) = spot_size_um(25.0, 75.0);
        assert!((length - 50.0 / 75f64.to_radians().cos()).abs() < 1e-9);
        assert_eq!(width, 50.0);
        assert_eq!(spot_size_um(10.0, 0.0), (20.0, 20.0));
    }

    #[test]
    fn warns_only_when_light_misses_the_map() {
        assert_eq!(side_loss_warning(0.0, 25.0, 75.0, 200.0, 160.0), None);
        assert_eq!(side_loss_warning(0.019, 25.0, 75.0, 200.0, 160.0), None);
        assert_eq!(side_loss_warning(f64::NAN, 25.0, 75.0, 200.0, 160.0), None);
        let text = side_loss_warning(0.47, 25.0, 75.0, 82.0, 65.0).unwrap();
        assert!(
            text.starts_with("47 % of the lamp's rays miss the map"),
            "{text}"
        );
        assert!(text.contains("spot of 193 x 50 µm"), "{text}");
        assert!(text.contains("field is 82 x 65 µm"), "{text}");
    }
}
