//! Image comparison: FLIP (nv-flip), largest per-channel difference and the
//! share of pixels over fixed thresholds. Used by the image tests and by
//! `mirage compare`.

use image::RgbImage;

use crate::error::{Error, Result};

/// Per-channel thresholds (in 8-bit steps) reported by [`Metrics::over`].
pub const THRESHOLDS: [u8; 3] = [2, 8, 32];

/// How two images differ.
#[derive(Debug, Clone, PartialEq)]
pub struct Metrics {
    /// Mean FLIP error, 0 (identical) to 1.
    pub flip_mean: f32,
    /// Largest difference of any channel of any pixel, 0..=255.
    pub max_delta: u8,
    /// Fraction of pixels (0..=1) whose largest channel difference exceeds each of [`THRESHOLDS`].
    pub over: [f64; 3],
    /// Pixels compared.
    pub pixels: u64,
}

impl Metrics {
    /// Fraction of pixels whose largest channel difference exceeds `threshold`.
    pub fn fraction_over(a: &RgbImage, b: &RgbImage, threshold: u8) -> f64 {
        let over = a
            .pixels()
            .zip(b.pixels())
            .filter(|(p, q)| channel_delta(p.0, q.0) > threshold)
            .count();
        over as f64 / (a.width() as f64 * a.height() as f64).max(1.0)
    }
}

fn channel_delta(p: [u8; 3], q: [u8; 3]) -> u8 {
    (0..3).map(|c| p[c].abs_diff(q[c])).max().unwrap_or(0)
}

fn same_size(reference: &RgbImage, test: &RgbImage) -> Result<()> {
    if reference.dimensions() != test.dimensions() {
        return Err(Error::Usage(format!(
            "the images differ in size: {}x{} and {}x{}",
            reference.width(),
            reference.height(),
            test.width(),
            test.height()
        )));
    }
    Ok(())
}

/// Compares `test` against `reference` (same size required).
pub fn compare(reference: &RgbImage, test: &RgbImage) -> Result<Metrics> {
    same_size(reference, test)?;
    Ok(metrics(reference, test, &flip_map(reference, test)))
}

/// Everything `mirage diff` shows of a pair, from one FLIP evaluation.
pub struct Analysis {
    /// The figures [`compare`] gives.
    pub metrics: Metrics,
    /// Per-pixel FLIP, row-major ([`flip_values`]).
    pub values: Vec<f32>,
    /// The coloured FLIP map ([`heatmap`]).
    pub heatmap: RgbImage,
}

/// [`compare`], [`flip_values`] and [`heatmap`] at the cost of one.
pub fn analyse(reference: &RgbImage, test: &RgbImage) -> Result<Analysis> {
    same_size(reference, test)?;
    let map = flip_map(reference, test);
    Ok(Analysis {
        metrics: metrics(reference, test, &map),
        values: map.to_vec(),
        heatmap: colour(reference, &map)?,
    })
}

fn metrics(reference: &RgbImage, test: &RgbImage, map: &nv_flip::FlipImageFloat) -> Metrics {
    let max_delta = reference
        .pixels()
        .zip(test.pixels())
        .map(|(p, q)| channel_delta(p.0, q.0))
        .max()
        .unwrap_or(0);
    let over = THRESHOLDS.map(|t| Metrics::fraction_over(reference, test, t));
    let flip_mean = nv_flip::FlipPool::from_image(map).mean();
    Metrics {
        flip_mean,
        max_delta,
        over,
        pixels: u64::from(reference.width()) * u64::from(reference.height()),
    }
}

fn flip_map(reference: &RgbImage, test: &RgbImage) -> nv_flip::FlipImageFloat {
    let (w, h) = reference.dimensions();
    let r = nv_flip::FlipImageRgb8::with_data(w, h, reference.as_raw());
    let t = nv_flip::FlipImageRgb8::with_data(w, h, test.as_raw());
    nv_flip::flip(r, t, nv_flip::DEFAULT_PIXELS_PER_DEGREE)
}

/// The per-pixel FLIP error of `test` against `reference`, row-major.
pub fn flip_values(reference: &RgbImage, test: &RgbImage) -> Result<Vec<f32>> {
    same_size(reference, test)?;
    Ok(flip_map(reference, test).to_vec())
}

/// Mean FLIP of `test` against `reference` over the pixels where `mask`
/// (row-major, one entry per pixel) is true; 0 for an empty mask. FLIP is
/// computed on the whole images first, so a masked pixel's error still sees
/// its neighbours, as in [`compare`].
pub fn masked_flip(reference: &RgbImage, test: &RgbImage, mask: &[bool]) -> Result<f32> {
    if mask.len() != reference.pixels().len() {
        return Err(Error::Usage(format!(
            "the mask has {} entries for {} pixels",
            mask.len(),
            reference.pixels().len()
        )));
    }
    let map = flip_values(reference, test)?;
    if map.len() != mask.len() {
        return Err(Error::Usage("FLIP returned a map of the wrong size".into()));
    }
    let (sum, count) = map
        .iter()
        .zip(mask)
        .filter(|(_, &m)| m)
        .fold((0.0f64, 0u64), |(s, n), (v, _)| (s + f64::from(*v), n + 1));
    Ok(if count == 0 {
        0.0
    } else {
        (sum / count as f64) as f32
    })
}

/// The FLIP error map coloured with the magma look-up table.
pub fn heatmap(reference: &RgbImage, test: &RgbImage) -> Result<RgbImage> {
    same_size(reference, test)?;
    colour(reference, &flip_map(reference, test))
}

fn colour(reference: &RgbImage, map: &nv_flip::FlipImageFloat) -> Result<RgbImage> {
    let colored = map.apply_color_lut(&nv_flip::magma_lut());
    RgbImage::from_raw(reference.width(), reference.height(), colored.to_vec())
        .ok_or_else(|| Error::Usage("FLIP returned an image of the wrong size".into()))
}

impl std::fmt::Display for Metrics {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(
            f,
            "FLIP mean {:.5}  max delta {}/255",
            self.flip_mean, self.max_delta
        )?;
        for (t, frac) in THRESHOLDS.iter().zip(self.over) {
            write!(f, "  >{t}/255: {:.3}%", frac * 100.0)?;
        }
        Ok(())
    }
}

/// Reads a PNG (or any format `image` knows) as 8-bit RGB; errors are bad input.
pub fn load(path: &std::path::Path) -> Result<RgbImage> {
    let bytes = crate::output::read_limited(path, crate::output::MAX_IMAGE_BYTES)
        .map_err(|e| Error::input(path, "image", format!("cannot read the image: {e}")))?;
    image::load_from_memory(&bytes)
        .map(|i| i.to_rgb8())
        .map_err(|e| Error::input(path, "image", format!("cannot read the image: {e}")))
}

#[cfg(test)]
mod tests {
    use super::*;

    fn flat(w: u32, h: u32, c: [u8; 3]) -> RgbImage {
        RgbImage::from_pixel(w, h, image::Rgb(c))
    }

    #[test]
    fn masked_flip_averages_the_masked_pixels_only() {
        let a = flat(16, 8, [10, 20, 30]);
        let mut b = a.clone();
        for x in 0..8 {
            for y in 0..8 {
                b.put_pixel(x, y, image::Rgb([250, 250, 250]));
            }
        }
        let left: Vec<bool> = (0..128).map(|i| i % 16 < 8).collect();
        let right: Vec<bool> = left.iter().map(|m| !m).collect();
        let all = compare(&a, &b).unwrap().flip_mean;
        let (l, r) = (
            masked_flip(&a, &b, &left).unwrap(),
            masked_flip(&a, &b, &right).unwrap(),
        );
        assert!(l > all && all > r, "{l} {all} {r}");
        assert!(((l + r) * 0.5 - all).abs() < 1e-4);
        assert_eq!(masked_flip(&a, &b, &[false; 128]).unwrap(), 0.0);
        assert!(masked_flip(&a, &b, &[true; 3]).is_err());
    }

    #[test]
    fn identical_images_have_zero_error() {
        let a = flat(16, 8, [10, 20, 30]);
        let m = compare(&a, &a).unwrap();
        assert_eq!(m.flip_mean, 0.0);
        assert_eq!(m.max_delta, 0);
        assert_eq!(m.over, [0.0; 3]);
    }

    #[test]
    fn a_known_change_gives_the_expected_figures() {
        let a = flat(10, 10, [100, 100, 100]);
        let mut b = a.clone();
        for x in 0..10 {
            b.put_pixel(x, 0, image::Rgb([100, 110, 100])); // 10 % of pixels, delta 10
        }
        let m = compare(&a, &b).unwrap();
        assert_eq!(m.max_delta, 10);
        assert_eq!(m.over, [0.1, 0.1, 0.0]);
        assert!(m.flip_mean > 0.0);
    }

    #[test]
    fn different_sizes_are_refused() {
        assert!(compare(&flat(4, 4, [0; 3]), &flat(4, 5, [0; 3])).is_err());
    }
}
