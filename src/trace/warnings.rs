//! Plain-language warnings about a trace whose light did not all reach the map, with what to change:
//! the app shows them beside the readouts and `gonio trace --json` lists them under `warnings`.
//!
//! With the paper's clip edges, a lamp spot larger than the measured field sends part of the light past
//! the map: it is counted as lost through the side, and the indicatrix and gloss shrink with it (the
//! paper's x5-x100 lamp radii were chosen so that the spot fits each objective's field). Users see a
//! low gloss without an obvious reason, so the readouts say what happened and what to change.

use super::{Lamp, TraceResult};
use crate::surface::HeightMap;

/// Fraction of lamp rays starting below the mean plane above which the warning is shown.
pub const BELOW_PLANE_THRESHOLD: f64 = 1e-3;

/// The warnings of `result`, traced with `lamp` over `map`, in the order they matter.
pub fn trace_warnings(result: &TraceResult, lamp: &Lamp, map: &HeightMap) -> Vec<String> {
    below_plane_warning(result.below_plane_fraction, lamp)
        .into_iter()
        .chain(side_loss_warning(
            result.missed_fraction - result.below_plane_fraction,
            lamp,
            map,
        ))
        .collect()
}

/// The warning for a trace where `below_plane_fraction` of the rays of `lamp` started below the
/// map's mean plane (the disk of radius r at distance d reaches under it when r > d cot theta,
/// near grazing incidence): they never reach the surface from above and count as lost through
/// the side. None when (nearly) none did.
pub fn below_plane_warning(below_plane_fraction: f64, lamp: &Lamp) -> Option<String> {
    if below_plane_fraction.is_nan() || below_plane_fraction < BELOW_PLANE_THRESHOLD {
        return None;
    }
    let um = |metres: f64| metres * 1e6;
    let reach = lamp.distance / lamp.theta.tan().max(1e-12);
    // The nearest distance at which the whole disk clears the plane, with 5 % to spare.
    let clear = 1.05 * lamp.radius * lamp.theta.tan();
    Some(format!(
        "{:.1} % of the lamp's rays start below the map's mean plane: at θ = {:.1}° a lamp of \
         radius {:.1} µm at {:.0} µm reaches under it (the disk clears the plane only for a \
         radius up to d cot θ = {:.1} µm). They never reach the surface and count as lost \
         through the side. Move the lamp farther, to at least {:.0} µm (the beam is collimated, \
         so the distance changes nothing else), or use a smaller radius.",
        100.0 * below_plane_fraction,
        lamp.theta.to_degrees(),
        um(lamp.radius),
        um(lamp.distance),
        um(reach),
        um(clear).ceil(),
    ))
}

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
    fn warns_when_the_lamp_reaches_below_the_plane_and_says_how_far_to_move_it() {
        // 25 µm at 1000 µm reaches under the plane beyond theta = atan(1000 / 25) = 88.57 deg.
        let lamp = Lamp {
            theta: 89f64.to_radians(),
            radius: 25e-6,
            distance: 1000e-6,
            ..Lamp::default()
        };
        assert_eq!(below_plane_warning(0.0, &lamp), None);
        assert_eq!(below_plane_warning(f64::NAN, &lamp), None);
        let text = below_plane_warning(0.12, &lamp).unwrap();
        assert!(
            text.starts_with("12.0 % of the lamp's rays start below"),
            "{text}"
        );
        assert!(text.contains("d cot θ = 17.5 µm"), "{text}");
        // 1.05 x 25 µm x tan(89 deg) = 1504 µm.
        assert!(text.contains("at least 1504 µm"), "{text}");
    }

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
