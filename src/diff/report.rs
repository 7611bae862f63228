//! The diff as one self-contained HTML page: every image inlined (no
//! network, no files beside it), worst first, each row base / new / FLIP
//! heatmap with a toggle and a slider between base and new.

use image::RgbImage;

use super::junit::escape;
use super::Diff;
use crate::error::{Error, Result};

/// The page's script. A button or the `t` key swaps base and new; the
/// slider wipes from one to the other. Opened as `index.html#toggle`, it
/// presses every toggle once (what the browser test checks). Each image
/// notes in `data-loaded` whether it decoded.
const SCRIPT: &str = r#"
function show(fig, which) {
  fig.dataset.showing = which;
  fig.querySelector('.new').style.clipPath = which === 'new' ? 'inset(0 0 0 0)' : 'inset(0 100% 0 0)';
  fig.querySelector('input').value = which === 'new' ? 100 : 0;
  fig.querySelector('button').textContent = which === 'new' ? 'showing new (t: base)' : 'showing base (t: new)';
}
function toggle(fig) { show(fig, fig.dataset.showing === 'new' ? 'base' : 'new'); }
for (const fig of document.querySelectorAll('figure.pair')) {
  fig.querySelector('button').addEventListener('click', () => toggle(fig));
  fig.querySelector('input').addEventListener('input', (e) => {
    const v = e.target.value;
    fig.querySelector('.new').style.clipPath = 'inset(0 ' + (100 - v) + '% 0 0)';
    fig.dataset.showing = v > 50 ? 'new' : 'base';
  });
  show(fig, 'new');
}
for (const img of document.querySelectorAll('img')) {
  const mark = () => { img.dataset.loaded = img.complete && img.naturalWidth > 0 ? 'yes' : 'no'; };
  if (img.complete) { mark(); } else { img.addEventListener('load', mark); img.addEventListener('error', mark); }
}
document.addEventListener('keydown', (e) => {
  if (e.key === 't') { document.querySelectorAll('figure.pair').forEach(toggle); }
});
if (location.hash === '#toggle') {
  document.querySelectorAll('figure.pair button').forEach((b) => b.click());
}
"#;

const STYLE: &str = r#"
body { font: 14px/1.4 system-ui, sans-serif; margin: 1.5em; background: #fafafa; color: #222; }
table.sum td { padding: 0 1em 0 0; }
section { background: #fff; border: 1px solid #ddd; border-radius: 6px; padding: 1em; margin: 1em 0; }
section.fail { border-color: #d33; }
h2 { font-size: 16px; margin: 0 0 .5em; }
.fail h2::before { content: 'FAIL '; color: #d33; }
.row { display: flex; gap: 1em; flex-wrap: wrap; align-items: flex-start; }
figure { margin: 0; }
figure.pair { position: relative; }
figure.pair .stack { position: relative; line-height: 0; }
figure.pair .new { position: absolute; left: 0; top: 0; }
img { image-rendering: pixelated; max-width: 640px; }
.changes { color: #a50; }
"#;

/// The HTML page of `diff`.
pub fn html(diff: &Diff) -> Result<String> {
    let mut body = String::new();
    body += &format!(
        "<h1>mirage diff</h1>\n<table class=\"sum\"><tr><td>compared</td><td>{}</td></tr><tr><td>changed</td><td>{}</td></tr><tr><td>over threshold</td><td>{}</td></tr><tr><td>cannot be compared</td><td>{}</td></tr><tr><td>missing</td><td>{}</td></tr><tr><td>extra</td><td>{}</td></tr><tr><td>failed captures</td><td>{}</td></tr></table>\n",
        diff.rows.len(),
        diff.rows.iter().filter(|r| r.changed()).count(),
        diff.rows.iter().filter(|r| r.over_threshold()).count(),
        diff.rows.iter().filter(|r| r.incomparable()).count(),
        diff.missing.len(),
        diff.extra.len(),
        diff.failures.len()
    );
    for (title, names) in [
        ("Missing from the new run", &diff.missing),
        ("New (not in the base)", &diff.extra),
    ] {
        if !names.is_empty() {
            body += &format!("<section class=\"fail\"><h2>{title}</h2><ul>");
            for n in names {
                body += &format!("<li>{}</li>", escape(n));
            }
            body += "</ul></section>\n";
        }
    }
    if !diff.failures.is_empty() {
        body += "<section class=\"fail\"><h2>Failed captures</h2><ul>";
        for (n, e) in &diff.failures {
            body += &format!("<li>{}: {}</li>", escape(n), escape(e));
        }
        body += "</ul></section>\n";
    }
    for r in &diff.rows {
        let class = if r.failed() { "fail" } else { "ok" };
        body += &format!(
            "<section class=\"{class}\" id=\"{}\">\n<h2>{}</h2>\n",
            escape(&r.name),
            escape(&r.name)
        );
        if let Some(e) = &r.error {
            body += &format!("<p>{}</p></section>\n", escape(e));
            continue;
        }
        body += &format!(
            "<p>FLIP mean {:.5} (allowed {}), p50 {:.4}, p95 {:.4}, p99 {:.4}; max delta {}/255; over 2: {:.3}%, 8: {:.3}%, 32: {:.3}%</p>\n",
            r.flip_mean, r.threshold, r.flip_percentiles[0], r.flip_percentiles[1], r.flip_percentiles[2],
            r.max_delta, r.over[0] * 100.0, r.over[1] * 100.0, r.over[2] * 100.0
        );
        for c in &r.changes {
            body += &format!("<p class=\"changes\">{}</p>\n", escape(c));
        }
        let base = data_uri(&crate::output::read_bounded(&r.base, super::MAX_PNG_BYTES)?);
        let new = data_uri(&crate::output::read_bounded(&r.new, super::MAX_PNG_BYTES)?);
        body += &format!(
            "<div class=\"row\"><figure class=\"pair\" data-showing=\"new\"><div class=\"stack\"><img class=\"base\" alt=\"base\" src=\"{base}\"><img class=\"new\" alt=\"new\" src=\"{new}\"></div><figcaption><button type=\"button\">showing new</button> base <input type=\"range\" min=\"0\" max=\"100\" value=\"100\"> new</figcaption></figure>\n"
        );
        if let Some(h) = &r.heatmap {
            body += &format!(
                "<figure><img class=\"heatmap\" alt=\"FLIP heatmap\" src=\"{}\"><figcaption>FLIP heatmap</figcaption></figure>",
                data_uri(&png_bytes(h)?)
            );
        }
        body += "</div></section>\n";
    }
    Ok(format!(
        "<!doctype html>\n<html lang=\"en\"><head><meta charset=\"utf-8\"><title>mirage diff</title><style>{STYLE}</style></head>\n<body>\n{body}<script>{SCRIPT}</script>\n</body></html>\n"
    ))
}

fn png_bytes(image: &RgbImage) -> Result<Vec<u8>> {
    let mut out = std::io::Cursor::new(Vec::new());
    image
        .write_to(&mut out, image::ImageFormat::Png)
        .map_err(|e| Error::Usage(format!("cannot encode a heatmap: {e}")))?;
    Ok(out.into_inner())
}

/// A PNG as a `data:` URI.
fn data_uri(png: &[u8]) -> String {
    format!("data:image/png;base64,{}", base64(png))
}

/// Standard base64 with padding.
fn base64(bytes: &[u8]) -> String {
    const A: &[u8; 64] = b"ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz0123456789+/";
    let mut s = String::with_capacity(bytes.len().div_ceil(3) * 4);
    for chunk in bytes.chunks(3) {
        let b = [
            chunk[0],
            *chunk.get(1).unwrap_or(&0),
            *chunk.get(2).unwrap_or(&0),
        ];
        let n = (u32::from(b[0]) << 16) | (u32::from(b[1]) << 8) | u32::from(b[2]);
        for i in 0..4 {
            if i <= chunk.len() {
                s.push(A[((n >> (18 - 6 * i)) & 63) as usize] as char);
            } else {
                s.push('=');
            }
        }
    }
    s
}

#[cfg(test)]
mod tests {
    #[test]
    fn base64_matches_the_rfc_examples() {
        for (plain, coded) in [
            ("", ""),
            ("f", "Zg=="),
            ("fo", "Zm8="),
            ("foo", "Zm9v"),
            ("foobar", "Zm9vYmFy"),
        ] {
            assert_eq!(super::base64(plain.as_bytes()), coded);
        }
    }
}
