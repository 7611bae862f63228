//! The encode pass's table: linear to 8-bit sRGB exactly as the reference's
//! [`linear_to_srgb`] rounds, by lookup instead of `pow`.
//!
//! The floats in [2^-13, 1) fall into 3 328 buckets by their exponent and the
//! top 8 bits of their mantissa. Each bucket spans less than one step of the
//! 8-bit code (at most a third of one, near 0.5), so it holds at most one
//! value where the code goes up: the table gives each bucket its first
//! value's code and where in the bucket that value lies, and the pass adds
//! one at and past it (`shaders/include/encode.glsl`). Below 2^-13 every value encodes
//! to 0 (the first step is at about 1.5e-4), from 1 up to 255.
//!
//! Why a table: on llvmpipe the three `pow` were a third of the pass, and a
//! texel fetch gathers every lane's entry at once. And it is the reference's
//! own rounding, so the GPU's images are encoded exactly as the tracer's
//! are, whatever the driver's `pow` gets wrong in its last bits.

use crate::reference::color::linear_to_srgb;

/// The bits of 2^-13, the first bucket's first value.
pub const LOWEST: u32 = 0x3900_0000;
/// The bits of 1.0, where the last bucket ends.
pub const ONE: u32 = 0x3f80_0000;
/// Low mantissa bits a bucket spans (23 less the 8 that index it).
pub const SHIFT: u32 = 15;
/// The number of buckets.
pub const BUCKETS: usize = ((ONE - LOWEST) >> SHIFT) as usize;
/// A bucket's `up` where the code does not change inside it: past its
/// last value.
const NEVER: u32 = 1 << SHIFT;

/// One bucket: `code` of its first value, and where the code goes up by one.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Bucket {
    /// The code of the bucket's first value.
    pub code: u32,
    /// The low [`SHIFT`] bits of the first value that encodes to `code + 1`
    /// ([`NEVER`] where none in it does).
    pub up: u32,
}

/// The table, computed from [`linear_to_srgb`] itself (a bisection per
/// bucket; the sRGB curve rises with its input, which the tests check for
/// every float the table covers).
pub fn table() -> Vec<Bucket> {
    let code = |bits: u32| u32::from(linear_to_srgb(f32::from_bits(bits)));
    (0..BUCKETS as u32)
        .map(|i| {
            let first = LOWEST + (i << SHIFT);
            let last = first + (1 << SHIFT) - 1;
            let base = code(first);
            if code(last) == base {
                return Bucket {
                    code: base,
                    up: NEVER,
                };
            }
            // code(lo) == base, code(hi) > base.
            let (mut lo, mut hi) = (first, last);
            while hi - lo > 1 {
                let mid = lo + (hi - lo) / 2;
                if code(mid) == base {
                    lo = mid;
                } else {
                    hi = mid;
                }
            }
            Bucket {
                code: base,
                up: hi - first,
            }
        })
        .collect()
}

/// The table as the encode pass's texel buffer reads it: one R32_UINT
/// texel per bucket, `code << 16 | up`.
pub fn table_bytes() -> Vec<u8> {
    table()
        .iter()
        .flat_map(|b| (b.code << 16 | b.up).to_le_bytes())
        .collect()
}

/// What the encode pass computes for `c`, on the CPU (the shader's twin).
pub fn encode(table: &[Bucket], c: f32) -> u8 {
    let b = c.to_bits();
    if !(LOWEST..=0x7f80_0000).contains(&b) {
        return 0; // below 2^-13, negative, NaN
    }
    if b >= ONE {
        return 255; // 1 to +infinity
    }
    let bucket = table[((b - LOWEST) >> SHIFT) as usize];
    let low = b & ((1 << SHIFT) - 1);
    (bucket.code + u32::from(low >= bucket.up)) as u8
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn every_bucket_holds_at_most_one_step() {
        let t = table();
        assert_eq!(t.len(), 3328);
        for (i, pair) in t.windows(2).enumerate() {
            let next_first = LOWEST + ((i as u32 + 1) << SHIFT);
            let step = u32::from(linear_to_srgb(f32::from_bits(next_first)));
            assert!(
                step - pair[0].code <= 1,
                "bucket {i} spans {} steps",
                step - pair[0].code
            );
        }
        assert_eq!(t[0].code, 0);
        assert_eq!(t[BUCKETS - 1].code, 255);
    }

    /// Every float the table covers, and the edges around it: the lookup is
    /// `linear_to_srgb` exactly (which also shows the curve never falls,
    /// which the bisection assumes).
    #[test]
    fn the_lookup_is_linear_to_srgb_for_every_float() {
        let t = table();
        for b in LOWEST..ONE {
            let c = f32::from_bits(b);
            assert_eq!(encode(&t, c), linear_to_srgb(c), "{c:e} (bits {b:#x})");
        }
        for c in [
            0.0,
            -0.0,
            f32::MIN_POSITIVE / 2.0,
            1e-5,
            f32::from_bits(LOWEST - 1),
            1.0,
            1.5,
            f32::MAX,
            f32::INFINITY,
            -1e-3,
            -2.0,
            f32::NEG_INFINITY,
            f32::NAN,
            -f32::NAN,
        ] {
            assert_eq!(encode(&t, c), linear_to_srgb(c), "{c:e}");
        }
    }
}
