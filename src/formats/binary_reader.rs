use super::FormatError;

/// A bounds-checked little/big-endian reader over a byte slice: every read past the end is a
/// `FormatError::Truncated`, never a panic.
#[derive(Debug, Clone)]
pub struct BinaryReader<'a> {
    bytes: &'a [u8],
    position: usize,
    format: &'static str,
}

macro_rules! read_number {
    ($le:ident, $be:ident, $t:ty) => {
        /// Reads a little-endian number.
        pub fn $le(&mut self) -> Result<$t, FormatError> {
            let b = self.take(std::mem::size_of::<$t>())?;
            let mut a = [0u8; std::mem::size_of::<$t>()];
            a.copy_from_slice(b);
            Ok(<$t>::from_le_bytes(a))
        }
        /// Reads a big-endian number.
        pub fn $be(&mut self) -> Result<$t, FormatError> {
            let b = self.take(std::mem::size_of::<$t>())?;
            let mut a = [0u8; std::mem::size_of::<$t>()];
            a.copy_from_slice(b);
            Ok(<$t>::from_be_bytes(a))
        }
    };
}

impl<'a> BinaryReader<'a> {
    /// A reader at offset 0; `format` names the format in error messages.
    pub fn new(bytes: &'a [u8], format: &'static str) -> Self {
        Self {
            bytes,
            position: 0,
            format,
        }
    }
    /// Current offset.
    pub fn position(&self) -> usize {
        self.position
    }
    /// Bytes left after the current offset.
    pub fn remaining(&self) -> usize {
        self.bytes.len() - self.position
    }
    /// Moves to an absolute offset (which may equal the length).
    pub fn seek(&mut self, position: usize) -> Result<(), FormatError> {
        if position > self.bytes.len() {
            return Err(FormatError::truncated(
                self.format,
                format!(
                    "offset {position} is past the end of the {}-byte file",
                    self.bytes.len()
                ),
            ));
        }
        self.position = position;
        Ok(())
    }
    /// Skips `n` bytes.
    pub fn skip(&mut self, n: usize) -> Result<(), FormatError> {
        self.take(n).map(|_| ())
    }
    /// The next `n` bytes.
    pub fn take(&mut self, n: usize) -> Result<&'a [u8], FormatError> {
        let end = self
            .position
            .checked_add(n)
            .filter(|&e| e <= self.bytes.len())
            .ok_or_else(|| {
                FormatError::truncated(
                    self.format,
                    format!(
                        "needed {n} bytes at offset {}, only {} left",
                        self.position,
                        self.remaining()
                    ),
                )
            })?;
        let out = &self.bytes[self.position..end];
        self.position = end;
        Ok(out)
    }
    /// Reads one byte.
    pub fn u8(&mut self) -> Result<u8, FormatError> {
        Ok(self.take(1)?[0])
    }
    read_number!(u16_le, u16_be, u16);
    read_number!(i16_le, i16_be, i16);
    read_number!(u32_le, u32_be, u32);
    read_number!(i32_le, i32_be, i32);
    read_number!(u64_le, u64_be, u64);
    read_number!(i64_le, i64_be, i64);
    read_number!(f32_le, f32_be, f32);
    read_number!(f64_le, f64_be, f64);

    /// Reads a NUL-terminated string (the NUL is consumed), lossily decoded as UTF-8.
    pub fn c_string(&mut self) -> Result<String, FormatError> {
        let rest = &self.bytes[self.position..];
        let len = rest.iter().position(|&b| b == 0).ok_or_else(|| {
            FormatError::truncated(self.format, "a string runs to the end of the file")
        })?;
        let s = String::from_utf8_lossy(&rest[..len]).into_owned();
        self.position += len + 1;
        Ok(s)
    }
    /// Reads a fixed-size text field, cut at the first NUL and trimmed of spaces.
    pub fn fixed_string(&mut self, n: usize) -> Result<String, FormatError> {
        let b = self.take(n)?;
        let b = &b[..b.iter().position(|&c| c == 0).unwrap_or(b.len())];
        Ok(String::from_utf8_lossy(b).trim().to_string())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn reads_and_reports_truncation() {
        let bytes = [1u8, 0, 0, 0, 0x3f, 0x80, 0, 0, b'a', b'b', 0];
        let mut r = BinaryReader::new(&bytes, "TEST");
        assert_eq!(r.u32_le().unwrap(), 1);
        assert_eq!(r.f32_be().unwrap(), 1.0);
        assert_eq!(r.c_string().unwrap(), "ab");
        assert!(matches!(r.u8(), Err(FormatError::Truncated { .. })));
        assert!(r.seek(100).is_err());
        assert!(r.take(usize::MAX).is_err());
    }
}
