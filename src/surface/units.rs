/// A length unit chosen for display.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum LengthUnit {
    Nanometre,
    Micrometre,
    Millimetre,
    Metre,
}

impl LengthUnit {
    /// The unit that shows `metres` with one to three digits before the decimal point.
    pub fn for_length(metres: f64) -> Self {
        let a = metres.abs();
        if a == 0.0 || !a.is_finite() || a < 1e-6 {
            LengthUnit::Nanometre
        } else if a < 1e-3 {
            LengthUnit::Micrometre
        } else if a < 1.0 {
            LengthUnit::Millimetre
        } else {
            LengthUnit::Metre
        }
    }
    /// Metres per unit.
    pub fn metres(self) -> f64 {
        match self {
            LengthUnit::Nanometre => 1e-9,
            LengthUnit::Micrometre => 1e-6,
            LengthUnit::Millimetre => 1e-3,
            LengthUnit::Metre => 1.0,
        }
    }
    /// Symbol as shown to users.
    pub fn symbol(self) -> &'static str {
        match self {
            LengthUnit::Nanometre => "nm",
            LengthUnit::Micrometre => "µm",
            LengthUnit::Millimetre => "mm",
            LengthUnit::Metre => "m",
        }
    }
}

/// Formats a length with a sensible unit and three significant digits, e.g. `292 nm`, `1.60 µm`.
pub fn format_length(metres: f64) -> String {
    if !metres.is_finite() {
        return "—".to_string();
    }
    // The unit is chosen for the length as it will be shown: 999.96 nm shows as 1.00 µm.
    let unit = LengthUnit::for_length(round_three_significant(metres));
    let value = metres / unit.metres();
    format!("{} {}", three_significant(value), unit.symbol())
}

/// Formats two lengths in the unit of the larger, e.g. `80.0 x 64.0 µm`.
pub fn format_length_pair(a: f64, b: f64) -> String {
    let unit = LengthUnit::for_length(round_three_significant(a.abs().max(b.abs())));
    format!(
        "{} x {} {}",
        three_significant(a / unit.metres()),
        three_significant(b / unit.metres()),
        unit.symbol()
    )
}

/// `value` rounded to three significant digits (the decimal rounding of `{:.2e}`).
fn round_three_significant(value: f64) -> f64 {
    format!("{value:.2e}").parse().unwrap_or(value)
}

/// `value` with three significant digits. The number of decimals is chosen for the rounded value:
/// 1e-7 m is 99.999... nm before rounding, and prints as 100, not 100.0.
fn three_significant(value: f64) -> String {
    let value = round_three_significant(value);
    let a = value.abs();
    if a >= 1e4 {
        // Only absurd lengths (a corrupt file, a mistyped parameter) get this far past the metre.
        format!("{value:.2e}")
    } else if a >= 100.0 {
        format!("{value:.0}")
    } else if a >= 10.0 {
        format!("{value:.1}")
    } else {
        format!("{value:.2}")
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn picks_readable_units() {
        assert_eq!(format_length(292e-9), "292 nm");
        assert_eq!(format_length(1.6e-6), "1.60 µm");
        assert_eq!(format_length(1.6e-3), "1.60 mm");
        assert_eq!(format_length(0.0), "0.00 nm");
        assert_eq!(format_length(1e300), "1.00e300 m");
        assert_eq!(format_length(2500.0), "2500 m");
        assert_eq!(format_length_pair(80e-6, 64e-6), "80.0 x 64.0 µm");
    }

    /// Lengths that are a hair under a power of ten (as a division by the unit leaves them) get the
    /// decimals of the rounded value, and a unit's upper end rounds into the next unit.
    #[test]
    fn rounds_before_choosing_decimals_and_unit() {
        assert!(
            std::hint::black_box(1e-7) / 1e-9 < 100.0,
            "the case this test is about"
        );
        assert_eq!(format_length(1e-7), "100 nm");
        assert_eq!(format_length(1e-8), "10.0 nm");
        assert_eq!(format_length(9.9996e-9), "10.0 nm");
        assert_eq!(format_length(99.96e-9), "100 nm");
        assert_eq!(format_length(999.6e-9), "1.00 µm");
        assert_eq!(format_length(-999.6e-6), "-1.00 mm");
        assert_eq!(format_length(0.9996), "1.00 m");
        assert_eq!(format_length(9999.6), "1.00e4 m");
        assert_eq!(format_length_pair(999.7e-9, 500e-9), "1.00 x 0.50 µm");
        // From a nanometre to 100 m (below, nanometres keep two decimals; above, metres grow digits).
        for k in -9..3 {
            let shown = format_length(10f64.powi(k));
            let digits = shown.chars().filter(|c| c.is_ascii_digit()).count();
            assert!(
                digits == 3 || shown.contains('e'),
                "1e{k} m shows as {shown}"
            );
        }
    }
}
