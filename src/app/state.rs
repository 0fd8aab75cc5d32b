//! The app's persisted state: the scene (the engine's [`crate::study::scene`], re-exported here)
//! and the display options, and the scene file that carries both.

pub use crate::study::scene::*;
use serde::{Deserialize, Serialize};
use std::path::PathBuf;

/// Display options (persisted with the scene but not part of a scene file).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default)]
pub struct ViewSettings {
    pub log_scale: bool,
    pub show_single_scatter: bool,
    pub show_facet_model: bool,
    /// How curves are scaled: raw, each to its own maximum, or to a reference surface.
    pub normalisation: Normalisation,
    /// The indicatrix as a polar diagram (r = I(t) at angle t from the normal) instead of I(t)
    /// against t.
    pub polar: bool,
    /// Draw a sample of traced ray paths in the 3D view.
    pub show_ray_paths: bool,
    /// How many ray paths to draw.
    pub ray_path_count: usize,
    /// Draw the hemisphere of exit directions (a dome of binned energy) in the 3D view.
    pub show_hemisphere: bool,
    /// Height exaggeration of the 3D view relative to the automatic scale.
    pub z_exaggeration: f32,
    pub recent_files: Vec<PathBuf>,
    /// Show the rays/s readout (off in snapshot tests, where it would make images differ).
    pub show_timings: bool,
}

impl Default for ViewSettings {
    fn default() -> Self {
        ViewSettings {
            log_scale: false,
            show_single_scatter: true,
            show_facet_model: true,
            normalisation: Normalisation::Raw,
            polar: false,
            show_ray_paths: false,
            ray_path_count: 200,
            show_hemisphere: false,
            z_exaggeration: 1.0,
            recent_files: Vec::new(),
            show_timings: true,
        }
    }
}

/// Key of the optional display options in a scene file.
pub const SCENE_VIEW_KEY: &str = "view";

/// Reads a scene file: the [`Scene`] fields, plus optional display options under `"view"` (how the
/// plots and the 3D view were set up: polar, normalisation, ray paths, ...).
pub fn parse_scene_file(text: &str) -> Result<(Scene, Option<ViewSettings>), String> {
    let scene: Scene = serde_json::from_str(text).map_err(|e| e.to_string())?;
    let value: serde_json::Value = serde_json::from_str(text).map_err(|e| e.to_string())?;
    let view = match value.get(SCENE_VIEW_KEY) {
        Some(view) => Some(
            serde_json::from_value::<ViewSettings>(view.clone())
                .map_err(|e| format!("\"{SCENE_VIEW_KEY}\": {e}"))?,
        ),
        None => None,
    };
    Ok((scene, view))
}

/// Writes a scene file with the display options under `"view"` (recent files left out).
pub fn scene_file_json(scene: &Scene, view: &ViewSettings) -> Result<String, String> {
    let mut value = serde_json::to_value(scene).map_err(|e| e.to_string())?;
    let view = ViewSettings {
        recent_files: Vec::new(),
        ..view.clone()
    };
    if let Some(object) = value.as_object_mut() {
        object.insert(
            SCENE_VIEW_KEY.to_string(),
            serde_json::to_value(view).map_err(|e| e.to_string())?,
        );
    }
    serde_json::to_string_pretty(&value).map_err(|e| e.to_string())
}

#[cfg(test)]
mod tests {
    use super::*;
    #[test]
    fn scene_files_carry_optional_view_settings() {
        let scene = Scene {
            lamp_theta_deg: 60.0,
            ..Scene::default()
        };
        let view = ViewSettings {
            polar: true,
            show_ray_paths: true,
            recent_files: vec!["secret/path.al3d".into()],
            ..ViewSettings::default()
        };
        let json = scene_file_json(&scene, &view).unwrap();
        assert!(!json.contains("secret"));
        let (back, back_view) = parse_scene_file(&json).unwrap();
        assert_eq!(back, scene);
        let back_view = back_view.unwrap();
        assert!(back_view.polar && back_view.show_ray_paths);
        // A plain scene (no "view") still opens.
        let (plain, none) = parse_scene_file(&serde_json::to_string(&scene).unwrap()).unwrap();
        assert_eq!(plain, scene);
        assert!(none.is_none());
        assert!(parse_scene_file("{\"view\": 3}").is_err());
    }

    #[test]
    fn old_view_settings_still_load() {
        // A state saved before the polar, normalisation and 3D-overlay options existed.
        let old = r#"{"log_scale":true,"normalise_to_max":true,"z_exaggeration":2.0}"#;
        let view: ViewSettings = serde_json::from_str(old).unwrap();
        assert!(view.log_scale);
        assert_eq!(view.z_exaggeration, 2.0);
        assert!(!view.polar && !view.show_ray_paths);
        assert_eq!(view.normalisation, Normalisation::Raw);
        let round: ViewSettings = serde_json::from_str(
            &serde_json::to_string(&ViewSettings {
                polar: true,
                ..view
            })
            .unwrap(),
        )
        .unwrap();
        assert!(round.polar);
        // Old scene entries without the reference flag or the curve's surface.
        let entry: SurfaceEntry =
            serde_json::from_str(r#"{"source":{"File":"a.al3d"},"colour":[1,2,3],"visible":true}"#)
                .unwrap();
        assert!(!entry.reference);
        let curve: CurveEntry =
            serde_json::from_str(r#"{"path":"m.csv","colour":[1,2,3],"visible":true}"#).unwrap();
        assert_eq!(curve.surface, None);
    }
}
