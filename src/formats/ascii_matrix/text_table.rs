//! A table of numbers read from text: the common ground of the Gwyddion ASCII export, the plain
//! ASCII matrix and `x y z` triplets.
//!
//! Lines are split on `\n` (a trailing `\r` is dropped). A line whose first non-blank character
//! is `#` or `%` is a comment. Fields are separated by blanks, commas or semicolons; between two
//! commas or semicolons an empty field is a masked point (NaN), as are `NaN`/`nan`/`-nan` tokens.
//! A file written with decimal commas (German exports: `1,5<TAB>2,25`) is recognised when it holds
//! no `.` in its data, every comma sits between two digits, and some data line has several
//! blank-separated fields; the commas are then read as decimal points.

use crate::formats::FormatError;

/// How many bytes the detectors look at.
pub(crate) const SNIFF_BYTES: usize = 4096;

/// The numbers of a text file, row-major, with its comment lines.
#[derive(Debug, Clone, PartialEq)]
pub(crate) struct TextTable {
    /// Values per data line (all lines have the same count).
    pub columns: usize,
    /// Number of data lines.
    pub rows: usize,
    /// `rows * columns` values, row-major; NaN where the file has an empty field or a NaN token.
    pub values: Vec<f64>,
    /// Comment lines (the text after `#` or `%`) and non-numeric lines before the first data
    /// line, in file order, trimmed.
    pub header: Vec<String>,
}

/// What the first few kilobytes of a file look like, for the cheap detectors.
#[derive(Debug, Clone, Default, PartialEq)]
pub(crate) struct Sniff {
    /// Comment lines (text after the `#` or `%`), trimmed.
    pub comments: Vec<String>,
    /// For every data line in the window: its number of values.
    pub numeric_line_lengths: Vec<usize>,
    /// Lines that are neither comments, blank nor numbers.
    pub other_lines: usize,
}

impl Sniff {
    /// The common number of values of the data lines, when there is at least one and all agree.
    pub fn uniform_columns(&self) -> Option<usize> {
        let first = *self.numeric_line_lengths.first()?;
        self.numeric_line_lengths
            .iter()
            .all(|&n| n == first)
            .then_some(first)
    }
}

/// Iterates over lines without their line terminator, after a UTF-8 byte-order mark.
fn lines(bytes: &[u8]) -> impl Iterator<Item = &[u8]> {
    let bytes = bytes.strip_prefix(b"\xef\xbb\xbf").unwrap_or(bytes);
    bytes
        .split(|&b| b == b'\n')
        .map(|line| line.strip_suffix(b"\r").unwrap_or(line))
}

fn trim(line: &[u8]) -> &[u8] {
    let start = line
        .iter()
        .position(|b| !b.is_ascii_whitespace())
        .unwrap_or(line.len());
    let end = line
        .iter()
        .rposition(|b| !b.is_ascii_whitespace())
        .map_or(start, |p| p + 1);
    line.get(start..end).unwrap_or(&[])
}

/// The text of a comment line (after its `#` or `%`), or `None` when the line is no comment.
fn comment_text(trimmed: &[u8]) -> Option<String> {
    let rest = trimmed
        .strip_prefix(b"#")
        .or_else(|| trimmed.strip_prefix(b"%"))?;
    Some(String::from_utf8_lossy(rest).trim().to_string())
}

/// Whether a data line could hold numbers only (digits, signs, separators, exponents, NaN/inf).
fn looks_numeric(trimmed: &[u8]) -> bool {
    trimmed.iter().all(|&b| {
        b.is_ascii_digit()
            || b.is_ascii_whitespace()
            || matches!(
                b,
                b'.' | b','
                    | b';'
                    | b'+'
                    | b'-'
                    | b'e'
                    | b'E'
                    | b'n'
                    | b'N'
                    | b'a'
                    | b'A'
                    | b'i'
                    | b'I'
                    | b'f'
                    | b'F'
            )
    })
}

/// Decides whether commas in the data lines are decimal separators (see the module docs): no
/// `.` in the data, every comma between two digits, at most one comma per blank-separated field,
/// and every line with a comma split into several fields by blanks or semicolons.
fn uses_decimal_comma<'a>(data_lines: impl Iterator<Item = &'a [u8]>) -> bool {
    let mut any_comma = false;
    for line in data_lines {
        if line.contains(&b'.') {
            return false;
        }
        if !line.contains(&b',') {
            continue;
        }
        any_comma = true;
        for (k, &b) in line.iter().enumerate() {
            if b == b',' {
                let before = k.checked_sub(1).and_then(|p| line.get(p));
                let after = line.get(k + 1);
                if !(before.is_some_and(u8::is_ascii_digit)
                    && after.is_some_and(u8::is_ascii_digit))
                {
                    return false;
                }
            }
        }
        let mut fields = line
            .split(|&b| b.is_ascii_whitespace() || b == b';')
            .filter(|field| !field.is_empty());
        let mut count = 0;
        if fields.any(|field| {
            count += 1;
            field.iter().filter(|&&b| b == b',').count() > 1
        }) {
            return false;
        }
        if count < 2 {
            return false;
        }
    }
    any_comma
}

/// Parses one number; `None` when the token is no number.
pub(crate) fn parse_number(token: &str) -> Option<f64> {
    if let Ok(value) = token.parse::<f64>() {
        return Some(value);
    }
    match token.to_ascii_lowercase().as_str() {
        "nan" | "-nan" | "+nan" | "-1.#ind" | "1.#qnan" | "-1.#qnan" => Some(f64::NAN),
        _ => None,
    }
}

/// Splits a data line into values appended to `out`. Returns the offending token on failure.
fn split_line(line: &[u8], decimal_comma: bool, out: &mut Vec<f64>) -> Result<(), String> {
    let text = String::from_utf8_lossy(line);
    let hard: &[char] = if decimal_comma { &[';'] } else { &[',', ';'] };
    let pieces: Vec<&str> = text.split(hard).collect();
    let has_hard_separator = pieces.len() > 1;
    let last = pieces.len().saturating_sub(1);
    let mut buffer = String::new();
    for (k, piece) in pieces.iter().enumerate() {
        let piece = piece.trim();
        if piece.is_empty() {
            // "1,,3" has a masked point; a separator closing the line ("1,2,") does not.
            if has_hard_separator && k != last {
                out.push(f64::NAN);
            }
            continue;
        }
        for token in piece.split_ascii_whitespace() {
            let token = if decimal_comma && token.contains(',') {
                buffer.clear();
                buffer.extend(token.chars().map(|c| if c == ',' { '.' } else { c }));
                buffer.as_str()
            } else {
                token
            };
            match parse_number(token) {
                Some(value) => out.push(value),
                None => return Err(token.chars().take(40).collect()),
            }
        }
    }
    Ok(())
}

/// Looks at the complete lines of the first [`SNIFF_BYTES`] bytes.
pub(crate) fn sniff(bytes: &[u8]) -> Sniff {
    let window = if bytes.len() > SNIFF_BYTES {
        let head = bytes.get(..SNIFF_BYTES).unwrap_or(bytes);
        // Drop the last, probably cut, line.
        match head.iter().rposition(|&b| b == b'\n') {
            Some(p) => head.get(..p).unwrap_or(head),
            None => head,
        }
    } else {
        bytes
    };
    if window.contains(&0) {
        return Sniff {
            other_lines: 1,
            ..Sniff::default()
        };
    }
    let data_lines = lines(window)
        .map(trim)
        .filter(|l| !l.is_empty() && comment_text(l).is_none() && looks_numeric(l));
    let decimal_comma = uses_decimal_comma(data_lines);
    let mut sniff = Sniff::default();
    let mut values = Vec::new();
    for line in lines(window).map(trim) {
        if line.is_empty() {
            continue;
        }
        if let Some(comment) = comment_text(line) {
            sniff.comments.push(comment);
            continue;
        }
        values.clear();
        match split_line(line, decimal_comma, &mut values) {
            Ok(()) if !values.is_empty() => sniff.numeric_line_lengths.push(values.len()),
            _ => sniff.other_lines += 1,
        }
    }
    sniff
}

/// Reads the whole file as a table of equally long rows.
///
/// Non-numeric lines before the first data line are kept as header; after it, a non-numeric line
/// or a row of another length is an error. More than `max_values` values is `TooLarge`.
pub(crate) fn parse_table(
    bytes: &[u8],
    format: &'static str,
    max_values: u64,
) -> Result<TextTable, FormatError> {
    if bytes.contains(&0) {
        return Err(FormatError::corrupt(
            format,
            "the file holds NUL bytes, so it is no text file",
        ));
    }
    let data_lines = lines(bytes)
        .map(trim)
        .filter(|l| !l.is_empty() && comment_text(l).is_none() && looks_numeric(l));
    let decimal_comma = uses_decimal_comma(data_lines);
    let mut header = Vec::new();
    let mut values: Vec<f64> = Vec::new();
    let mut columns: Option<(usize, usize)> = None; // (count, line number)
    let mut rows = 0usize;
    for (index, line) in lines(bytes).enumerate() {
        let line_number = index + 1;
        let line = trim(line);
        if line.is_empty() {
            continue;
        }
        if let Some(comment) = comment_text(line) {
            header.push(comment);
            continue;
        }
        let before = values.len();
        if let Err(token) = split_line(line, decimal_comma, &mut values) {
            values.truncate(before);
            if rows == 0 {
                header.push(String::from_utf8_lossy(line).trim().to_string());
                continue;
            }
            return Err(FormatError::corrupt(
                format,
                format!("line {line_number}: \"{token}\" is not a number"),
            ));
        }
        let count = values.len() - before;
        if count == 0 {
            continue;
        }
        match columns {
            None => columns = Some((count, line_number)),
            Some((expected, first_line)) if expected != count => {
                return Err(FormatError::corrupt(
                    format,
                    format!(
                        "line {line_number} has {count} values but line {first_line} has {expected}: all rows must have the same length"
                    ),
                ));
            }
            Some(_) => {}
        }
        rows += 1;
        if values.len() as u64 > max_values {
            let line_count = bytes.iter().filter(|&&b| b == b'\n').count() as u64 + 1;
            return Err(FormatError::TooLarge {
                format,
                nx: count as u64,
                ny: line_count.max(rows as u64),
                limit: max_values,
            });
        }
    }
    let Some((columns, _)) = columns else {
        return Err(FormatError::corrupt(
            format,
            "the file holds no line of numbers",
        ));
    };
    Ok(TextTable {
        columns,
        rows,
        values,
        header,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn splits_on_blanks_commas_and_semicolons() {
        let t = parse_table(b"# c\n1 2 3\n4,5,6\r\n7;8;9\n", "T", 100).unwrap();
        assert_eq!((t.columns, t.rows), (3, 3));
        assert_eq!(t.values, vec![1., 2., 3., 4., 5., 6., 7., 8., 9.]);
        assert_eq!(t.header, vec!["c".to_string()]);
    }

    #[test]
    fn empty_fields_and_nan_are_masked() {
        let t = parse_table(b"1,,3\nnan,NaN,-nan\n1,2,3,\n", "T", 100).unwrap();
        assert_eq!(t.columns, 3);
        assert!(t.values[1].is_nan());
        assert!(t.values[3..6].iter().all(|v| v.is_nan()));
        assert_eq!(&t.values[6..], &[1., 2., 3.]);
    }

    #[test]
    fn decimal_commas_are_recognised() {
        let t = parse_table(b"1,5\t2,25\n-3,0 4\n", "T", 100).unwrap();
        assert_eq!(t.values, vec![1.5, 2.25, -3.0, 4.0]);
        // With dots in the file, commas separate.
        let t = parse_table(b"1.5,2\n3,4.5\n", "T", 100).unwrap();
        assert_eq!(t.values, vec![1.5, 2.0, 3.0, 4.5]);
    }

    #[test]
    fn unequal_rows_and_junk_are_errors() {
        let e = parse_table(b"1 2 3\n4 5\n", "T", 100).unwrap_err();
        assert!(e.to_string().contains("line 2 has 2 values"), "{e}");
        let e = parse_table(b"1 2\n3 x\n", "T", 100).unwrap_err();
        assert!(e.to_string().contains("\"x\""), "{e}");
        assert!(matches!(
            parse_table(b"1 2\n3 4\n5 6\n", "T", 5),
            Err(FormatError::TooLarge { .. })
        ));
        assert!(parse_table(b"# only a comment\n", "T", 5).is_err());
    }

    #[test]
    fn header_lines_before_data_are_kept() {
        let t = parse_table(b"x y z\n0 0 1\n", "T", 100).unwrap();
        assert_eq!(t.header, vec!["x y z".to_string()]);
        assert_eq!(t.rows, 1);
    }

    #[test]
    fn sniff_reads_only_the_window() {
        let mut text = b"# Width: 1 um\n".to_vec();
        for _ in 0..2000 {
            text.extend_from_slice(b"1 2 3\n");
        }
        let s = sniff(&text);
        assert_eq!(s.comments, vec!["Width: 1 um".to_string()]);
        assert_eq!(s.uniform_columns(), Some(3));
        assert!(s.numeric_line_lengths.len() < 700);
        assert_eq!(s.other_lines, 0);
    }
}
