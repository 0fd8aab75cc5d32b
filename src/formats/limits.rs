use super::FormatError;

/// Limits for untrusted input, checked before any allocation (like the `image` crate's `Limits`).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Limits {
    /// Largest number of grid points a reader accepts (each costs 8 bytes as f64).
    pub max_points: u64,
    /// Largest decompressed size of one member of an archive or compressed block, in bytes.
    pub max_decompressed_bytes: u64,
}

impl Default for Limits {
    fn default() -> Self {
        Limits {
            // 64 Mi points = 512 MiB of f64: 50 times the paper's 1280 x 1024 maps.
            max_points: 64 * 1024 * 1024,
            max_decompressed_bytes: 1 << 30,
        }
    }
}

impl Limits {
    /// Checks `nx x ny` against the limit and returns the point count. Zero dimensions are corrupt.
    pub fn check_grid(&self, format: &'static str, nx: u64, ny: u64) -> Result<usize, FormatError> {
        if nx == 0 || ny == 0 {
            return Err(FormatError::corrupt(
                format,
                format!("the header declares a {nx} x {ny} grid"),
            ));
        }
        match nx.checked_mul(ny) {
            Some(n) if n <= self.max_points => Ok(n as usize),
            _ => Err(FormatError::TooLarge {
                format,
                nx,
                ny,
                limit: self.max_points,
            }),
        }
    }
}
