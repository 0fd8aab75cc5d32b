//! MD5 (RFC 1321), the digest ISO 25178-72 uses for the X3P members: one stream at a time, or
//! several streams at once, one per SIMD lane.
//!
//! MD5 is one chain of dependent steps, so a single stream runs at about 5 cycles a byte however
//! wide the CPU is: for a map of 1280 x 1024 float64 heights it costs as much as inflating them.
//! Several maps read on one thread are therefore hashed together ([`Md5::update_together`]): the
//! same step for eight streams is one vector instruction, and on a CPU with AVX-512 eight streams
//! cost about three times what one does (figures in docs/performance.md). The RFC's compression
//! function is written once over arrays of lanes and compiled for the scalar, AVX2 and AVX-512
//! cases; the results are the same bits whichever runs.

/// The per-step left rotations (RFC 1321, section 3.4).
const SHIFTS: [u32; 64] = [
    7, 12, 17, 22, 7, 12, 17, 22, 7, 12, 17, 22, 7, 12, 17, 22, 5, 9, 14, 20, 5, 9, 14, 20, 5, 9,
    14, 20, 5, 9, 14, 20, 4, 11, 16, 23, 4, 11, 16, 23, 4, 11, 16, 23, 4, 11, 16, 23, 6, 10, 15,
    21, 6, 10, 15, 21, 6, 10, 15, 21, 6, 10, 15, 21,
];

/// The per-step constants, floor(2^32 |sin(i + 1)|) (RFC 1321, section 3.4).
const SINES: [u32; 64] = [
    0xd76aa478, 0xe8c7b756, 0x242070db, 0xc1bdceee, 0xf57c0faf, 0x4787c62a, 0xa8304613, 0xfd469501,
    0x698098d8, 0x8b44f7af, 0xffff5bb1, 0x895cd7be, 0x6b901122, 0xfd987193, 0xa679438e, 0x49b40821,
    0xf61e2562, 0xc040b340, 0x265e5a51, 0xe9b6c7aa, 0xd62f105d, 0x02441453, 0xd8a1e681, 0xe7d3fbc8,
    0x21e1cde6, 0xc33707d6, 0xf4d50d87, 0x455a14ed, 0xa9e3e905, 0xfcefa3f8, 0x676f02d9, 0x8d2a4c8a,
    0xfffa3942, 0x8771f681, 0x6d9d6122, 0xfde5380c, 0xa4beea44, 0x4bdecfa9, 0xf6bb4b60, 0xbebfbc70,
    0x289b7ec6, 0xeaa127fa, 0xd4ef3085, 0x04881d05, 0xd9d4d039, 0xe6db99e5, 0x1fa27cf8, 0xc4ac5665,
    0xf4292244, 0x432aff97, 0xab9423a7, 0xfc93a039, 0x655b59c3, 0x8f0ccc92, 0xffeff47d, 0x85845dd1,
    0x6fa87e4f, 0xfe2ce6e0, 0xa3014314, 0x4e0811a1, 0xf7537e82, 0xbd3af235, 0x2ad7d2bb, 0xeb86d391,
];

/// The initial chaining value (RFC 1321, section 3.3).
const INITIAL: [u32; 4] = [0x67452301, 0xefcdab89, 0x98badcfe, 0x10325476];

/// Streams hashed together by one call of the lane compression.
const LANES: usize = 8;

/// A running MD5 digest: [`Md5::update`] with the content in pieces, then [`Md5::finalize`].
#[derive(Clone)]
pub(crate) struct Md5 {
    state: [u32; 4],
    /// Bytes hashed so far, the buffered ones included.
    length: u64,
    /// The start of a block not yet complete: `buffer[..buffered]`.
    buffer: [u8; 64],
    buffered: usize,
}

impl Default for Md5 {
    fn default() -> Self {
        Self::new()
    }
}

impl Md5 {
    pub fn new() -> Self {
        Self {
            state: INITIAL,
            length: 0,
            buffer: [0; 64],
            buffered: 0,
        }
    }

    /// The digest of `bytes`.
    pub fn digest(bytes: &[u8]) -> [u8; 16] {
        let mut hash = Self::new();
        hash.update(bytes);
        hash.finalize()
    }

    /// Hashes the next piece of the content.
    pub fn update(&mut self, mut bytes: &[u8]) {
        self.length = self.length.wrapping_add(bytes.len() as u64);
        if self.buffered > 0 {
            // Complete the block the last piece left open.
            let taken = (64 - self.buffered).min(bytes.len());
            self.buffer[self.buffered..self.buffered + taken].copy_from_slice(&bytes[..taken]);
            self.buffered += taken;
            bytes = &bytes[taken..];
            if self.buffered < 64 {
                return;
            }
            let block = self.buffer;
            compress_one(&mut self.state, &block);
            self.buffered = 0;
        }
        let whole = bytes.len() / 64 * 64;
        compress_one(&mut self.state, &bytes[..whole]);
        let rest = &bytes[whole..];
        self.buffer[..rest.len()].copy_from_slice(rest);
        self.buffered = rest.len();
    }

    /// The digest of everything hashed: the content padded with a 1 bit, zeros and its length in
    /// bits (RFC 1321, sections 3.1, 3.2 and 3.5).
    pub fn finalize(mut self) -> [u8; 16] {
        let bits = self.length.wrapping_mul(8);
        let padding = if self.buffered < 56 {
            56 - self.buffered
        } else {
            120 - self.buffered
        };
        let mut tail = [0u8; 72];
        tail[0] = 0x80;
        tail[padding..padding + 8].copy_from_slice(&bits.to_le_bytes());
        let length = self.length;
        self.update(&tail[..padding + 8]);
        debug_assert_eq!(self.buffered, 0);
        self.length = length;
        let mut digest = [0u8; 16];
        for (bytes, word) in digest.chunks_exact_mut(4).zip(self.state) {
            bytes.copy_from_slice(&word.to_le_bytes());
        }
        digest
    }

    /// Hashes `pieces[k]` into `hashers[k]` for every `k`: the same digests as `update` on each in
    /// turn, faster for several streams. Streams at a block boundary whose pieces have the same
    /// length, a whole number of blocks (the full pieces of streams read in step), are hashed in
    /// lanes when enough of them share a compression to pay for it; the others one by one.
    pub fn update_together(hashers: &mut [&mut Md5], pieces: &[&[u8]]) {
        assert_eq!(hashers.len(), pieces.len(), "one piece per stream");
        let aligned: Vec<bool> = (0..pieces.len())
            .map(|k| hashers[k].buffered == 0 && pieces[k].len().is_multiple_of(64))
            .collect();
        let common = (0..pieces.len())
            .filter(|&k| aligned[k])
            .map(|k| pieces[k].len())
            .max()
            .unwrap_or(0);
        let mut in_step: Vec<usize> = Vec::with_capacity(pieces.len());
        for k in 0..pieces.len() {
            if aligned[k] && pieces[k].len() == common {
                in_step.push(k);
            } else {
                hashers[k].update(pieces[k]);
            }
        }
        let worth = lanes_worth();
        for group in in_step.chunks(LANES) {
            if group.len() < worth {
                for &k in group {
                    hashers[k].update(pieces[k]);
                }
                continue;
            }
            // Unused lanes repeat the first stream; their results are dropped.
            let mut state = [[0u32; LANES]; 4];
            let mut inputs = [pieces[group[0]]; LANES];
            for lane in 0..LANES {
                let k = group[lane.min(group.len() - 1)];
                for (word, value) in state.iter_mut().zip(hashers[k].state) {
                    word[lane] = value;
                }
                inputs[lane] = pieces[k];
            }
            compress_lanes(&mut state, &inputs);
            for (lane, &k) in group.iter().enumerate() {
                for (value, word) in hashers[k].state.iter_mut().zip(&state) {
                    *value = word[lane];
                }
                hashers[k].length = hashers[k].length.wrapping_add(common as u64);
            }
        }
    }
}

/// The fewest streams for which one lane compression is cheaper than hashing them one by one
/// (`usize::MAX`: never). Measured for 10 MB streams on a 2-core AMD EPYC (Zen 4): one stream at
/// about 830 MB/s, eight in AVX-512 lanes at 2 400 MB/s in all, eight in AVX2 lanes (which rotate
/// with two shifts and an or) at 1 500 MB/s.
fn lanes_worth() -> usize {
    #[cfg(target_arch = "x86_64")]
    {
        if std::is_x86_feature_detected!("avx512f") && std::is_x86_feature_detected!("avx512vl") {
            return 3;
        }
        if std::is_x86_feature_detected!("avx2") {
            return 5;
        }
    }
    usize::MAX
}

/// Compresses the whole blocks of `bytes` (a multiple of 64 bytes) into `state`.
fn compress_one(state: &mut [u32; 4], bytes: &[u8]) {
    let mut lanes = state.map(|word| [word]);
    compress_blocks::<1>(&mut lanes, &[bytes]);
    *state = lanes.map(|[word]| word);
}

/// Compresses eight streams of the same length, a multiple of 64 bytes, in lanes, with the widest
/// vectors the CPU has.
fn compress_lanes(state: &mut [[u32; LANES]; 4], inputs: &[&[u8]; LANES]) {
    #[cfg(target_arch = "x86_64")]
    {
        if std::is_x86_feature_detected!("avx512f") && std::is_x86_feature_detected!("avx512vl") {
            // SAFETY: the CPU has the features the function is compiled for.
            unsafe { compress_lanes_avx512(state, inputs) };
            return;
        }
        if std::is_x86_feature_detected!("avx2") {
            // SAFETY: as above.
            unsafe { compress_lanes_avx2(state, inputs) };
            return;
        }
    }
    compress_blocks::<LANES>(state, inputs);
}

#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx512f,avx512vl")]
unsafe fn compress_lanes_avx512(state: &mut [[u32; LANES]; 4], inputs: &[&[u8]; LANES]) {
    compress_blocks::<LANES>(state, inputs);
}

#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2")]
unsafe fn compress_lanes_avx2(state: &mut [[u32; LANES]; 4], inputs: &[&[u8]; LANES]) {
    compress_blocks::<LANES>(state, inputs);
}

/// Compresses the blocks of `L` streams of the same length (a multiple of 64 bytes), lane `l`
/// of every state word being stream `l`'s.
#[inline(always)]
fn compress_blocks<const L: usize>(state: &mut [[u32; L]; 4], inputs: &[&[u8]; L]) {
    let length = inputs[0].len();
    assert!(
        length.is_multiple_of(64) && inputs.iter().all(|input| input.len() == length),
        "whole blocks of the same length"
    );
    for block in 0..length / 64 {
        let start = 64 * block;
        let blocks: [&[u8; 64]; L] = std::array::from_fn(|lane| {
            inputs[lane][start..start + 64]
                .try_into()
                .expect("a slice of 64 bytes")
        });
        let mut words = [[0u32; L]; 16];
        for (lane, block) in blocks.iter().enumerate() {
            for (w, word) in words.iter_mut().enumerate() {
                let bytes = &block[4 * w..4 * w + 4];
                word[lane] = u32::from_le_bytes([bytes[0], bytes[1], bytes[2], bytes[3]]);
            }
        }
        compress_block(state, &words);
    }
}

/// One block of each lane: the RFC's four rounds of sixteen steps (section 3.4), then the chaining
/// value added back. Each round is its own loop so that the compiler unrolls it with constant
/// rotations.
#[inline(always)]
fn compress_block<const L: usize>(state: &mut [[u32; L]; 4], words: &[[u32; L]; 16]) {
    // The constants are read from memory: as immediates, the scalar steps ran about 20 % slower.
    let sines = std::hint::black_box(&SINES);
    let [mut a, mut b, mut c, mut d] = *state;
    // The steps `$steps`, with the round function `$mix` of (b, c, d) and the message word
    // `$word` of the step.
    macro_rules! round {
        ($steps:expr, $mix:expr, $word:expr) => {
            for step in $steps {
                let word: usize = $word(step);
                let mut mixed = [0u32; L];
                for l in 0..L {
                    mixed[l] = $mix(b[l], c[l], d[l]);
                }
                let mut next = [0u32; L];
                for l in 0..L {
                    next[l] = b[l].wrapping_add(
                        a[l].wrapping_add(mixed[l])
                            .wrapping_add(sines[step])
                            .wrapping_add(words[word][l])
                            .rotate_left(SHIFTS[step]),
                    );
                }
                a = d;
                d = c;
                c = b;
                b = next;
            }
        };
    }
    round!(
        0..16,
        |b: u32, c: u32, d: u32| (b & c) | (!b & d),
        |s: usize| s
    );
    round!(
        16..32,
        |b: u32, c: u32, d: u32| (d & b) | (!d & c),
        |s: usize| (5 * s + 1) % 16
    );
    round!(32..48, |b: u32, c: u32, d: u32| b ^ c ^ d, |s: usize| (3
        * s
        + 5)
        % 16);
    round!(48..64, |b: u32, c: u32, d: u32| c ^ (b | !d), |s: usize| (7
        * s)
        % 16);
    for (word, value) in state.iter_mut().zip([a, b, c, d]) {
        for l in 0..L {
            word[l] = word[l].wrapping_add(value[l]);
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn hex(digest: [u8; 16]) -> String {
        digest.iter().map(|b| format!("{b:02x}")).collect()
    }

    #[test]
    fn rfc_1321_test_suite() {
        // RFC 1321, appendix A.5.
        let suite = [
            ("", "d41d8cd98f00b204e9800998ecf8427e"),
            ("a", "0cc175b9c0f1b6a831c399e269772661"),
            ("abc", "900150983cd24fb0d6963f7d28e17f72"),
            ("message digest", "f96b697d7cb7938d525a2f31aaf161d0"),
            (
                "abcdefghijklmnopqrstuvwxyz",
                "c3fcd3d76192e4007dfb496cca67e13b",
            ),
            (
                "ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz0123456789",
                "d174ab98d277d9f5a5611c2c9f419d9f",
            ),
            (
                "12345678901234567890123456789012345678901234567890123456789012345678901234567890",
                "57edf4a22be3c955ac49da2e2107b67a",
            ),
        ];
        for (text, digest) in suite {
            assert_eq!(hex(Md5::digest(text.as_bytes())), digest, "{text:?}");
        }
    }

    /// Content with no short period, so that a lane reading another lane's bytes is seen.
    fn content(length: usize, seed: u32) -> Vec<u8> {
        let mut x = seed.wrapping_mul(0x9e37_79b9) | 1;
        (0..length)
            .map(|_| {
                x ^= x << 13;
                x ^= x >> 17;
                x ^= x << 5;
                (x >> 24) as u8
            })
            .collect()
    }

    #[test]
    fn lengths_around_the_padding_boundaries_match_the_reference_crate() {
        use md5_reference::{Digest, Md5 as Reference};
        for length in [
            0, 1, 55, 56, 57, 63, 64, 65, 119, 120, 127, 128, 129, 1000, 4096,
        ] {
            let bytes = content(length, length as u32);
            let expected: [u8; 16] = Reference::digest(&bytes).into();
            assert_eq!(Md5::digest(&bytes), expected, "length {length}");
        }
    }

    #[test]
    fn pieces_of_any_size_give_the_digest_of_the_whole() {
        let bytes = content(10_000, 7);
        let whole = Md5::digest(&bytes);
        for piece in [1, 3, 63, 64, 65, 640, 9_999] {
            let mut hash = Md5::new();
            bytes.chunks(piece).for_each(|p| hash.update(p));
            assert_eq!(hash.finalize(), whole, "pieces of {piece}");
        }
    }

    #[test]
    fn streams_hashed_together_give_their_own_digests() {
        // Up to two groups of lanes and a remainder, with streams cut in the same pieces (hashed
        // in lanes) and some that are not (an odd first piece, a shorter last one): each digest
        // must be its stream's alone, whatever the CPU chose to run.
        for streams in [1, 2, 3, 4, 5, 8, 9, 13, 17] {
            let contents: Vec<Vec<u8>> = (0..streams)
                .map(|k| {
                    content(
                        3 * 4096 + 64 * k + if k % 4 == 3 { 13 } else { 0 },
                        k as u32,
                    )
                })
                .collect();
            let mut hashers: Vec<Md5> = (0..streams).map(|_| Md5::new()).collect();
            let mut offsets = vec![0usize; streams];
            // An odd first piece puts every third stream off a block boundary for the rest of its
            // content: enough of them to fill lanes, were they taken for aligned ones.
            let first: Vec<usize> = (0..streams)
                .map(|k| if k % 3 == 2 { 7 } else { 4096 })
                .collect();
            let mut round = 0;
            while offsets.iter().zip(&contents).any(|(&o, c)| o < c.len()) {
                let pieces: Vec<&[u8]> = contents
                    .iter()
                    .zip(&offsets)
                    .enumerate()
                    .map(|(k, (c, &o))| {
                        let wanted = if round == 0 { first[k] } else { 4096 };
                        &c[o.min(c.len())..(o + wanted).min(c.len())]
                    })
                    .collect();
                let mut borrowed: Vec<&mut Md5> = hashers.iter_mut().collect();
                Md5::update_together(&mut borrowed, &pieces);
                for (offset, piece) in offsets.iter_mut().zip(&pieces) {
                    *offset += piece.len();
                }
                round += 1;
            }
            for (k, (hash, bytes)) in hashers.into_iter().zip(&contents).enumerate() {
                assert_eq!(
                    hash.finalize(),
                    Md5::digest(bytes),
                    "{streams} streams, stream {k}"
                );
            }
        }
    }

    #[test]
    fn every_compiled_lane_function_gives_the_scalar_bits() {
        let contents: Vec<Vec<u8>> = (0..LANES)
            .map(|k| content(64 * 37, k as u32 + 11))
            .collect();
        let inputs: [&[u8]; LANES] = std::array::from_fn(|k| contents[k].as_slice());
        let mut expected = [[0u32; LANES]; 4];
        for (lane, input) in inputs.iter().enumerate() {
            let mut state = INITIAL;
            compress_one(&mut state, input);
            for (word, value) in expected.iter_mut().zip(state) {
                word[lane] = value;
            }
        }
        let start = INITIAL.map(|word| [word; LANES]);
        let mut portable = start;
        compress_blocks::<LANES>(&mut portable, &inputs);
        assert_eq!(portable, expected);
        #[cfg(target_arch = "x86_64")]
        {
            if std::is_x86_feature_detected!("avx2") {
                let mut state = start;
                // SAFETY: the CPU has AVX2.
                unsafe { compress_lanes_avx2(&mut state, &inputs) };
                assert_eq!(state, expected, "AVX2");
            }
            if std::is_x86_feature_detected!("avx512f") && std::is_x86_feature_detected!("avx512vl")
            {
                let mut state = start;
                // SAFETY: the CPU has AVX-512F and VL.
                unsafe { compress_lanes_avx512(&mut state, &inputs) };
                assert_eq!(state, expected, "AVX-512");
            }
        }
    }
}
