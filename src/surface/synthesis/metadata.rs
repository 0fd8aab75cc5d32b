//! The provenance every synthetic map carries.

use crate::surface::Metadata;

/// Metadata of a generated map: `synthetic = true`, the title (which always says "synthetic"),
/// source "gonio synthesis".
pub(crate) fn synthetic_metadata(title: String) -> Metadata {
    let title = if title.to_lowercase().contains("synthetic") {
        title
    } else {
        format!("synthetic {title}")
    };
    Metadata {
        instrument: Some("gonio surface synthesis".to_string()),
        magnification: None,
        source_format: Some("synthetic".to_string()),
        title: Some(title),
        synthetic: true,
        warnings: Vec::new(),
        ..Metadata::default()
    }
}
