//! PNGs that carry their capture's metadata in text chunks, so that an image
//! found on its own still says what made it.

use image::RgbImage;

use crate::error::{Error, Result};

/// Encodes `image` as an 8-bit sRGB PNG with one `tEXt` chunk per
/// (keyword, value) pair; the same input gives the same bytes.
pub fn encode(image: &RgbImage, text: &[(&str, String)]) -> Result<Vec<u8>> {
    let fail = |e: png::EncodingError| Error::Usage(format!("cannot encode a PNG: {e}"));
    let mut out = Vec::new();
    {
        let mut encoder = png::Encoder::new(&mut out, image.width(), image.height());
        encoder.set_color(png::ColorType::Rgb);
        encoder.set_depth(png::BitDepth::Eight);
        encoder.set_source_srgb(png::SrgbRenderingIntent::Perceptual);
        // The fast setting, as `mirage render` writes: a tenth of the
        // default's time for files about a fifth larger, and on a CPU device
        // the encoders share the cores with the next capture's rendering.
        encoder.set_compression(png::Compression::Fast);
        for (keyword, value) in text {
            encoder
                .add_text_chunk((*keyword).to_string(), latin1(value))
                .map_err(fail)?;
        }
        let mut writer = encoder.write_header().map_err(fail)?;
        writer.write_image_data(image.as_raw()).map_err(fail)?;
        writer.finish().map_err(fail)?;
    }
    Ok(out)
}

/// The text chunks of PNG `bytes`, keyword and value.
pub fn read(bytes: &[u8]) -> Result<Vec<(String, String)>> {
    let decoder = png::Decoder::new(std::io::Cursor::new(bytes));
    let reader = decoder
        .read_info()
        .map_err(|e| Error::Usage(format!("not a PNG: {e}")))?;
    Ok(reader
        .info()
        .uncompressed_latin1_text
        .iter()
        .map(|t| (t.keyword.clone(), t.text.clone()))
        .collect())
}

/// The value of text chunk `keyword` of the PNG file at `path`, if it is a
/// PNG that has one. Only the chunks before the image data are read (where
/// [`encode`] puts them), not the whole file.
pub fn value_in_file(path: &std::path::Path, keyword: &str) -> Option<String> {
    let file = std::fs::File::open(path).ok()?;
    let reader = png::Decoder::new(std::io::BufReader::new(file))
        .read_info()
        .ok()?;
    let info = reader.info();
    info.uncompressed_latin1_text
        .iter()
        .find(|t| t.keyword == keyword)
        .map(|t| t.text.clone())
}

/// `tEXt` is Latin-1: anything else becomes `?`.
fn latin1(s: &str) -> String {
    s.chars()
        .map(|c| {
            if (c as u32) < 256 && c != '\0' {
                c
            } else {
                '?'
            }
        })
        .collect()
}
