//! Contact sheets: a labelled grid of thumbnails of a capture run, for a
//! quick look (`mirage diff ... --sheet`, `mirage capture ... --sheet`).

use std::path::Path;

use image::{Rgb, RgbImage};

/// Thumbnail width in pixels; heights follow each image's aspect.
const THUMB: u32 = 240;
/// Columns of the grid.
const COLUMNS: u32 = 4;
/// Space around each cell, and under it for the label: the name on two
/// lines, the note on a third.
const PAD: u32 = 6;
const LABEL: u32 = 3 * 9 + 6;
/// The frame around a failing cell.
const FAILED: Rgb<u8> = Rgb([210, 30, 30]);

/// One cell of a contact sheet.
pub struct Tile {
    /// The image's name (its file name).
    pub name: String,
    /// A line under the name (the diff's verdict); empty for none.
    pub note: String,
    /// Whether the cell is framed in red (it fails the diff).
    pub failed: bool,
    /// The image; None draws a grey placeholder (missing, failed, unreadable).
    pub image: Option<RgbImage>,
}

impl Tile {
    /// A cell of `image` with no note.
    pub fn plain(name: &str, image: RgbImage) -> Tile {
        Tile {
            name: name.to_string(),
            note: String::new(),
            failed: false,
            image: Some(image),
        }
    }
}

/// A grid of `tiles` in the given order, each labelled under it with its
/// name (two lines of at most 40 characters; longer names are cut in the
/// middle) and its note, a failing one framed in red.
pub fn contact_sheet(tiles: &[Tile]) -> RgbImage {
    let thumb = |i: &RgbImage| {
        let h = ((u64::from(i.height()) * u64::from(THUMB)) / u64::from(i.width().max(1))).max(1)
            as u32;
        image::imageops::thumbnail(i, THUMB, h.min(4 * THUMB))
    };
    let thumbs: Vec<RgbImage> = tiles
        .iter()
        .map(|t| match &t.image {
            Some(i) => thumb(i),
            None => placeholder(THUMB, THUMB * 9 / 16),
        })
        .collect();
    let cell_h = thumbs.iter().map(RgbImage::height).max().unwrap_or(1) + LABEL;
    let columns = COLUMNS.min(thumbs.len().max(1) as u32);
    let rows = (thumbs.len() as u32).div_ceil(columns).max(1);
    let (cw, ch) = (THUMB + 2 * PAD, cell_h + 2 * PAD);
    let mut sheet = RgbImage::from_pixel(columns * cw, rows * ch, Rgb([245, 245, 245]));
    for (k, (tile, thumb)) in tiles.iter().zip(&thumbs).enumerate() {
        let (x0, y0) = (
            (k as u32 % columns) * cw + PAD,
            (k as u32 / columns) * ch + PAD,
        );
        if tile.failed {
            frame(&mut sheet, x0, y0, thumb.width(), thumb.height());
        }
        image::imageops::replace(&mut sheet, thumb, i64::from(x0), i64::from(y0));
        let label = shorten(tile.name.trim_end_matches(".png"), 80);
        let (a, b) = label.split_at(line_break(&label, 40));
        let note = shorten(&tile.note, 40);
        for (line, text) in [a, b, note.as_str()].iter().enumerate() {
            draw_text(
                &mut sheet,
                x0,
                // Clear of a failing cell's frame.
                y0 + thumb.height() + PAD - 1 + 9 * line as u32,
                text,
            );
        }
    }
    sheet
}

/// Where to break `label` into two lines of at most `width` characters:
/// after the last `-` or `_` that leaves a first line of at least half
/// the width (names are words joined so), else at `width`.
fn line_break(label: &str, width: usize) -> usize {
    let Some((cut, _)) = label.char_indices().nth(width) else {
        return label.len();
    };
    label[..cut]
        .char_indices()
        .filter(|&(i, c)| (c == '-' || c == '_') && label[..i].chars().count() >= width / 2)
        .map(|(i, c)| i + c.len_utf8())
        .next_back()
        .unwrap_or(cut)
}

/// A `w` × `h` cell for an image there is none of: light grey, crossed.
fn placeholder(w: u32, h: u32) -> RgbImage {
    let mut cell = RgbImage::from_pixel(w, h, Rgb([225, 225, 225]));
    for x in 0..w {
        let y = (u64::from(x) * u64::from(h) / u64::from(w)) as u32;
        for y in [y, h - 1 - y.min(h - 1)] {
            cell.put_pixel(x, y.min(h - 1), Rgb([150, 150, 150]));
        }
    }
    cell
}

/// A red frame, `PAD - 2` wide, around the `w` × `h` cell at (x0, y0).
fn frame(sheet: &mut RgbImage, x0: u32, y0: u32, w: u32, h: u32) {
    let b = PAD - 2;
    for y in y0.saturating_sub(b)..(y0 + h + b).min(sheet.height()) {
        for x in x0.saturating_sub(b)..(x0 + w + b).min(sheet.width()) {
            sheet.put_pixel(x, y, FAILED);
        }
    }
}

/// The image at `path`, or None when it cannot be read or decoded (its
/// cell then says so instead of the sheet failing).
fn read_image(path: &Path) -> Option<RgbImage> {
    let bytes = crate::output::read_bounded(path, super::MAX_PNG_BYTES).ok()?;
    image::load_from_memory(&bytes).ok().map(|i| i.to_rgb8())
}

/// The contact sheet of the PNG files `files` (name, path), in that order
/// (a capture run's); one that cannot be read is a placeholder, framed.
pub fn sheet_of(files: &[(String, std::path::PathBuf)]) -> RgbImage {
    let tiles: Vec<Tile> = files
        .iter()
        .map(|(name, path)| match read_image(path) {
            Some(image) => Tile::plain(name, image),
            None => Tile {
                name: name.clone(),
                note: "cannot be read".into(),
                failed: true,
                image: None,
            },
        })
        .collect();
    contact_sheet(&tiles)
}

/// The contact sheet of a diff: every image it covers, worst first, with
/// its verdict (FLIP against the allowed, or why it was not compared) and
/// the failing ones framed: pairs, then failed captures, images missing
/// from the new run and new ones (the images are the new run's, from
/// `new`; missing and failed ones are placeholders).
pub fn diff_sheet(diff: &super::Diff, new: &super::Side) -> RgbImage {
    let mut tiles: Vec<Tile> = diff
        .rows
        .iter()
        .map(|r| Tile {
            name: r.name.clone(),
            note: if r.incomparable() {
                "fail - cannot be compared".into()
            } else {
                format!(
                    "{} flip {:.4} max {:.4}",
                    if r.failed() { "fail" } else { "ok" },
                    r.flip_mean,
                    r.threshold
                )
            },
            failed: r.failed(),
            image: read_image(&r.new),
        })
        .collect();
    let placeholder = |name: &String, note: &str| Tile {
        name: name.clone(),
        note: note.into(),
        failed: true,
        image: None,
    };
    tiles.extend(
        diff.failures
            .iter()
            .map(|(n, _)| placeholder(n, "fail - capture failed")),
    );
    tiles.extend(
        diff.missing
            .iter()
            .map(|n| placeholder(n, "fail - missing from the new run")),
    );
    tiles.extend(diff.extra.iter().map(|n| Tile {
        image: new.images.get(n).and_then(|(p, _)| read_image(p)),
        ..placeholder(n, "fail - only in the new run")
    }));
    contact_sheet(&tiles)
}

/// The `tEXt` keyword that marks a PNG as one of mirage's own outputs (a
/// contact sheet), not a capture: a directory without an index, listed
/// for its images, leaves such files out, whatever name they were given.
pub const OUTPUT_KEYWORD: &str = "mirage:output";

/// Writes `sheet` to `path` (whole or not at all), marked with
/// [`OUTPUT_KEYWORD`].
pub fn write(sheet: &RgbImage, path: &Path) -> crate::Result<()> {
    let text = [
        ("Software", format!("mirage {}", env!("CARGO_PKG_VERSION"))),
        (OUTPUT_KEYWORD, "contact sheet".to_string()),
    ];
    let bytes = crate::capture::png_text::encode(sheet, &text)?;
    crate::output::write_atomically(path, &bytes)
}

/// Whether the PNG at `path` is one of mirage's own outputs (a sheet),
/// by its [`OUTPUT_KEYWORD`] chunk.
pub fn is_own_output(path: &Path) -> bool {
    crate::capture::png_text::value_in_file(path, OUTPUT_KEYWORD).is_some()
}

/// `s` cut to `max` characters by dropping its middle.
fn shorten(s: &str, max: usize) -> String {
    let chars: Vec<char> = s.chars().collect();
    if chars.len() <= max {
        return s.to_string();
    }
    let half = (max - 1) / 2;
    let head: String = chars[..half].iter().collect();
    let tail: String = chars[chars.len() - (max - 1 - half)..].iter().collect();
    format!("{head}~{tail}")
}

/// Draws `text` in a 5×7 pixel font at (x, y), dark grey, one pixel apart;
/// characters the font lacks are drawn as `?`.
fn draw_text(image: &mut RgbImage, x: u32, y: u32, text: &str) {
    for (i, c) in text.chars().enumerate() {
        let rows = glyph(c.to_ascii_lowercase()).unwrap_or_else(|| glyph('?').unwrap_or([0; 7]));
        for (dy, row) in rows.iter().enumerate() {
            for dx in 0..5u32 {
                if row & (0x10 >> dx) != 0 {
                    let (px, py) = (x + 6 * i as u32 + dx, y + dy as u32);
                    if px < image.width() && py < image.height() {
                        image.put_pixel(px, py, Rgb([40, 40, 40]));
                    }
                }
            }
        }
    }
}

/// Rows of a 5×7 glyph, top first, bit 4 the leftmost pixel.
fn glyph(c: char) -> Option<[u8; 7]> {
    Some(match c {
        'a' => [0x00, 0x00, 0x0e, 0x01, 0x0f, 0x11, 0x0f],
        'b' => [0x10, 0x10, 0x16, 0x19, 0x11, 0x11, 0x1e],
        'c' => [0x00, 0x00, 0x0e, 0x10, 0x10, 0x11, 0x0e],
        'd' => [0x01, 0x01, 0x0d, 0x13, 0x11, 0x11, 0x0f],
        'e' => [0x00, 0x00, 0x0e, 0x11, 0x1f, 0x10, 0x0e],
        'f' => [0x06, 0x09, 0x08, 0x1c, 0x08, 0x08, 0x08],
        'g' => [0x00, 0x0f, 0x11, 0x11, 0x0f, 0x01, 0x0e],
        'h' => [0x10, 0x10, 0x16, 0x19, 0x11, 0x11, 0x11],
        'i' => [0x04, 0x00, 0x0c, 0x04, 0x04, 0x04, 0x0e],
        'j' => [0x02, 0x00, 0x06, 0x02, 0x02, 0x12, 0x0c],
        'k' => [0x10, 0x10, 0x12, 0x14, 0x18, 0x14, 0x12],
        'l' => [0x0c, 0x04, 0x04, 0x04, 0x04, 0x04, 0x0e],
        'm' => [0x00, 0x00, 0x1a, 0x15, 0x15, 0x11, 0x11],
        'n' => [0x00, 0x00, 0x16, 0x19, 0x11, 0x11, 0x11],
        'o' => [0x00, 0x00, 0x0e, 0x11, 0x11, 0x11, 0x0e],
        'p' => [0x00, 0x00, 0x1e, 0x11, 0x1e, 0x10, 0x10],
        'q' => [0x00, 0x00, 0x0d, 0x13, 0x0f, 0x01, 0x01],
        'r' => [0x00, 0x00, 0x16, 0x19, 0x10, 0x10, 0x10],
        's' => [0x00, 0x00, 0x0e, 0x10, 0x0e, 0x01, 0x1e],
        't' => [0x08, 0x08, 0x1c, 0x08, 0x08, 0x09, 0x06],
        'u' => [0x00, 0x00, 0x11, 0x11, 0x11, 0x13, 0x0d],
        'v' => [0x00, 0x00, 0x11, 0x11, 0x11, 0x0a, 0x04],
        'w' => [0x00, 0x00, 0x11, 0x11, 0x15, 0x15, 0x0a],
        'x' => [0x00, 0x00, 0x11, 0x0a, 0x04, 0x0a, 0x11],
        'y' => [0x00, 0x00, 0x11, 0x11, 0x0f, 0x01, 0x0e],
        'z' => [0x00, 0x00, 0x1f, 0x02, 0x04, 0x08, 0x1f],
        '0' => [0x0e, 0x11, 0x13, 0x15, 0x19, 0x11, 0x0e],
        '1' => [0x04, 0x0c, 0x04, 0x04, 0x04, 0x04, 0x0e],
        '2' => [0x0e, 0x11, 0x01, 0x02, 0x04, 0x08, 0x1f],
        '3' => [0x1f, 0x02, 0x04, 0x02, 0x01, 0x11, 0x0e],
        '4' => [0x02, 0x06, 0x0a, 0x12, 0x1f, 0x02, 0x02],
        '5' => [0x1f, 0x10, 0x1e, 0x01, 0x01, 0x11, 0x0e],
        '6' => [0x06, 0x08, 0x10, 0x1e, 0x11, 0x11, 0x0e],
        '7' => [0x1f, 0x01, 0x02, 0x04, 0x08, 0x08, 0x08],
        '8' => [0x0e, 0x11, 0x11, 0x0e, 0x11, 0x11, 0x0e],
        '9' => [0x0e, 0x11, 0x11, 0x0f, 0x01, 0x02, 0x0c],
        '-' => [0x00, 0x00, 0x00, 0x1f, 0x00, 0x00, 0x00],
        '_' => [0x00, 0x00, 0x00, 0x00, 0x00, 0x00, 0x1f],
        '.' => [0x00, 0x00, 0x00, 0x00, 0x00, 0x0c, 0x0c],
        '/' => [0x00, 0x01, 0x02, 0x04, 0x08, 0x10, 0x00],
        '~' => [0x00, 0x00, 0x08, 0x15, 0x02, 0x00, 0x00],
        ' ' => [0x00; 7],
        '?' => [0x0e, 0x11, 0x01, 0x02, 0x04, 0x00, 0x04],
        _ => return None,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_sheet_holds_every_thumbnail_and_its_label() {
        let red = RgbImage::from_pixel(320, 180, Rgb([200, 0, 0]));
        let blue = RgbImage::from_pixel(160, 90, Rgb([0, 0, 200]));
        let images: Vec<Tile> = (0..5)
            .map(|i| {
                let image = if i % 2 == 0 { &red } else { &blue };
                Tile::plain(&format!("scene-{i}.png"), image.clone())
            })
            .collect();
        let sheet = contact_sheet(&images);
        // Four columns, two rows of 240-wide thumbnails (135 high) and labels.
        assert_eq!(sheet.width(), 4 * (THUMB + 2 * PAD));
        assert_eq!(sheet.height(), 2 * (135 + LABEL + 2 * PAD));
        assert_eq!(sheet.get_pixel(PAD + 10, PAD + 10), &Rgb([200, 0, 0]));
        assert_eq!(
            sheet.get_pixel(THUMB + 3 * PAD + 10, PAD + 10),
            &Rgb([0, 0, 200])
        );
        // The label under the first thumbnail has dark pixels; an empty cell has none.
        let dark = |x0: u32, y0: u32| {
            (x0..x0 + THUMB).any(|x| {
                (y0..y0 + LABEL)
                    .any(|y| sheet.get_pixel(x, y)[0] < 100 && sheet.get_pixel(x, y)[2] < 100)
            })
        };
        assert!(dark(PAD, PAD + 135));
        let last = 3 * (THUMB + 2 * PAD) + PAD;
        assert!(!dark(last, (135 + LABEL + 2 * PAD) + PAD + 135));
    }

    #[test]
    fn labels_break_after_a_separator() {
        let name = "chrome_sphere-reflect-explosion-960x540-b1-orbit8-000";
        let (a, b) = name.split_at(line_break(name, 40));
        assert_eq!(
            (a, b),
            ("chrome_sphere-reflect-explosion-960x540-", "b1-orbit8-000")
        );
        assert_eq!(line_break("short", 40), 5);
        let solid = "a".repeat(50);
        assert_eq!(line_break(&solid, 40), 40);
    }

    #[test]
    fn long_names_lose_their_middle() {
        assert_eq!(shorten("abcdefghij", 5), "ab~ij");
        assert_eq!(shorten("abc", 5), "abc");
        for c in "abcdefghijklmnopqrstuvwxyz0123456789-_./~ ?".chars() {
            assert!(glyph(c).is_some(), "{c}");
        }
    }
}
