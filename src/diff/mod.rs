//! `mirage diff`: pairs the images of two capture runs by name, measures
//! how each pair differs, and says which are over their threshold, which
//! are missing and which are new (docs/capture.md).

pub mod junit;
pub mod report;
pub mod sheet;

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

use image::RgbImage;

use crate::capture::index::{Entry, Index};
use crate::capture::index_path;
use crate::error::{Error, Result};

/// Largest PNG read (a 16384² RGB image compresses to far less).
const MAX_PNG_BYTES: u64 = 1 << 30;

/// One side of a diff: images by name, with their index entries when there
/// is an index.
#[derive(Debug, Clone, Default)]
pub struct Side {
    /// Name -> (PNG path, index entry).
    pub images: BTreeMap<String, (PathBuf, Option<Entry>)>,
    /// Captures the index says failed: name and why.
    pub failures: Vec<(String, String)>,
    /// The index files read.
    pub indexes: Vec<PathBuf>,
    /// The capture set the first index read came from.
    pub set: Option<String>,
}

impl Side {
    /// Reads one or more directories or `index.json` files (the shards of
    /// one set) as one side. A directory without an index is every PNG in it.
    pub fn load(paths: &[PathBuf]) -> Result<Side> {
        let mut side = Side::default();
        // Shards of one set hold different images: one image in two of
        // them would leave which is compared to the order of the arguments.
        // Each name with the argument (its number and path) it came from.
        let mut from: BTreeMap<String, (usize, PathBuf)> = BTreeMap::new();
        let mut add = |side: &mut Side,
                       (arg, path): (usize, &Path),
                       name: String,
                       image: (PathBuf, Option<Entry>)| {
            if let Some((other_arg, other)) = from.insert(name.clone(), (arg, path.to_path_buf())) {
                if other_arg == arg {
                    return Err(Error::Usage(format!(
                        "{name} is listed twice in {}",
                        path.display()
                    )));
                }
                return Err(Error::Usage(format!(
                    "{name} is in both {} and {}: shards of one run hold different images; \
                     compare one run with another",
                    other.display(),
                    path.display()
                )));
            }
            side.images.insert(name, image);
            Ok(())
        };
        for (arg, path) in paths.iter().enumerate() {
            check_not_given_twice(paths, arg)?;
            let index = if path.is_dir() {
                let i = index_path(path);
                if i.is_file() {
                    Some(i)
                } else if std::fs::symlink_metadata(&i).is_ok() {
                    // Falling back to the directory's PNGs would drop the
                    // index's thresholds and failures without a word.
                    return Err(Error::Usage(format!(
                        "{}: not a regular file (a directory, FIFO, device or broken link \
                         where a capture run's index belongs)",
                        i.display()
                    )));
                } else {
                    None
                }
            } else if path.is_file() {
                Some(path.clone())
            } else if std::fs::symlink_metadata(path).is_err() {
                return Err(Error::Usage(format!("{}: does not exist", path.display())));
            } else {
                return Err(Error::Usage(format!(
                    "{}: neither a capture directory nor an index.json (not a directory or a \
                     regular file: a FIFO, a device or a broken link)",
                    path.display()
                )));
            };
            match index {
                Some(file) => {
                    let dir = file.parent().map(Path::to_path_buf).unwrap_or_default();
                    let index = Index::load(&file)?;
                    side.indexes.push(file.clone());
                    side.set.get_or_insert(index.set);
                    for e in index.captures {
                        if !crate::capture::index::plain_name(&e.name) {
                            return Err(Error::input(
                                &file,
                                "captures.name",
                                format!("`{}` is not a plain file name", e.name),
                            ));
                        }
                        add(
                            &mut side,
                            (arg, path),
                            e.name.clone(),
                            (dir.join(&e.name), Some(e)),
                        )?;
                    }
                    side.failures
                        .extend(index.failures.into_iter().map(|f| (f.name, f.error)));
                }
                None => {
                    let entries = std::fs::read_dir(path).map_err(|source| Error::Io {
                        path: path.clone(),
                        source,
                    })?;
                    for entry in entries.flatten() {
                        let p = entry.path();
                        let name = entry.file_name().to_string_lossy().into_owned();
                        // An earlier diff's sheet, whatever its name, is not
                        // one of the run's images.
                        if p.is_file()
                            && name.to_ascii_lowercase().ends_with(".png")
                            && !sheet::is_own_output(&p)
                        {
                            add(&mut side, (arg, path), name, (p, None))?;
                        }
                    }
                }
            }
        }
        Ok(side)
    }

    /// This side less the images found by listing a directory that are
    /// one of `outputs` (an index's images are the captures it lists).
    pub fn without(mut self, outputs: &[&Path]) -> Side {
        self.images.retain(|_, (path, entry)| {
            entry.is_some() || !outputs.iter().any(|o| crate::output::same_file(path, o))
        });
        self
    }

    /// Every file this side was read from: its images and index files.
    pub fn files(&self) -> Vec<&Path> {
        self.images
            .values()
            .map(|(p, _)| p.as_path())
            .chain(self.indexes.iter().map(PathBuf::as_path))
            .collect()
    }
}

/// Refuses run `paths[arg]` when an earlier argument names the same run
/// (the directory, or it and its index.json): each of its images would be
/// said to be in two shards.
fn check_not_given_twice(paths: &[PathBuf], arg: usize) -> Result<()> {
    // What is read of a run: its index, or the directory it lists.
    let read = |p: &Path| match index_path(p) {
        i if p.is_dir() && i.is_file() => i,
        _ => p.to_path_buf(),
    };
    let this = read(&paths[arg]);
    match paths[..arg]
        .iter()
        .find(|p| crate::output::same_file(&read(p), &this))
    {
        Some(earlier) => Err(Error::Usage(format!(
            "{} and {} are the same run, given twice; name each shard once",
            earlier.display(),
            paths[arg].display()
        ))),
        None => Ok(()),
    }
}

/// How one pair of images differs.
#[derive(Debug, Clone)]
pub struct Row {
    /// The image's name.
    pub name: String,
    /// Base and new files.
    pub base: PathBuf,
    /// The new file.
    pub new: PathBuf,
    /// FLIP mean, 0 to 1.
    pub flip_mean: f32,
    /// FLIP at the 50th, 95th and 99th percentile of pixels.
    pub flip_percentiles: [f32; 3],
    /// Largest channel difference, 0..=255.
    pub max_delta: u8,
    /// Share of pixels over 2, 8 and 32 steps.
    pub over: [f64; 3],
    /// The FLIP mean allowed.
    pub threshold: f32,
    /// Metadata that differs, e.g. `driver: A → B`.
    pub changes: Vec<String>,
    /// Why the pair could not be compared (sizes differ, unreadable file).
    pub error: Option<String>,
    /// The FLIP heatmap, when the pair was compared.
    pub heatmap: Option<RgbImage>,
    /// Seconds spent reading and comparing the pair (JUnit's `time`).
    pub seconds: f64,
}

impl Row {
    /// Whether this pair fails the diff: over its threshold, or it could
    /// not be compared.
    pub fn failed(&self) -> bool {
        self.incomparable() || self.over_threshold()
    }

    /// Whether the pair could not be compared (sizes differ, a file that
    /// cannot be read): neither changed nor over its threshold, for nothing
    /// was measured.
    pub fn incomparable(&self) -> bool {
        self.error.is_some()
    }

    /// Whether the pair was compared and its FLIP mean is over the allowed.
    pub fn over_threshold(&self) -> bool {
        !self.incomparable() && self.flip_mean > self.threshold
    }

    /// Whether the pair was compared and its images differ at all.
    pub fn changed(&self) -> bool {
        !self.incomparable() && self.max_delta > 0
    }
}

/// A whole diff.
#[derive(Debug, Clone, Default)]
pub struct Diff {
    /// Compared pairs, worst (highest FLIP mean) first.
    pub rows: Vec<Row>,
    /// In the base only.
    pub missing: Vec<String>,
    /// In the new run only.
    pub extra: Vec<String>,
    /// Captures the new run's index says failed.
    pub failures: Vec<(String, String)>,
}

impl Diff {
    /// Compares every image of `base` with its namesake in `new`. A pair's
    /// threshold is `max_flip` when given, else the capture set's (the new
    /// index's `max_flip`), else 0: without a threshold any change fails.
    pub fn run(base: &Side, new: &Side, max_flip: Option<f32>) -> Diff {
        let mut diff = Diff {
            failures: new.failures.clone(),
            ..Diff::default()
        };
        for (name, (base_path, base_entry)) in &base.images {
            let Some((new_path, new_entry)) = new.images.get(name) else {
                // A capture that failed is not in the new run either, but
                // it is reported once, as the failure it is.
                if !new.failures.iter().any(|(n, _)| n == name) {
                    diff.missing.push(name.clone());
                }
                continue;
            };
            let threshold = max_flip
                .or(new_entry.as_ref().and_then(|e| e.max_flip))
                .or(base_entry.as_ref().and_then(|e| e.max_flip))
                .unwrap_or(0.0);
            let mut row = Row {
                name: name.clone(),
                base: base_path.clone(),
                new: new_path.clone(),
                flip_mean: 0.0,
                flip_percentiles: [0.0; 3],
                max_delta: 0,
                over: [0.0; 3],
                threshold,
                changes: changes(base_entry.as_ref(), new_entry.as_ref()),
                error: None,
                heatmap: None,
                seconds: 0.0,
            };
            let start = std::time::Instant::now();
            if let Err(e) = measure(&mut row) {
                row.error = Some(e);
            }
            row.seconds = start.elapsed().as_secs_f64();
            diff.rows.push(row);
        }
        diff.extra = new
            .images
            .keys()
            .filter(|n| !base.images.contains_key(*n))
            .cloned()
            .collect();
        diff.rows.sort_by(|a, b| {
            b.error
                .is_some()
                .cmp(&a.error.is_some())
                .then(b.flip_mean.total_cmp(&a.flip_mean))
                .then(a.name.cmp(&b.name))
        });
        diff
    }

    /// Whether the diff fails: a pair over its threshold or not comparable,
    /// an image missing or new, or a capture that failed.
    pub fn failed(&self) -> bool {
        self.rows.iter().any(Row::failed)
            || !self.missing.is_empty()
            || !self.extra.is_empty()
            || !self.failures.is_empty()
    }

    /// How many images fail the diff, and how many it covers (each image
    /// once: compared, missing, new or failed to capture).
    pub fn failing_of_total(&self) -> (usize, usize) {
        let failing = self.rows.iter().filter(|r| r.failed()).count();
        let rest = self.missing.len() + self.extra.len() + self.failures.len();
        (failing + rest, self.rows.len() + rest)
    }

    /// A plain-text summary, worst first.
    pub fn summary(&self) -> String {
        let mut s = String::new();
        for r in &self.rows {
            let mark = if r.failed() { "FAIL" } else { "ok  " };
            match &r.error {
                Some(e) => s += &format!("{mark} {}: {e}\n", r.name),
                None => {
                    s += &format!(
                        "{mark} {}: FLIP {:.5} (p95 {:.4}, allowed {}), max delta {}/255, >2: {:.3}% >8: {:.3}% >32: {:.3}%\n",
                        r.name,
                        r.flip_mean,
                        r.flip_percentiles[1],
                        r.threshold,
                        r.max_delta,
                        r.over[0] * 100.0,
                        r.over[1] * 100.0,
                        r.over[2] * 100.0
                    )
                }
            }
            for c in &r.changes {
                s += &format!("       {c}\n");
            }
        }
        for m in &self.missing {
            s += &format!("MISSING {m}: in the base, not in the new run\n");
        }
        for e in &self.extra {
            s += &format!("EXTRA {e}: in the new run, not in the base (bless it to keep it)\n");
        }
        for (n, e) in &self.failures {
            s += &format!("FAILED {n}: {e}\n");
        }
        let count = |f: fn(&Row) -> bool| self.rows.iter().filter(|r| f(r)).count();
        s += &format!(
            "{} compared, {} changed, {} over threshold, {} cannot be compared, {} missing, {} extra, {} failed captures\n",
            self.rows.len(),
            count(Row::changed),
            count(Row::over_threshold),
            count(Row::incomparable),
            self.missing.len(),
            self.extra.len(),
            self.failures.len()
        );
        s
    }
}

/// `e`, an image's read or decode error, as "FILE: why" (the form
/// `diff`'s failures have; a decoder's refusal reads "cannot decode: …").
fn decode_error(e: crate::Error) -> String {
    match e {
        crate::Error::Input { file, message, .. } => format!("{}: {message}", file.display()),
        other => other.to_string(),
    }
}

/// Fills in `row`'s figures from its two files; else says why the pair
/// cannot be compared, naming the file at fault and its side.
fn measure(row: &mut Row) -> std::result::Result<(), String> {
    // Both headers first: a pair of different sizes (or one larger than
    // mirage makes) is refused before either image costs its decoded size.
    let probe = |side: &str, p: &Path| {
        crate::compare::probe(p).map_err(|e| format!("{side} {}", decode_error(e)))
    };
    let (a, b) = (
        probe("the base's", &row.base)?,
        probe("the new run's", &row.new)?,
    );
    if a.dimensions() != b.dimensions() {
        let ((aw, ah), (bw, bh)) = (a.dimensions(), b.dimensions());
        return Err(format!(
            "the base's {} is {aw}x{ah} but the new run's {} is {bw}x{bh}",
            row.base.display(),
            row.new.display(),
        ));
    }
    // diff keeps each pair's heatmap.
    let (w, h) = a.dimensions();
    let working = crate::compare::working_memory(w, h, true);
    crate::compare::check_pair_memory(&a, &b, working)
        .map_err(|m| format!("{} and {}: {m}", row.base.display(), row.new.display()))?;
    let decode = |side: &str, e: crate::compare::Encoded| {
        e.decode()
            .map_err(|e| format!("{side} {}", decode_error(e)))
    };
    let (a, b) = (decode("the base's", a)?, decode("the new run's", b)?);
    let crate::compare::Analysis {
        metrics: m,
        mut values,
        heatmap,
    } = crate::compare::analyse(&a, &b).map_err(|e| e.to_string())?;
    row.flip_mean = m.flip_mean;
    row.max_delta = m.max_delta;
    row.over = m.over;
    values.sort_by(f32::total_cmp);
    let at = |q: f64| values[((values.len() - 1) as f64 * q).round() as usize];
    if !values.is_empty() {
        row.flip_percentiles = [at(0.5), at(0.95), at(0.99)];
    }
    row.heatmap = Some(heatmap);
    Ok(())
}

/// The metadata fields that differ between two entries, in words.
fn changes(base: Option<&Entry>, new: Option<&Entry>) -> Vec<String> {
    let (Some(a), Some(b)) = (base, new) else {
        return Vec::new();
    };
    let mut out = Vec::new();
    let mut field = |name: &str, x: String, y: String| {
        if x != y {
            out.push(format!("{name} changed: {x} → {y}"));
        }
    };
    field("driver", a.driver.clone(), b.driver.clone());
    field("mirage", a.mirage.clone(), b.mirage.clone());
    field(
        "scene",
        a.scene_digest.chars().take(12).collect(),
        b.scene_digest.chars().take(12).collect(),
    );
    field(
        "size",
        format!("{}x{}", a.width, a.height),
        format!("{}x{}", b.width, b.height),
    );
    field("bounces", a.bounces.to_string(), b.bounces.to_string());
    field("camera", a.camera.clone(), b.camera.clone());
    out
}

/// The images [`bless`] would copy: those that changed, those that could
/// not be compared (a new size, a base image that cannot be read), and the
/// extra ones.
fn to_bless(diff: &Diff) -> Vec<&String> {
    diff.rows
        .iter()
        .filter(|r| r.changed() || r.incomparable())
        .map(|r| &r.name)
        .chain(&diff.extra)
        .collect()
}

/// Refuses a [`bless`] that cannot be done whole: an image the base's
/// index could not list (the new run has no index, and every later diff
/// would call it new again), or one that is not a PNG.
pub fn check_bless(diff: &Diff, new: &Side, base_dir: &Path) -> Result<()> {
    // A base without an index is given the new run's (see `base_index`).
    let indexed = index_path(base_dir).is_file() || !new.indexes.is_empty();
    // The images the diff decoded: every other one is decoded here.
    let decoded: std::collections::BTreeSet<&String> = diff
        .rows
        .iter()
        .filter(|r| !r.incomparable())
        .map(|r| &r.name)
        .collect();
    for name in to_bless(diff) {
        let (from, entry) = &new.images[name];
        if indexed && entry.is_none() {
            return Err(Error::Usage(format!(
                "{}: the new run has no index entry for it, and the base's index.json needs one; \
                 bless from a capture run (with its index.json); nothing was blessed",
                from.display()
            )));
        }
        if !decoded.contains(&name) {
            let bytes = crate::output::read_bounded(from, MAX_PNG_BYTES)?;
            image::load_from_memory_with_format(&bytes, image::ImageFormat::Png).map_err(|e| {
                Error::input(
                    from,
                    "image",
                    format!("not a PNG that can be read ({e}); nothing was blessed"),
                )
            })?;
        }
    }
    Ok(())
}

/// What a [`bless`] did to the base.
#[derive(Debug, Clone, Default)]
pub struct Blessed {
    /// Images copied from the new run (changed or new).
    pub copied: usize,
    /// Images the new run no longer has, dropped from the base's index and
    /// removed from its directory.
    pub removed: Vec<String>,
    /// Images the new run no longer has that stay in a base without an
    /// index (nothing lists them, so nothing says they are the base's).
    pub left: Vec<String>,
    /// Whether the base had no index and was given one (the new run's).
    pub wrote_index: bool,
}

/// The index the blessed base is to have: its own, or where it has none
/// and the new run has one, the new run's entries (else the base would
/// lose their thresholds and metadata); None for two runs without one.
fn base_index(index_file: &Path, new: &Side) -> Result<Option<Index>> {
    if index_file.is_file() {
        return Index::load(index_file).map(Some);
    }
    if new.indexes.is_empty() {
        return Ok(None);
    }
    Ok(Some(Index {
        set: new.set.clone().unwrap_or_default(),
        shard: None,
        captures: new.images.values().filter_map(|(_, e)| e.clone()).collect(),
        failures: Vec::new(),
    }))
}

/// Refuses to bless a new run whose index lists failed captures: its
/// images are not the set's, and a bless step must not hide a GPU failure
/// (the failed images would be dropped from the base, and the next diff
/// would pass).
fn check_no_failures(diff: &Diff) -> Result<()> {
    if diff.failures.is_empty() {
        return Ok(());
    }
    let names: Vec<&str> = diff.failures.iter().map(|(n, _)| n.as_str()).collect();
    Err(Error::Threshold(format!(
        "not blessing a run with {} failed capture(s) ({}); nothing was blessed, the base is as it was",
        names.len(),
        names.join(", ")
    )))
}

/// Call [`check_bless`] first (`mirage diff` does, before it writes its
/// reports): this refuses a run with failed captures, then only copies.
///
/// Makes the base `base_dir` match the new run: copies the new image over
/// the base for every pair that changed and every extra image, and updates
/// its index when it has one; images missing from the new run are dropped
/// from that index and their files removed (only files the index lists).
/// Every file is written whole first; only when all were (a full disk fails
/// one) are they renamed into place, so a failed bless changes nothing.
pub fn bless(diff: &Diff, new: &Side, base_dir: &Path) -> Result<Blessed> {
    check_no_failures(diff)?;
    let names = to_bless(diff);
    let index_file = index_path(base_dir);
    let wrote_index = !index_file.is_file();
    let mut index = base_index(&index_file, new)?;
    let nothing = |e: Error| e.noting("nothing was blessed, the base is as it was");
    let mut staged = Vec::with_capacity(names.len() + 1);
    for name in &names {
        let (from, entry) = &new.images[*name];
        let bytes = crate::output::read_bounded(from, MAX_PNG_BYTES).map_err(nothing)?;
        let to = base_dir.join(name);
        staged.push(crate::output::stage_bytes(&to, &bytes).map_err(nothing)?);
        if let (Some(index), Some(entry)) = (index.as_mut(), entry) {
            index.captures.retain(|e| &e.name != *name);
            index.captures.push(entry.clone());
        }
    }
    let mut blessed = Blessed {
        copied: names.len(),
        wrote_index: wrote_index && index.is_some(),
        ..Blessed::default()
    };
    if let Some(index) = index.as_mut() {
        blessed.removed = drop_missing(index, diff);
        // The new run has none (a bless with failures is refused).
        index.failures.clear();
        index.captures.sort_by(|a, b| a.name.cmp(&b.name));
        staged.push(index.stage(&index_file).map_err(nothing)?);
    } else {
        blessed.left = diff.missing.clone();
    }
    commit_all(staged)?;
    // Only once the index no longer lists them: a removal that fails
    // leaves a file nothing counts, not an index naming a missing file.
    for name in &blessed.removed {
        remove_image(&base_dir.join(name))?;
    }
    Ok(blessed)
}

/// Drops from `index` the entries of the images `diff` found missing from
/// the new run; returns their names.
fn drop_missing(index: &mut Index, diff: &Diff) -> Vec<String> {
    let mut removed = Vec::new();
    index.captures.retain(|e| {
        let gone = diff.missing.contains(&e.name);
        if gone {
            removed.push(e.name.clone());
        }
        !gone
    });
    removed
}

/// Renames every staged file into place, in order.
fn commit_all(staged: Vec<crate::output::Staged>) -> Result<()> {
    let total = staged.len();
    for (done, file) in staged.into_iter().enumerate() {
        // A rename needs no room; failing here is rare, and said exactly.
        file.commit().map_err(|e| {
            e.noting(format!(
                "bless stopped after {done} of {total} files (the rest are as they were)"
            ))
        })?;
    }
    Ok(())
}

/// Removes an image the base's index no longer lists; one already gone is
/// no error.
fn remove_image(path: &Path) -> Result<()> {
    match std::fs::remove_file(path) {
        Err(e) if e.kind() != std::io::ErrorKind::NotFound => Err(Error::Io {
            path: path.to_path_buf(),
            source: std::io::Error::new(
                e.kind(),
                format!("{e}; the base's index no longer lists it, so it does not count"),
            ),
        }),
        _ => Ok(()),
    }
}
