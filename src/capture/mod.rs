//! `mirage capture`: renders every image of a capture set into a directory,
//! with an `index.json` and metadata in each PNG; a rerun renders only what
//! changed (docs/capture.md).

mod encoders;
mod frames;
pub mod index;
pub mod keyframes;
mod plan;
pub mod png_text;
pub mod set;

use std::collections::HashMap;
use std::path::{Path, PathBuf};
use std::sync::Arc;

use sha2::{Digest, Sha256};

use crate::error::{Error, Result};
use crate::gpu::Context;
use crate::Scene;
use encoders::{encoders, Sink};
use frames::{Frames, Started};
use index::{Entry, Failure, Index};
pub use plan::Plan;
use set::{Capture, CaptureSet, SceneSpec};

/// What to capture and how.
#[derive(Debug, Clone)]
pub struct CaptureOptions {
    /// The capture-set file.
    pub set: PathBuf,
    /// The output directory (made if missing).
    pub out: PathBuf,
    /// Threads that encode and write PNGs while the GPU renders the next.
    pub jobs: usize,
    /// Shard `K/N` (1-based) of the set; `(1, 1)` for all of it.
    pub shard: (u32, u32),
    /// Show a progress bar.
    pub progress: bool,
    /// Frames each renderer keeps in flight, 1 or 2 (`--frames-in-flight`);
    /// None: two on a GPU, one on a CPU device (`frames.rs` says why).
    pub frames_in_flight: Option<usize>,
    /// Where the contact sheet goes (`--sheet`), checked against the
    /// captures' names.
    pub sheet: Option<PathBuf>,
}

/// What a run did.
#[derive(Debug, Clone, Default)]
pub struct CaptureReport {
    /// Images rendered and written.
    pub rendered: usize,
    /// Images whose inputs had not changed since the index was written.
    pub up_to_date: usize,
    /// Captures that failed: name (or scene file) and why.
    pub failures: Vec<Failure>,
    /// Images of the run this one replaced that it no longer makes (a
    /// scene or camera taken out of the set, another shard), removed.
    pub removed: Vec<String>,
    /// The index written.
    pub index: PathBuf,
}

/// The index file of output directory `dir`.
pub fn index_path(dir: &Path) -> PathBuf {
    dir.join("index.json")
}

/// Parses `K/N` with 1 ≤ K ≤ N.
pub fn parse_shard(s: &str) -> std::result::Result<(u32, u32), String> {
    let bad = || format!("`{s}` is not a shard K/N with 1 <= K <= N, e.g. 2/4");
    let (k, n) = s.split_once('/').ok_or_else(bad)?;
    let (k, n): (u32, u32) = (k.parse().map_err(|_| bad())?, n.parse().map_err(|_| bad())?);
    if k == 0 || k > n {
        return Err(bad());
    }
    Ok((k, n))
}

/// Reads and checks the capture set, every scene it names, every capture's
/// name and camera and the output directory, before any device is needed or
/// any directory made: errors here are bad input (exit 2).
pub fn check(options: &CaptureOptions) -> Result<Plan> {
    plan::plan(options)
}

/// Runs capture set `options.set` on `ctx`'s device ([`check`], then
/// [`run_plan`]).
pub fn run(ctx: &Arc<Context>, options: &CaptureOptions) -> Result<CaptureReport> {
    run_plan(ctx, options, check(options)?)
}

/// Runs a checked capture set. A capture that fails is reported and the
/// others still written.
pub fn run_plan(ctx: &Arc<Context>, options: &CaptureOptions, plan: Plan) -> Result<CaptureReport> {
    let Plan {
        set,
        scenes: plan,
        failures,
    } = plan;
    let out = &options.out;
    std::fs::create_dir_all(out).map_err(|source| Error::Io {
        path: out.clone(),
        source,
    })?;
    let index_file = index_path(out);
    let previous: HashMap<String, Entry> = match Index::load(&index_file) {
        Ok(i) => i
            .captures
            .into_iter()
            .map(|e| (e.name.clone(), e))
            .collect(),
        Err(e) => {
            // None yet: render everything. One that cannot be read is said
            // once, else a corrupt index re-renders the set silently.
            if index_file.exists() {
                log::warn!("{e}; every capture is rendered again, and the index rewritten");
            }
            HashMap::new()
        }
    };
    let driver = ctx.driver().to_string();
    let total: usize = plan.iter().map(|p| p.2.len()).sum();
    let bar = progress_bar(options.progress, total as u64);
    let mut report = CaptureReport::default();
    // What an interrupted run saves as its index: the images finished so
    // far (the up-to-date ones too), so that a rerun renders only the rest.
    let finished: Arc<std::sync::Mutex<Vec<Entry>>> = Arc::default();
    let (work, results) = encoders(options.jobs.max(1), out.clone(), finished.clone());
    {
        let (finished, index_file) = (finished.clone(), index_file.clone());
        let (set_name, shard) = (set.source.display().to_string(), shard_label(options.shard));
        crate::interrupt::on_stop(Some(Box::new(move || {
            let mut captures = finished.lock().map(|f| f.clone()).unwrap_or_default();
            if captures.is_empty() {
                return; // nothing a rerun could keep
            }
            captures.sort_by(|a, b| a.name.cmp(&b.name));
            let kept = captures.len();
            let index = Index {
                set: set_name,
                shard,
                captures,
                failures: Vec::new(),
            };
            // Said, since the run ends without its summary.
            match index.save(&index_file) {
                Ok(()) => crate::tell!(
                    "interrupted: the {kept} finished image(s) are kept in {}; a rerun renders the rest",
                    index_file.display()
                ),
                Err(e) => crate::tell!("interrupted, and the index of the finished images was not written: {e}"),
            }
        })));
    }
    let mut sink = Sink::new(work, failures);
    for (i, scene, captures) in plan {
        let spec = &set.scenes[i];
        // One capture in flight while the next is recorded (`frames.rs`).
        let mut frames = Frames::new(ctx, &scene, options.frames_in_flight);
        let mut in_flight: Option<(Started, Entry)> = None;
        for c in captures {
            let mut entry = describe(spec, &set, &scene, &c, &driver);
            let done = previous.get(&c.name).filter(|p| {
                p.inputs == entry.inputs
                    && file_hash(&out.join(&c.name)).as_deref() == Some(&p.hash)
            });
            if let Some(p) = done {
                // The image stands; what is not an input (the threshold,
                // the labels) comes from the set as it is now.
                entry.hash = p.hash.clone();
                entry.render_ms = p.render_ms;
                if let Ok(mut f) = finished.lock() {
                    f.push(entry);
                }
                report.up_to_date += 1;
                bar.inc(1);
                continue;
            }
            if ctx.is_stuck() {
                finish(&mut frames, &mut in_flight, &mut sink);
                sink.failures.push(Failure {
                    name: c.name.clone(),
                    error: "not rendered: the GPU is stuck on an earlier capture".into(),
                });
                bar.inc(1);
                continue;
            }
            bar.set_message(c.name.clone());
            // Where frames overlap, this capture is recorded and submitted,
            // then the one before it (on the GPU meanwhile) is read back and
            // sent to encoding; else the one before is finished first.
            if !frames.overlaps(&c) {
                finish(&mut frames, &mut in_flight, &mut sink);
            }
            let started = frames.start(&c);
            finish(&mut frames, &mut in_flight, &mut sink);
            match started {
                Ok(started) => in_flight = Some((started, entry)),
                Err(e) => sink.failures.push(Failure {
                    name: c.name.clone(),
                    error: e.to_string(),
                }),
            }
            bar.inc(1);
        }
        // The scene's renderers go with `frames`: its last capture first.
        finish(&mut frames, &mut in_flight, &mut sink);
    }
    let (sent, mut failures) = sink.close();
    let mut done = std::collections::HashSet::new();
    for result in results {
        match result {
            Ok(entry) => {
                // The encoder added it to `finished`.
                done.insert(entry.name);
                report.rendered += 1;
            }
            Err(f) => {
                done.insert(f.name.clone());
                failures.push(f);
            }
        }
    }
    // An encoder that died takes its image with it: say so.
    for name in sent.into_iter().filter(|n| !done.contains(n)) {
        failures.push(Failure {
            name,
            error: "its PNG was never written (an encoder thread stopped)".into(),
        });
    }
    bar.finish_and_clear();
    // From here the run saves its own index.
    crate::interrupt::on_stop(None);
    // Every image that stands: the up-to-date ones and those written.
    let mut entries = std::mem::take(&mut *finished.lock().unwrap_or_else(|p| p.into_inner()));
    entries.sort_by(|a, b| a.name.cmp(&b.name));
    let index = Index {
        set: set.source.display().to_string(),
        shard: shard_label(options.shard),
        captures: entries,
        failures: failures.clone(),
    };
    if let Err(e) = index.save(&index_file) {
        // Without an index nothing else would say which captures failed.
        for f in &failures {
            crate::tell!("failed: {}: {}", f.name, f.error);
        }
        return Err(e.noting(format!(
            "the index was not written; {} image(s) were, {} capture(s) failed{}",
            report.rendered,
            failures.len(),
            if failures.is_empty() {
                ""
            } else {
                " (listed above)"
            }
        )));
    }
    report.removed = remove_stale(out, &previous, &index);
    report.failures = failures;
    report.index = index_file;
    Ok(report)
}

/// Removes the images the index before this run listed and this one does
/// not (neither made nor failed), once the new index no longer names them:
/// else a directory uploaded or diffed without its index holds images of
/// a set that no longer makes them. Only a file that is still what the old
/// index recorded (its hash) is removed; anything else in the directory
/// is the user's. Returns the names removed.
fn remove_stale(out: &Path, previous: &HashMap<String, Entry>, index: &Index) -> Vec<String> {
    let now: std::collections::HashSet<&str> = index
        .captures
        .iter()
        .map(|e| e.name.as_str())
        .chain(index.failures.iter().map(|f| f.name.as_str()))
        .collect();
    let mut removed: Vec<String> = previous
        .values()
        .filter(|e| !now.contains(e.name.as_str()) && index::plain_name(&e.name))
        .filter(|e| file_hash(&out.join(&e.name)).as_deref() == Some(e.hash.as_str()))
        .filter(|e| match std::fs::remove_file(out.join(&e.name)) {
            Ok(()) => true,
            Err(err) => {
                log::warn!("could not remove {}: {err}", out.join(&e.name).display());
                false
            }
        })
        .map(|e| e.name.clone())
        .collect();
    removed.sort();
    removed
}

/// The index's name for shard `K/N`, none for the whole set.
fn shard_label((k, n): (u32, u32)) -> Option<String> {
    (n > 1).then(|| format!("{k}/{n}"))
}

/// Finishes the capture in flight, if there is one, and hands it to `sink`.
fn finish(frames: &mut Frames, in_flight: &mut Option<(Started, Entry)>, sink: &mut Sink) {
    if let Some((started, entry)) = in_flight.take() {
        sink.deliver(frames.finish(started), entry);
    }
}

/// The index entry of capture `c`, less its render time and file hash.
fn describe(spec: &SceneSpec, set: &CaptureSet, scene: &Scene, c: &Capture, driver: &str) -> Entry {
    let (width, height) = c.size.unwrap_or((scene.render.width, scene.render.height));
    let bounces = c.bounces.unwrap_or(scene.render.bounces);
    let scene_name = relative(&spec.file, set.source.parent());
    let cam = c.camera;
    let mut h = Sha256::new();
    for part in [
        env!("CARGO_PKG_VERSION").to_string(),
        // The pixels depend on the build too, not only on the version number.
        build_id(),
        driver.to_string(),
        scene.digest.clone(),
        format!("{:?} {:?} {bounces} {width}x{height}", c.reflect, c.refract),
        format!(
            "{:?} {:?} {:?} {} {} {}",
            cam.eye, cam.target, cam.up, cam.fov_y, cam.near, cam.far
        ),
    ] {
        h.update((part.len() as u64).to_le_bytes());
        h.update(part.as_bytes());
    }
    Entry {
        name: c.name.clone(),
        scene: scene_name,
        scene_digest: scene.digest.clone(),
        reflect: c.reflect.map(|t| t.to_string()),
        refract: c.refract.map(|t| t.to_string()),
        bounces,
        width,
        height,
        camera: c.camera_label.clone(),
        render_ms: 0.0,
        hash: String::new(),
        inputs: hex(&h.finalize()),
        max_flip: c.max_flip,
        mirage: env!("CARGO_PKG_VERSION").to_string(),
        driver: driver.to_string(),
    }
}

/// The PNG text chunks of an entry (everything but timing and hashes,
/// so that equal inputs give equal bytes).
fn metadata(e: &Entry) -> Vec<(&'static str, String)> {
    vec![
        ("Software", format!("mirage {}", e.mirage)),
        ("mirage:scene", e.scene.clone()),
        ("mirage:scene-digest", e.scene_digest.clone()),
        (
            "mirage:reflect",
            e.reflect.clone().unwrap_or_else(|| "scene".into()),
        ),
        (
            "mirage:refract",
            e.refract.clone().unwrap_or_else(|| "scene".into()),
        ),
        ("mirage:bounces", e.bounces.to_string()),
        ("mirage:camera", e.camera.clone()),
        ("mirage:driver", e.driver.clone()),
    ]
}

/// SHA-256 (first 16 hex digits) of the running executable: a rebuilt
/// mirage may draw differently under the same version number.
fn build_id() -> String {
    static ID: std::sync::OnceLock<String> = std::sync::OnceLock::new();
    ID.get_or_init(|| {
        std::env::current_exe()
            .ok()
            .and_then(|p| file_hash(&p))
            .map_or_else(|| "unknown".into(), |h| h[..16].to_string())
    })
    .clone()
}

/// SHA-256 (hex) of the file at `path`, if it can be read.
fn file_hash(path: &Path) -> Option<String> {
    let bytes = crate::output::read_bounded(path, 1 << 30).ok()?;
    Some(hex(&Sha256::digest(&bytes)))
}

pub(crate) fn hex(bytes: &[u8]) -> String {
    bytes.iter().map(|b| format!("{b:02x}")).collect()
}

/// `path` relative to `base` when it is under it, else as given.
fn relative(path: &Path, base: Option<&Path>) -> String {
    base.and_then(|b| path.strip_prefix(b).ok())
        .unwrap_or(path)
        .display()
        .to_string()
}

fn progress_bar(show: bool, len: u64) -> indicatif::ProgressBar {
    if !show {
        return indicatif::ProgressBar::hidden();
    }
    let bar = indicatif::ProgressBar::new(len);
    bar.set_style(
        indicatif::ProgressStyle::with_template("capture {bar:40} {pos}/{len} {elapsed} {msg}")
            .unwrap_or_else(|_| indicatif::ProgressStyle::default_bar()),
    );
    bar
}
