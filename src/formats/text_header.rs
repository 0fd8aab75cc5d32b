//! Helpers for the text headers of AFM formats (Nanoscope, NID, MI): units and numbers.

/// Metres per unit of a length unit as AFM software writes it ("nm", "um", "µm", "~m", "Å"...).
pub(crate) fn length_unit_factor(unit: &str) -> Option<f64> {
    Some(match unit.trim() {
        "m" => 1.0,
        "dm" => 1e-1,
        "cm" => 1e-2,
        "mm" => 1e-3,
        "um" | "µm" | "μm" | "~m" | "micron" | "microns" | "\u{00b5}" => 1e-6,
        "nm" => 1e-9,
        "A" | "Å" | "\u{212B}" | "angstrom" | "Angstrom" => 1e-10,
        "pm" => 1e-12,
        _ => return None,
    })
}

/// A finite number at the start of `text` (after spaces), and the rest of the text.
pub(crate) fn leading_number(text: &str) -> Option<(f64, &str)> {
    let text = text.trim_start();
    let end = text
        .char_indices()
        .find(|&(k, c)| {
            !(c.is_ascii_digit()
                || c == '.'
                || c == '+'
                || c == '-'
                || ((c == 'e' || c == 'E') && k > 0))
        })
        .map_or(text.len(), |(k, _)| k);
    // Back off characters until it parses ("1e" in "1em" is not a number).
    let mut end = end;
    while end > 0 {
        if let Ok(value) = text[..end].parse::<f64>() {
            if value.is_finite() {
                return Some((value, &text[end..]));
            }
            return None;
        }
        end -= 1;
        while end > 0 && !text.is_char_boundary(end) {
            end -= 1;
        }
    }
    None
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn numbers_and_units() {
        assert_eq!(leading_number(" 5.0 nm"), Some((5.0, " nm")));
        assert_eq!(leading_number("2e-05 m"), Some((2e-5, " m")));
        assert_eq!(leading_number("3em"), Some((3.0, "em")));
        assert_eq!(leading_number("nm"), None);
        assert_eq!(length_unit_factor("~m"), Some(1e-6));
        assert_eq!(length_unit_factor("V"), None);
    }
}

/// A Unix time (seconds since 1970, UTC) as `YYYY-MM-DDTHH:MM:SSZ`; `None` for 0 or out of range.
pub(crate) fn unix_time_iso(seconds: i64) -> Option<String> {
    if seconds <= 0 || seconds > 253_402_300_799 {
        return None;
    }
    let days = seconds.div_euclid(86_400);
    let rest = seconds.rem_euclid(86_400);
    // Civil date from days (Howard Hinnant's algorithm).
    let z = days + 719_468;
    let era = z.div_euclid(146_097);
    let doe = z - era * 146_097;
    let yoe = (doe - doe / 1460 + doe / 36_524 - doe / 146_096) / 365;
    let doy = doe - (365 * yoe + yoe / 4 - yoe / 100);
    let mp = (5 * doy + 2) / 153;
    let day = doy - (153 * mp + 2) / 5 + 1;
    let month = if mp < 10 { mp + 3 } else { mp - 9 };
    let year = yoe + era * 400 + i64::from(month <= 2);
    Some(format!(
        "{year:04}-{month:02}-{day:02}T{:02}:{:02}:{:02}Z",
        rest / 3600,
        rest % 3600 / 60,
        rest % 60
    ))
}

#[cfg(test)]
mod time_tests {
    #[test]
    fn unix_times() {
        assert_eq!(
            super::unix_time_iso(1_311_439_776).as_deref(),
            Some("2011-07-23T16:49:36Z")
        );
        assert_eq!(super::unix_time_iso(0), None);
    }
}
