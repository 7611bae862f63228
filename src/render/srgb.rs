//! The encode pass's table: linear to 8-bit sRGB exactly as the reference's
//! [`linear_to_srgb`] rounds, by lookup instead of `pow`.
//!
//! The floats in [2^-13, 1) fall into 3 328 buckets by their exponent and the
//! top 8 bits of their mantissa. Each bucket spans less than one step of the
//! 8-bit code (at most a third of one, near 0.5), so it holds at most one
//! value where the code goes up: the table gives each bucket its first
//! value's code and where in the bucket that value lies, and the pass adds
//! one at and past it (`shaders/include/encode.glsl`; `encode`, for the
//! tests, is its twin on the CPU, reading the same words). Below 2^-13 every value encodes
//! to 0 (the first step is at about 1.5e-4), from 1 up to 255.
//!
//! Why a table: on llvmpipe the three `pow` were a third of the pass, and a
//! texel fetch gathers every lane's entry at once. And it is the reference's
//! own rounding, so the GPU's images are encoded exactly as the tracer's
//! are, whatever the driver's `pow` gets wrong in its last bits.

use crate::reference::color::linear_to_srgb;

/// The bits of 2^-13, the first bucket's first value.
const LOWEST: u32 = 0x3900_0000;
/// The bits of 1.0, where the last bucket ends.
const ONE: u32 = 0x3f80_0000;
/// Low mantissa bits a bucket spans (23 less the 8 that index it).
const SHIFT: u32 = 15;
/// The number of buckets.
const BUCKETS: usize = ((ONE - LOWEST) >> SHIFT) as usize;
/// A bucket's `up` where the code does not change inside it: past its
/// last value.
const NEVER: u32 = 1 << SHIFT;

/// The table as the encode pass reads it: one word (an R32_UINT texel) per
/// bucket, the code of its first value in bits 16 and up, and in the low
/// bits where the code goes up by one: the low [`SHIFT`] bits of the first
/// value in the bucket that encodes one higher, or [`NEVER`]. Made from
/// [`linear_to_srgb`] itself (a bisection per bucket; the sRGB curve rises
/// with its input, which the tests check for every float the table covers).
pub fn table() -> Vec<u32> {
    let code = |bits: u32| u32::from(linear_to_srgb(f32::from_bits(bits)));
    (0..BUCKETS as u32)
        .map(|i| {
            let first = LOWEST + (i << SHIFT);
            let last = first + (1 << SHIFT) - 1;
            let base = code(first);
            if code(last) == base {
                return base << 16 | NEVER;
            }
            let up = first_where(first, last, |bits| code(bits) > base);
            base << 16 | (up - first)
        })
        .collect()
}

/// The first of `lo + 1..=hi` where `above` holds, for an `above` that is
/// false at `lo`, true at `hi` and never false again once true (a
/// bisection; positive floats order as their bits).
pub fn first_where(mut lo: u32, mut hi: u32, above: impl Fn(u32) -> bool) -> u32 {
    while hi - lo > 1 {
        let mid = lo + (hi - lo) / 2;
        if above(mid) {
            hi = mid;
        } else {
            lo = mid;
        }
    }
    hi
}

/// [`table`] as the bytes of the encode pass's texel buffer.
pub fn table_bytes() -> Vec<u8> {
    table().into_iter().flat_map(u32::to_le_bytes).collect()
}

/// What the encode pass computes for `c` from `table`: the shader's twin,
/// step for step (`shaders/include/encode.glsl`), for the tests.
#[cfg(test)]
pub fn encode(table: &[u32], c: f32) -> u8 {
    let b = c.to_bits();
    let word = table[((b.clamp(LOWEST, ONE - 1) - LOWEST) >> SHIFT) as usize];
    let k = (word >> 16) + u32::from((b & (NEVER - 1)) >= (word & 0xffff));
    // Below 2^-13, negative (the sign bit) or NaN: 0; 1 to +infinity: 255.
    let k = if !(LOWEST..=0x7f80_0000).contains(&b) {
        0
    } else if b >= ONE {
        255
    } else {
        k
    };
    k as u8
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Each bucket holds at most one step, and each step (from a code to
    /// the next) lies inside its bucket, where the table records it.
    #[test]
    fn every_bucket_holds_at_most_one_step() {
        let t = table();
        assert_eq!(t.len(), 3328);
        for (i, word) in t.iter().enumerate() {
            let next_first = LOWEST + ((i as u32 + 1) << SHIFT);
            let next = u32::from(linear_to_srgb(f32::from_bits(next_first)));
            let ups = next - (word >> 16);
            assert!(ups <= 1, "bucket {i} spans {ups} steps");
            // A step at the next bucket's first value would be missed here.
            assert_eq!(ups == 1, word & 0xffff != NEVER, "bucket {i}");
        }
        assert_eq!(t[0] >> 16, 0);
        assert_eq!(t[BUCKETS - 1] >> 16, 255);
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
