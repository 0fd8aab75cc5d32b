//! Files the app writes: every write goes to a temporary file in the target's folder that is then
//! renamed over the target, so a crash never leaves half a file.

use crate::trace::TraceResult;
use std::io::Write;
use std::path::Path;

/// Writes `bytes` to `path` atomically (temporary file + rename).
pub fn write_atomically(path: &Path, bytes: &[u8]) -> std::io::Result<()> {
    let folder = match path.parent() {
        Some(parent) if !parent.as_os_str().is_empty() => parent.to_path_buf(),
        _ => std::path::PathBuf::from("."),
    };
    let name = path
        .file_name()
        .map(|n| n.to_string_lossy().into_owned())
        .unwrap_or_else(|| "output".into());
    let temporary = folder.join(format!(".{name}.{}.tmp", std::process::id()));
    let result = (|| {
        let mut file = std::fs::File::create(&temporary)?;
        file.write_all(bytes)?;
        file.sync_all()?;
        std::fs::rename(&temporary, path)
    })();
    if result.is_err() {
        let _ = std::fs::remove_file(&temporary);
    }
    result
}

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

#[cfg(test)]
mod tests {
    use super::*;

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
