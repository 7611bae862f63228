//! Texture decoding with explicit limits, so a hostile or broken file is an
//! error, not an out-of-memory abort.

use std::io::Cursor;
use std::path::PathBuf;

use image::{ImageReader, Limits};

/// Largest texture side accepted while decoding (the device limit is checked
/// again when the renderer is built).
pub const MAX_TEXTURE_SIDE: u32 = 16384;

/// A decoded texture: 8-bit sRGB RGBA, row 0 at the top of the image.
#[derive(Debug, Clone, PartialEq)]
pub struct Texture {
    /// The file it came from (for messages).
    pub path: PathBuf,
    /// Width in texels.
    pub width: u32,
    /// Height in texels.
    pub height: u32,
    /// `width * height * 4` bytes.
    pub rgba: Vec<u8>,
}

/// Decodes PNG or JPEG bytes. The error is a message for the caller to place.
pub(super) fn decode(path: PathBuf, bytes: &[u8]) -> Result<Texture, String> {
    let open = || {
        let reader = ImageReader::new(Cursor::new(bytes))
            .with_guessed_format()
            .map_err(|e| format!("cannot read: {e}"))?;
        match reader.format() {
            Some(_) => Ok(reader),
            None => Err(String::from("not a PNG or JPEG image")),
        }
    };
    // The header first, so that a side over the limit is named with its
    // figures (the decoder's own limit says only "Image size exceeds limit").
    let (w, h) = open()?
        .into_dimensions()
        .map_err(|e| format!("cannot decode: {e}"))?;
    if w > MAX_TEXTURE_SIDE || h > MAX_TEXTURE_SIDE {
        return Err(format!(
            "it is {w}x{h}; a texture may be at most {MAX_TEXTURE_SIDE} texels a side"
        ));
    }
    // The sides are checked above; what decoding may allocate is bounded
    // here (16384² RGBA is 1 GiB).
    let mut limits = Limits::default();
    limits.max_alloc = Some(1 << 30);
    let mut reader = open()?;
    reader.limits(limits);
    let image = reader.decode().map_err(|e| format!("cannot decode: {e}"))?;
    // into, not to: an RGBA image is kept as decoded, not copied.
    let rgba = image.into_rgba8();
    let (width, height) = rgba.dimensions();
    if width == 0 || height == 0 {
        return Err("the image is empty".into());
    }
    Ok(Texture {
        path,
        width,
        height,
        rgba: rgba.into_raw(),
    })
}
