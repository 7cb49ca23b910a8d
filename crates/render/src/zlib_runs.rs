//! A fast zlib encoder for EXR blocks: repetitions of period 1 or 2 (the NaN sky outside the horizon
//! after OpenEXR's ZIP preprocessing alternates two bytes) become distance-2 matches in
//! fixed-Huffman blocks, everything else is stored.
//!
//! The sky's own f32 samples hardly compress under deflate (measured on a 2048 px map: deflate at
//! level 1 saves < 1 % of them, level 4 ~ 4 %, at 5-15 times the cost of this encoder), so the
//! encoder spends no time searching for matches in them: its output is a valid zlib stream (RFC
//! 1950) of deflate blocks (RFC 1951 sec. 3.2.4 stored, sec. 3.2.6 fixed Huffman) that any
//! inflater reads.
//!
//! In use again since issue 17 (it was replaced by `flate2` at its fastest level in between):
//! deflate at level 1 of the `flate2` crate's default backend took ~0.6 CPU s of the 2048 px
//! render's ~2.2 (`skypol bench --figure render.exr`) for a file 1.4 % smaller.

/// Shortest repetition worth a block switch (a stored block header costs 5 bytes).
const MIN_RUN: usize = 32;
/// Largest stored block (RFC 1951 sec. 3.2.4: LEN is 16 bits).
const MAX_STORED: usize = 65_535;
/// Base lengths of the length symbols 257..=285 (RFC 1951 sec. 3.2.5).
const LENGTH_BASE: [u16; 29] = [
    3, 4, 5, 6, 7, 8, 9, 10, 11, 13, 15, 17, 19, 23, 27, 31, 35, 43, 51, 59, 67, 83, 99, 115, 131, 163, 195,
    227, 258,
];
/// Extra bits of the length symbols 257..=285.
const LENGTH_EXTRA: [u8; 29] =
    [0, 0, 0, 0, 0, 0, 0, 0, 1, 1, 1, 1, 2, 2, 2, 2, 3, 3, 3, 3, 4, 4, 4, 4, 5, 5, 5, 5, 0];

/// LSB-first bit writer (RFC 1951 sec. 3.1.1).
struct Bits<'a> {
    out: &'a mut Vec<u8>,
    acc: u64,
    n: u32,
}

impl Bits<'_> {
    /// Appends the `n` low bits of `v` (n <= 32).
    fn put(&mut self, v: u32, n: u32) {
        self.acc |= u64::from(v) << self.n;
        self.n += n;
        while self.n >= 8 {
            self.out.push(self.acc as u8);
            self.acc >>= 8;
            self.n -= 8;
        }
    }

    /// Appends a Huffman code of `n` bits (codes are sent most significant bit first).
    fn put_code(&mut self, code: u32, n: u32) {
        self.put(code.reverse_bits() >> (32 - n), n);
    }

    /// Pads to a byte boundary with zero bits.
    fn align(&mut self) {
        if self.n > 0 {
            self.put(0, 8 - self.n);
        }
    }
}

/// Stored blocks holding `data` (at least one block, the last one final if `last`).
fn stored(bits: &mut Bits<'_>, data: &[u8], last: bool) {
    let mut chunks = data.chunks(MAX_STORED).peekable();
    if chunks.peek().is_none() {
        if last {
            bits.put(1, 3);
            bits.align();
            bits.out.extend_from_slice(&[0, 0, 0xff, 0xff]);
        }
        return;
    }
    while let Some(c) = chunks.next() {
        let fin = last && chunks.peek().is_none();
        bits.put(u32::from(fin), 3); // BFINAL, BTYPE = 00
        bits.align();
        let len = c.len() as u16;
        bits.out.extend_from_slice(&len.to_le_bytes());
        bits.out.extend_from_slice(&(!len).to_le_bytes());
        bits.out.extend_from_slice(c);
    }
}

/// One match of `len` (3..=258) bytes at distance 2 in a fixed-Huffman block.
fn match_dist2(bits: &mut Bits<'_>, len: usize) {
    let i = LENGTH_BASE.iter().rposition(|&b| usize::from(b) <= len).unwrap_or(0);
    let sym = 257 + i as u32;
    // Fixed literal/length codes (RFC 1951 sec. 3.2.6): 256..=279 7 bits from 0, 280..=287 8 bits
    // from 0b1100_0000.
    if sym <= 279 {
        bits.put_code(sym - 256, 7)
    } else {
        bits.put_code(0b1100_0000 + sym - 280, 8)
    }
    let extra = u32::from(LENGTH_EXTRA[i]);
    if extra > 0 {
        bits.put((len - usize::from(LENGTH_BASE[i])) as u32, extra);
    }
    bits.put_code(1, 5); // distance code 1 = distance 2, no extra bits
}

/// A fixed-Huffman block copying `len` (>= 3) bytes at distance 2.
fn run_block(bits: &mut Bits<'_>, mut len: usize) {
    bits.put(0b010, 3); // BFINAL = 0, BTYPE = 01 (fixed Huffman)
    while len > 0 {
        // Chunks of 258, never leaving a remainder of 1 or 2 (shorter than a match).
        let m = if len >= 258 + 3 || len == 258 {
            258
        } else if len > 258 {
            len - 3
        } else {
            len
        };
        match_dist2(bits, m);
        len -= m;
    }
    bits.put_code(0, 7); // end of block (symbol 256)
}

/// True if `d[i] == d[i - 2]` for every `i` in `from..from + 8` (`from >= 2`, in bounds).
#[inline(always)]
fn word_repeats(d: &[u8], from: usize) -> bool {
    d[from..from + 8] == d[from - 2..from + 6]
}

/// Appends the zlib stream of `data` to `out`.
pub fn zlib_compress_runs(data: &[u8], out: &mut Vec<u8>) {
    out.extend_from_slice(&[0x78, 0x01]); // CM 8, 32 K window, FLEVEL 0; (0x7801 % 31 == 0)
    let mut bits = Bits { out, acc: 0, n: 0 };
    let n = data.len();
    let mut lit_start = 0;
    // Scan words at multiples of 8: a repetition of MIN_RUN >= 24 bytes holds a whole one.
    let mut w = 8;
    while w + 8 <= n {
        if !word_repeats(data, w) {
            w += 8;
            continue;
        }
        let mut start = w;
        while start > lit_start.max(2) && data[start - 1] == data[start - 3] {
            start -= 1;
        }
        let mut end = w + 8;
        while end + 8 <= n && word_repeats(data, end) {
            end += 8;
        }
        while end < n && data[end] == data[end - 2] {
            end += 1;
        }
        if end - start >= MIN_RUN {
            stored(&mut bits, &data[lit_start..start], false);
            run_block(&mut bits, end - start);
            lit_start = end;
        }
        w = end.next_multiple_of(8).max(w + 8);
    }
    stored(&mut bits, &data[lit_start..], true);
    bits.align();
    out.extend_from_slice(&adler32(data).to_be_bytes());
}

/// Adler-32 of `data` (RFC 1950 sec. 8.2: `s1 = 1 + sum of the bytes`, `s2 = sum of the s1 after
/// each byte`, both mod 65521; `s2 * 65536 + s1`). The sums are reduced every [`ADLER_NMAX`]
/// bytes, the most for which `s2` cannot overflow a `u32` (zlib's `NMAX`); inside a chunk, steps
/// of 16 bytes add `16 s1 + sum (16 - i) b_i` to `s2`, the same integer as 16 single steps.
pub(crate) fn adler32(data: &[u8]) -> u32 {
    const MOD: u32 = 65_521;
    let (mut a, mut b) = (1u32, 0u32);
    for chunk in data.chunks(ADLER_NMAX) {
        let mut blocks = chunk.chunks_exact(16);
        for blk in &mut blocks {
            let (mut sum, mut weighted) = (0u32, 0u32);
            for (i, &x) in blk.iter().enumerate() {
                sum += u32::from(x);
                weighted += (16 - i as u32) * u32::from(x);
            }
            b += 16 * a + weighted;
            a += sum;
        }
        for &x in blocks.remainder() {
            a += u32::from(x);
            b += a;
        }
        a %= MOD;
        b %= MOD;
    }
    (b << 16) | a
}

/// Bytes between the reductions of [`adler32`]: the largest `n` with
/// `255 n (n + 1) / 2 + (n + 1) (65521 - 1) < 2^32` (RFC 1950's reference code; a multiple of 16).
const ADLER_NMAX: usize = 5552;

#[cfg(test)]
mod tests {
    use super::*;

    /// A standard inflater (`flate2`), which checks the Adler-32 trailer.
    fn inflate(z: &[u8]) -> Vec<u8> {
        use std::io::Read as _;
        let mut out = Vec::new();
        flate2::read::ZlibDecoder::new(z).read_to_end(&mut out).expect("valid zlib");
        out
    }

    /// Published Adler-32 values ("Wikipedia" -> 0x11E60398, RFC 1950's empty input -> 1), and the
    /// blocked sums equal byte-by-byte ones across the reduction boundaries (255-bytes: the
    /// largest sums).
    #[test]
    fn adler32_matches_published_values_and_the_plain_sums() {
        assert_eq!(adler32(b"Wikipedia"), 0x11E6_0398);
        assert_eq!(adler32(b""), 1);
        let plain = |d: &[u8]| {
            let (mut a, mut b) = (1u64, 0u64);
            for &x in d {
                a = (a + u64::from(x)) % 65_521;
                b = (b + a) % 65_521;
            }
            ((b << 16) | a) as u32
        };
        for len in [1usize, 15, 16, 17, 5551, 5552, 5553, 11_104, 11_105, 100_003] {
            let ones = vec![255u8; len];
            assert_eq!(adler32(&ones), plain(&ones), "255 x {len}");
            let v: Vec<u8> = (0..len).map(|i| (i * 7 + i / 13) as u8).collect();
            assert_eq!(adler32(&v), plain(&v), "pattern x {len}");
        }
    }

    #[test]
    fn round_trips_through_a_standard_inflater() {
        let mut cases: Vec<Vec<u8>> = vec![vec![], vec![7], vec![1, 2], (0..=255).collect()];
        // Runs of every length around the thresholds, between noise, at both ends.
        let mut x = 12345u32;
        let mut noise = |k: usize| -> Vec<u8> {
            (0..k)
                .map(|_| {
                    x = x.wrapping_mul(1_103_515_245).wrapping_add(12_345);
                    (x >> 16) as u8
                })
                .collect()
        };
        for run in [3usize, 31, 32, 33, 40, 257, 258, 259, 260, 261, 516, 517, 1000, 70_000] {
            for period2 in [false, true] {
                let rep: Vec<u8> =
                    (0..run).map(|i| if period2 && i % 2 == 1 { 0xc0 } else { 0x40 }).collect();
                let mut v = noise(13);
                v.extend(&rep);
                v.extend(noise(run % 97));
                v.extend(&rep);
                cases.push(v);
                cases.push(rep.clone());
            }
        }
        cases.push(noise(200_000));
        for c in &cases {
            let mut z = Vec::new();
            zlib_compress_runs(c, &mut z);
            assert_eq!(inflate(&z), *c, "length {}", c.len());
        }
    }

    #[test]
    fn repetitions_cost_almost_nothing() {
        let v: Vec<u8> = (0..100_000).map(|i| if i % 2 == 0 { 0x40 } else { 0xc0 }).collect();
        let mut z = Vec::new();
        zlib_compress_runs(&v, &mut z);
        assert!(z.len() < 1000, "{}", z.len());
        assert_eq!(inflate(&z), v);
    }
}
