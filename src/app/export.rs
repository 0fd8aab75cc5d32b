//! Files the app writes: every write goes to a temporary file in the target's folder that is then
//! renamed over the target, so a crash never leaves half a file.

use crate::study::brdf_file::brdf_csv;
use crate::trace::{BrdfIncidence, TraceResult};
use eframe::egui;
use std::path::{Path, PathBuf};

pub use crate::formats::write_atomically;

/// The indicatrix of one or more surfaces as CSV: `angle_deg` then, per surface, the total and the
/// single-scatter I(t) (fractions of the incident energy).
pub fn indicatrix_csv(curves: &[(String, &TraceResult)]) -> String {
    let mut out = String::from("angle_deg");
    for (name, _) in curves {
        let clean: String = name
            .chars()
            .map(|c| if c == ',' { ';' } else { c })
            .collect();
        out.push_str(&format!(",{clean} total,{clean} single"));
    }
    out.push('\n');
    let rows = curves
        .iter()
        .map(|(_, r)| r.view_angles_deg.len())
        .max()
        .unwrap_or(0);
    for row in 0..rows {
        let angle = curves
            .iter()
            .find_map(|(_, r)| r.view_angles_deg.get(row))
            .copied()
            .unwrap_or(f64::NAN);
        out.push_str(&format!("{angle}"));
        for (_, result) in curves {
            let total = result.indicatrix.get(row).copied().unwrap_or(f64::NAN);
            let single = result
                .single_scatter_indicatrix
                .get(row)
                .copied()
                .unwrap_or(f64::NAN);
            out.push_str(&format!(",{total:e},{single:e}"));
        }
        out.push('\n');
    }
    out
}

/// The BRDF of one trace's exit hemisphere as CSV (study::brdf_file's columns; the standard
/// error column is empty: one trace has no honest error), for a lamp at azimuth `phi_deg`.
/// Errors when the trace has no hemisphere map.
pub fn brdf_csv_bytes(result: &TraceResult, phi_deg: f64) -> Result<Vec<u8>, String> {
    let brdf = BrdfIncidence::from_trace(result, phi_deg)
        .ok_or_else(|| "the trace has no exit hemisphere".to_string())?;
    brdf_csv(std::slice::from_ref(&brdf)).map_err(|e| e.to_string())
}

/// The part of a window screenshot (physical pixels) under `rect` (logical points), clamped to
/// the image. Errors when nothing of the rectangle lies inside the image.
pub fn crop_to_rect(
    image: &egui::ColorImage,
    rect: egui::Rect,
    pixels_per_point: f32,
) -> Result<egui::ColorImage, String> {
    let [width, height] = image.size;
    let scale = if pixels_per_point.is_finite() && pixels_per_point > 0.0 {
        pixels_per_point
    } else {
        1.0
    };
    let to_pixel = |value: f32, limit: usize| -> usize {
        if value.is_finite() {
            (value * scale).round().clamp(0.0, limit as f32) as usize
        } else {
            0
        }
    };
    let (x0, x1) = (to_pixel(rect.min.x, width), to_pixel(rect.max.x, width));
    let (y0, y1) = (to_pixel(rect.min.y, height), to_pixel(rect.max.y, height));
    if x1 <= x0 || y1 <= y0 {
        return Err(format!(
            "the plot ({rect:?}) is outside the {width} x {height} window image"
        ));
    }
    let mut pixels = Vec::with_capacity((x1 - x0) * (y1 - y0));
    for y in y0..y1 {
        let row = image
            .pixels
            .get(y * width + x0..y * width + x1)
            .ok_or_else(|| "the window image has the wrong number of pixels".to_string())?;
        pixels.extend_from_slice(row);
    }
    Ok(egui::ColorImage::new([x1 - x0, y1 - y0], pixels))
}

/// Crops a window screenshot to the plot's rectangle and writes it as PNG, atomically.
pub fn save_plot_png(
    image: &egui::ColorImage,
    rect: egui::Rect,
    pixels_per_point: f32,
    path: &Path,
) -> Result<PathBuf, String> {
    let cropped = crop_to_rect(image, rect, pixels_per_point)?;
    let bytes = png_bytes(&cropped)?;
    write_atomically(path, &bytes).map_err(|e| format!("cannot write {}: {e}", path.display()))?;
    Ok(path.to_path_buf())
}

/// Encodes an egui image as PNG bytes.
pub fn png_bytes(image: &egui::ColorImage) -> Result<Vec<u8>, String> {
    let [width, height] = image.size;
    let raw: Vec<u8> = image.pixels.iter().flat_map(|p| p.to_array()).collect();
    let buffer = image::RgbaImage::from_raw(width as u32, height as u32, raw)
        .ok_or_else(|| "screenshot has the wrong number of pixels".to_string())?;
    let mut bytes = Vec::new();
    buffer
        .write_to(
            &mut std::io::Cursor::new(&mut bytes),
            image::ImageFormat::Png,
        )
        .map_err(|e| e.to_string())?;
    Ok(bytes)
}

/// Encodes `image` as PNG and writes it to `path` atomically.
pub fn save_png(image: &egui::ColorImage, path: &std::path::Path) -> Result<PathBuf, String> {
    png_bytes(image)
        .and_then(|bytes| write_atomically(path, &bytes).map_err(|e| e.to_string()))
        .map(|()| path.to_path_buf())
        .map_err(|e| format!("cannot save the screenshot {}: {e}", path.display()))
}

#[cfg(test)]
mod tests {
    use super::*;

    fn numbered_image(width: usize, height: usize) -> egui::ColorImage {
        let pixels = (0..width * height)
            .map(|k| egui::Color32::from_rgb((k % width) as u8, (k / width) as u8, 7))
            .collect();
        egui::ColorImage::new([width, height], pixels)
    }

    #[test]
    fn crop_scales_points_to_pixels_and_clamps() {
        let image = numbered_image(40, 30);
        let rect = egui::Rect::from_min_max(egui::pos2(5.0, 4.0), egui::pos2(10.0, 9.0));
        let cropped = crop_to_rect(&image, rect, 2.0).unwrap();
        assert_eq!(cropped.size, [10, 10]);
        // Top-left pixel is (x, y) = (10, 8) of the window image.
        assert_eq!(cropped.pixels[0], egui::Color32::from_rgb(10, 8, 7));
        assert_eq!(
            cropped.pixels[10 * 10 - 1],
            egui::Color32::from_rgb(19, 17, 7)
        );
        // A rectangle running off the window is clamped to it.
        let wide = egui::Rect::from_min_max(egui::pos2(30.0, 20.0), egui::pos2(100.0, 100.0));
        assert_eq!(crop_to_rect(&image, wide, 1.0).unwrap().size, [10, 10]);
        let outside = egui::Rect::from_min_max(egui::pos2(50.0, 50.0), egui::pos2(60.0, 60.0));
        assert!(crop_to_rect(&image, outside, 1.0).is_err());
    }

    #[test]
    fn plot_png_is_written_atomically_and_decodes_to_the_crop() {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("plot.png");
        let image = numbered_image(40, 30);
        let rect = egui::Rect::from_min_max(egui::pos2(2.0, 3.0), egui::pos2(22.0, 13.0));
        save_plot_png(&image, rect, 1.0, &path).unwrap();
        let decoded = image::open(&path).unwrap().to_rgba8();
        assert_eq!(decoded.dimensions(), (20, 10));
        assert_eq!(decoded.get_pixel(0, 0).0, [2, 3, 7, 255]);
        assert_eq!(
            std::fs::read_dir(dir.path()).unwrap().count(),
            1,
            "no temporary left"
        );
        assert!(save_plot_png(&image, rect, 1.0, &dir.path().join("missing/plot.png")).is_err());
    }

    #[test]
    fn the_brdf_csv_of_a_trace_holds_its_reflectance() {
        use crate::trace::{HemisphereBins, HemisphereMap};
        let bins = HemisphereBins {
            polar_bins: 3,
            azimuth_bins: 4,
        };
        let energy: Vec<f64> = (0..12).map(|k| 0.01 * k as f64).collect();
        let result = TraceResult {
            theta_deg: 40.0,
            reflectance: energy.iter().sum(),
            hemisphere: Some(HemisphereMap { bins, energy }),
            ..TraceResult::default()
        };
        let bytes = brdf_csv_bytes(&result, 15.0).unwrap();
        let mut reader = csv::Reader::from_reader(bytes.as_slice());
        let rows: Vec<csv::StringRecord> = reader.records().map(Result::unwrap).collect();
        assert_eq!(rows.len(), 12);
        let number = |row: &csv::StringRecord, k: usize| row[k].parse::<f64>().unwrap();
        let held: f64 = rows
            .iter()
            .map(|r| number(r, 4) * number(r, 2).to_radians().cos() * number(r, 5))
            .sum();
        assert!((held - result.reflectance).abs() < 1e-12);
        assert!(rows
            .iter()
            .all(|r| number(r, 0) == 40.0 && number(r, 1) == 15.0));
        let none = TraceResult::default();
        assert!(brdf_csv_bytes(&none, 0.0).is_err());
    }

    #[test]
    fn atomic_write_replaces_and_leaves_no_temporary() {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("out.csv");
        write_atomically(&path, b"one").unwrap();
        write_atomically(&path, b"two").unwrap();
        assert_eq!(std::fs::read(&path).unwrap(), b"two");
        assert_eq!(std::fs::read_dir(dir.path()).unwrap().count(), 1);
        assert!(write_atomically(&dir.path().join("missing/out.csv"), b"x").is_err());
    }
}
