//! A plain-language warning when much of the lamp misses the map.
//!
//! With the paper's clip edges, a lamp spot larger than the measured field sends part of the light past
//! the map: it is counted as lost through the side, and the indicatrix and gloss shrink with it (the
//! paper's x5-x100 lamp radii were chosen so that the spot fits each objective's field). Users see a
//! low gloss without an obvious reason, so the readouts say what happened and what to change.

use crate::surface::HeightMap;
use crate::trace::Lamp;

/// Fraction of lamp rays missing the map above which the warning is shown.
pub const SIDE_LOSS_THRESHOLD: f64 = 0.02;

/// The warning for a trace where `missed_fraction` of the rays of `lamp` never touched `map`, or None
/// when nearly all of them land on it.
pub fn side_loss_warning(missed_fraction: f64, lamp: &Lamp, map: &HeightMap) -> Option<String> {
    // NaN (no rays yet) gives no warning either.
    if missed_fraction.is_nan() || missed_fraction < SIDE_LOSS_THRESHOLD {
        return None;
    }
    let (across, along) = lamp.spot_semi_axes();
    let um = |metres: f64| metres * 1e6;
    Some(format!(
        "{:.0} % of the lamp's rays miss the map: at θ = {:.0}° the {:.0} µm lamp lights a spot of \
         {:.0} x {:.0} µm, the field is {:.0} x {:.0} µm. The gloss counts only the light that \
         reached the surface; use a smaller lamp radius (the objective presets match the paper's \
         fields), a larger map, or periodic edges.",
        100.0 * missed_fraction,
        lamp.theta.to_degrees(),
        um(lamp.radius),
        um(2.0 * along),
        um(2.0 * across),
        um(map.width()),
        um(map.height()),
    ))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn warns_only_when_light_misses_the_map() {
        let lamp = Lamp {
            theta: 75f64.to_radians(),
            radius: 25e-6,
            ..Lamp::default()
        };
        // 83 x 66 points at 1 µm: a field of 82 x 65 µm.
        let map = HeightMap::new(83, 66, 1e-6, 1e-6, vec![0.0; 83 * 66]).unwrap();
        assert_eq!(side_loss_warning(0.0, &lamp, &map), None);
        assert_eq!(side_loss_warning(0.019, &lamp, &map), None);
        assert_eq!(side_loss_warning(f64::NAN, &lamp, &map), None);
        let text = side_loss_warning(0.47, &lamp, &map).unwrap();
        assert!(
            text.starts_with("47 % of the lamp's rays miss the map"),
            "{text}"
        );
        assert!(text.contains("spot of 193 x 50 µm"), "{text}");
        assert!(text.contains("field is 82 x 65 µm"), "{text}");
    }
}
