//! Length units as text files and Gwyddion write them (`m`, `µm`, `um`, `nm`, ...).

/// Metres per unit for a length unit written as text, or `None` when the text is not a length unit.
///
/// Accepts the SI prefixes Gwyddion uses (`km` to `fm`), the micro sign (U+00B5), the Greek mu
/// (U+03BC), `u` for micro, `Å`/`Angstrom`, spelled-out names (`micrometres`, `microns`...) and
/// the replacement character that a Latin-1 `µ` becomes when decoded as UTF-8. The empty
/// string is not a unit (callers decide what a missing unit means).
pub(crate) fn metres_per_unit(text: &str) -> Option<f64> {
    let unit = text
        .trim()
        .trim_start_matches('[')
        .trim_end_matches(']')
        .trim();
    let lower = unit.to_lowercase();
    let named = match lower.as_str() {
        "metre" | "metres" | "meter" | "meters" => Some(1.0),
        "millimetre" | "millimetres" | "millimeter" | "millimeters" => Some(1e-3),
        "micrometre" | "micrometres" | "micrometer" | "micrometers" | "micron" | "microns" => {
            Some(1e-6)
        }
        "nanometre" | "nanometres" | "nanometer" | "nanometers" => Some(1e-9),
        "å" | "angstrom" | "angstroms" | "ångström" => Some(1e-10),
        _ => None,
    };
    if named.is_some() {
        return named;
    }
    // Prefix + "m" (case matters: "Mm" would be megametres, "mm" millimetres).
    let prefix = unit.strip_suffix('m')?;
    match prefix {
        "" => Some(1.0),
        "k" => Some(1e3),
        "c" => Some(1e-2),
        "m" => Some(1e-3),
        "µ" | "μ" | "u" | "\u{fffd}" => Some(1e-6),
        "n" => Some(1e-9),
        "p" => Some(1e-12),
        "f" => Some(1e-15),
        _ => None,
    }
}

#[cfg(test)]
mod tests {
    use super::metres_per_unit;

    #[test]
    fn reads_prefixes_and_refuses_other_units() {
        assert_eq!(metres_per_unit("m"), Some(1.0));
        assert_eq!(metres_per_unit(" µm "), Some(1e-6));
        assert_eq!(metres_per_unit("μm"), Some(1e-6));
        assert_eq!(metres_per_unit("um"), Some(1e-6));
        assert_eq!(metres_per_unit("nm"), Some(1e-9));
        assert_eq!(metres_per_unit("mm"), Some(1e-3));
        assert_eq!(metres_per_unit("[mm]"), Some(1e-3));
        assert_eq!(metres_per_unit("Å"), Some(1e-10));
        assert_eq!(metres_per_unit("V"), None);
        assert_eq!(metres_per_unit("A"), None);
        assert_eq!(metres_per_unit("deg"), None);
        assert_eq!(metres_per_unit(""), None);
    }
}
