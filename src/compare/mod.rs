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
    Ok(evaluate(reference, test, Want::default())?.metrics)
}

/// [`compare`] and [`heatmap`] at the cost of one FLIP evaluation.
pub fn compare_with_heatmap(reference: &RgbImage, test: &RgbImage) -> Result<(Metrics, RgbImage)> {
    let e = evaluate(
        reference,
        test,
        Want {
            heatmap: true,
            ..Want::default()
        },
    )?;
    Ok((e.metrics, e.heatmap.unwrap_or_default()))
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
    let e = evaluate(
        reference,
        test,
        Want {
            values: true,
            heatmap: true,
        },
    )?;
    Ok(Analysis {
        metrics: e.metrics,
        values: e.values,
        heatmap: e.heatmap.unwrap_or_default(),
    })
}

/// The per-pixel FLIP error of `test` against `reference`, row-major.
pub fn flip_values(reference: &RgbImage, test: &RgbImage) -> Result<Vec<f32>> {
    let want = Want {
        values: true,
        ..Want::default()
    };
    Ok(evaluate(reference, test, want)?.values)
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
    Ok(compare_with_heatmap(reference, test)?.1)
}

/// What an evaluation keeps beyond the metrics.
#[derive(Debug, Clone, Copy, Default)]
struct Want {
    values: bool,
    heatmap: bool,
}

struct Evaluation {
    metrics: Metrics,
    values: Vec<f32>,
    heatmap: Option<RgbImage>,
}

/// Rows of real image FLIP gets above and below each band. Every FLIP value
/// depends only on pixels within its filters' radius (10 rows for the
/// spatial filter and 9 for the feature filter at the default 67 pixels per
/// degree; FLIP clamps at the image's edges), so with this margin a band's
/// values are those of the whole image, bit for bit.
const BAND_HALO: u32 = 32;

/// Pixels per band. FLIP works on about 80 bytes a pixel (colour copies, four
/// filtered intermediates, the error map), so a whole 16384² pair would need
/// over 20 GB; in bands of 4 Mi pixels it needs about 350 MB a core, whatever
/// the image size, and the images themselves (6 bytes a pixel, 9 with a
/// heatmap) dominate.
const BAND_PIXELS: u64 = 1 << 22;

/// FLIP, band by band, of two same-sized images: the metrics and whatever
/// `want` asks for.
fn evaluate(reference: &RgbImage, test: &RgbImage, want: Want) -> Result<Evaluation> {
    same_size(reference, test)?;
    let (w, h) = reference.dimensions();
    evaluate_in_bands(reference, test, want, band_rows(w, h))
}

fn evaluate_in_bands(
    reference: &RgbImage,
    test: &RgbImage,
    want: Want,
    band_rows: u32,
) -> Result<Evaluation> {
    let (w, h) = reference.dimensions();
    let bands: Vec<(u32, u32)> = (0..h.div_ceil(band_rows.max(1)))
        .map(|i| (i * band_rows, ((i + 1) * band_rows).min(h)))
        .collect();
    // FLIP is single-threaded: one band per core at a time, each with its
    // own working memory, merged in order.
    let threads = std::thread::available_parallelism().map_or(1, |n| n.get());
    let mut pool = nv_flip::FlipPool::new();
    // Sized once: growing by doubling would briefly hold 1.5 times the map.
    let pixels = w as usize * h as usize;
    let mut values = Vec::with_capacity(if want.values { pixels } else { 0 });
    let mut heat = Vec::with_capacity(if want.heatmap { pixels * 3 } else { 0 });
    let lut = want.heatmap.then(nv_flip::magma_lut);
    for group in bands.chunks(threads) {
        let maps: Vec<Vec<f32>> = std::thread::scope(|s| {
            let handles: Vec<_> = group
                .iter()
                .map(|&(y0, y1)| s.spawn(move || flip_band(reference, test, y0, y1)))
                .collect();
            handles
                .into_iter()
                .map(|h| h.join().unwrap_or_else(|p| std::panic::resume_unwind(p)))
                .collect()
        });
        for (&(y0, y1), kept) in group.iter().zip(maps) {
            let band = nv_flip::FlipImageFloat::with_data(w, y1 - y0, &kept);
            // The pool sums in row-major order, as it would over the whole
            // map, so the mean is the same float.
            pool.update_with_image(&band);
            if let Some(lut) = &lut {
                heat.extend_from_slice(&band.apply_color_lut(lut).to_vec());
            }
            if want.values {
                values.extend_from_slice(&kept);
            }
        }
    }
    let heatmap = match lut {
        Some(_) => Some(
            RgbImage::from_raw(w, h, heat)
                .ok_or_else(|| Error::Usage("FLIP returned an image of the wrong size".into()))?,
        ),
        None => None,
    };
    Ok(Evaluation {
        metrics: metrics(reference, test, pool.mean()),
        values,
        heatmap,
    })
}

/// FLIP values of rows `y0..y1`, computed on those rows and [`BAND_HALO`]
/// rows either side.
fn flip_band(reference: &RgbImage, test: &RgbImage, y0: u32, y1: u32) -> Vec<f32> {
    let (w, h) = reference.dimensions();
    let row_bytes = w as usize * 3;
    let (top, bottom) = (y0.saturating_sub(BAND_HALO), (y1 + BAND_HALO).min(h));
    let bytes = top as usize * row_bytes..bottom as usize * row_bytes;
    let r = nv_flip::FlipImageRgb8::with_data(w, bottom - top, &reference.as_raw()[bytes.clone()]);
    let t = nv_flip::FlipImageRgb8::with_data(w, bottom - top, &test.as_raw()[bytes]);
    let mut map = nv_flip::flip(r, t, nv_flip::DEFAULT_PIXELS_PER_DEGREE).to_vec();
    map.truncate((y1 - top) as usize * w as usize);
    map.drain(..(y0 - top) as usize * w as usize);
    map
}

fn metrics(reference: &RgbImage, test: &RgbImage, flip_mean: f32) -> Metrics {
    let max_delta = reference
        .pixels()
        .zip(test.pixels())
        .map(|(p, q)| channel_delta(p.0, q.0))
        .max()
        .unwrap_or(0);
    let over = THRESHOLDS.map(|t| Metrics::fraction_over(reference, test, t));
    Metrics {
        flip_mean,
        max_delta,
        over,
        pixels: u64::from(reference.width()) * u64::from(reference.height()),
    }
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

/// An image file read but not yet decoded: its bytes and what its header
/// says, so that two images can be checked against each other (and the
/// host's memory) before either costs its decoded size.
pub struct Encoded {
    path: std::path::PathBuf,
    bytes: Vec<u8>,
    width: u32,
    height: u32,
    /// Bytes decoding holds at its peak.
    peak: u64,
}

/// Reads a PNG (or any format `image` knows) and its header; errors are bad
/// input, naming the file. A side over the largest image mirage makes
/// ([`crate::scene::MAX_IMAGE_SIDE`]) is refused here, before anything is
/// decoded.
pub fn probe(path: &std::path::Path) -> Result<Encoded> {
    use image::ImageDecoder;
    let bad =
        |e: &dyn std::fmt::Display| Error::input(path, "image", format!("cannot decode: {e}"));
    // A file that cannot be read is said so plainly (key `file`): only what
    // the decoder refuses is "cannot decode".
    let bytes = crate::output::read_limited(path, crate::output::MAX_IMAGE_BYTES)
        .map_err(|e| Error::input(path, "file", e.to_string()))?;
    let decoder = decoder(&bytes).map_err(|e| bad(&e))?;
    let (width, height) = decoder.dimensions();
    let max = crate::scene::MAX_IMAGE_SIDE;
    if width > max || height > max {
        return Err(Error::input(
            path,
            "image",
            format!("it is {width}x{height}; mirage compares images of at most {max} a side"),
        ));
    }
    let decoded = decoder.total_bytes();
    // Decoding holds the decoded form; anything but 8-bit RGB is then
    // converted into a second, RGB buffer.
    let peak = if decoder.color_type() == image::ColorType::Rgb8 {
        decoded
    } else {
        decoded.saturating_add(u64::from(width) * u64::from(height) * 3)
    };
    drop(decoder);
    Ok(Encoded {
        path: path.to_path_buf(),
        bytes,
        width,
        height,
        peak,
    })
}

/// A decoder for the image in `bytes`, whatever its format.
fn decoder(bytes: &[u8]) -> image::ImageResult<impl image::ImageDecoder + '_> {
    let mut reader = image::ImageReader::new(std::io::Cursor::new(bytes)).with_guessed_format()?;
    // The image crate's own cap (512 MiB) would refuse a 16384² RGB image;
    // the side is bounded by `probe` and what the host can hold is checked
    // before decoding instead.
    reader.no_limits();
    reader.into_decoder()
}

impl Encoded {
    /// Width and height, as the file's header says.
    pub fn dimensions(&self) -> (u32, u32) {
        (self.width, self.height)
    }

    /// The image as 8-bit RGB. One that the host cannot hold decoded is
    /// refused, with the figures, before it is decoded.
    pub fn decode(self) -> Result<RgbImage> {
        let path = self.path.as_path();
        let bad =
            |e: &dyn std::fmt::Display| Error::input(path, "image", format!("cannot decode: {e}"));
        let (w, h) = (self.width, self.height);
        crate::host::check_memory(self.peak, || format!("decoding this {w}x{h} image"))
            .map_err(|m| Error::input(path, "image", m))?;
        let decoder = decoder(&self.bytes).map_err(|e| bad(&e))?;
        image::DynamicImage::from_decoder(decoder)
            // into, not to: an RGB image is kept, not copied.
            .map(|i| i.into_rgb8())
            .map_err(|e| bad(&e))
    }
}

/// Reads two images to be compared pixel by pixel: both headers first, so
/// that images of different sizes, or more than the host can hold decoded
/// together with `working` further bytes, are refused before either is
/// decoded. A size mismatch names `test`.
pub fn load_pair(
    reference: &std::path::Path,
    test: &std::path::Path,
    working: impl Fn(u32, u32) -> u64,
) -> Result<(RgbImage, RgbImage)> {
    let (a, b) = (probe(reference)?, probe(test)?);
    if a.dimensions() != b.dimensions() {
        let ((aw, ah), (bw, bh)) = (a.dimensions(), b.dimensions());
        return Err(Error::input(
            test,
            "image",
            format!(
                "it is {bw}x{bh} but {} is {aw}x{ah}; compare needs two images of one size",
                reference.display()
            ),
        ));
    }
    let (w, h) = a.dimensions();
    check_pair_memory(&a, &b, working(w, h)).map_err(|m| {
        Error::Usage(format!(
            "{} and {}: {m}",
            reference.display(),
            test.display()
        ))
    })?;
    Ok((a.decode()?, b.decode()?))
}

/// Whether the host can hold two images of one size decoded one after the
/// other (the first is held while the second decodes), and then both with
/// `working` further bytes; else the message.
pub fn check_pair_memory(
    a: &Encoded,
    b: &Encoded,
    working: u64,
) -> std::result::Result<(), String> {
    let (w, h) = a.dimensions();
    let rgb = u64::from(w) * u64::from(h) * 3;
    let total = a
        .peak
        .max(rgb.saturating_add(b.peak))
        .max((2 * rgb).saturating_add(working));
    crate::host::check_memory(total, || format!("comparing two {w}x{h} images"))
}

/// Rows of a band for images `w`×`h` ([`BAND_PIXELS`], at least 16).
fn band_rows(w: u32, h: u32) -> u32 {
    (BAND_PIXELS / u64::from(w.max(1)))
        .max(16)
        .min(u64::from(h.max(1))) as u32
}

/// Bytes comparing two `w`×`h` images needs beyond the images: FLIP's
/// working memory for one band (with its halo) per core, and the heatmap if
/// asked for.
pub fn working_memory(w: u32, h: u32, heatmap: bool) -> u64 {
    let cores = std::thread::available_parallelism().map_or(1, |n| n.get()) as u64;
    let rows = (band_rows(w, h) + 2 * BAND_HALO).min(h);
    let band = u64::from(w) * u64::from(rows);
    let pixels = u64::from(w) * u64::from(h);
    // About 96 bytes a pixel in FLIP (see BAND_PIXELS), 3 for the heatmap.
    cores * band * 96 + if heatmap { pixels * 3 } else { 0 }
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

    /// An image with edges, gradients and noise, so every filter matters.
    fn busy(w: u32, h: u32, seed: u32) -> RgbImage {
        RgbImage::from_fn(w, h, |x, y| {
            let n = (x.wrapping_mul(73_856_093) ^ y.wrapping_mul(19_349_663) ^ seed)
                .wrapping_mul(2_654_435_761);
            let edge = if (x / 7 + y / 5) % 2 == 0 { 60 } else { 0 };
            image::Rgb([
                ((x * 255 / w) as u8).wrapping_add(edge),
                ((y * 255 / h) as u8) ^ (n >> 27) as u8,
                (n >> 24) as u8,
            ])
        })
    }

    #[test]
    fn bands_give_the_whole_image_values_bit_for_bit() {
        let (w, h) = (97, 203);
        let (a, b) = (busy(w, h, 1), busy(w, h, 2));
        let whole = nv_flip::flip(
            nv_flip::FlipImageRgb8::with_data(w, h, a.as_raw()),
            nv_flip::FlipImageRgb8::with_data(w, h, b.as_raw()),
            nv_flip::DEFAULT_PIXELS_PER_DEGREE,
        );
        let heat = whole.apply_color_lut(&nv_flip::magma_lut()).to_vec();
        let mean = nv_flip::FlipPool::from_image(&whole).mean();
        let want = Want {
            values: true,
            heatmap: true,
        };
        // 203 rows in bands of 16: the last band is short, the halo clipped.
        for rows in [16, 50, 203] {
            let e = evaluate_in_bands(&a, &b, want, rows).unwrap();
            assert_eq!(e.values, whole.to_vec(), "bands of {rows}");
            assert_eq!(e.heatmap.unwrap().into_raw(), heat, "bands of {rows}");
            assert_eq!(e.metrics.flip_mean, mean, "bands of {rows}");
        }
    }

    #[test]
    fn different_sizes_are_refused() {
        assert!(compare(&flat(4, 4, [0; 3]), &flat(4, 5, [0; 3])).is_err());
    }
}
