//! `mirage capture` and `mirage diff`: the command-line side of the capture
//! workflow (the work is in `mirage::capture` and `mirage::diff`).

use std::path::{Path, PathBuf};

use mirage::accuracy;
use mirage::capture::{self, CaptureOptions};
use mirage::diff::{self, Diff, Side};
use mirage::gpu::validation::validation_requested_by_env;
use mirage::gpu::{Context, ContextOptions};
use mirage::output::check_png_path;
use mirage::scene::{ReflectTechnique, RefractTechnique};
use mirage::Error;

/// Runs a capture set; exit 1 when a capture failed (the others are written).
pub fn capture(
    set: &Path,
    output: &Path,
    (jobs, frames_in_flight): (usize, Option<usize>),
    shard: Option<(u32, u32)>,
    validate: bool,
    sheet: Option<&Path>,
) -> Result<(), Error> {
    if let Some(path) = sheet {
        mirage::output::check_png_name(path, "contact sheet")?;
    }
    let options = CaptureOptions {
        set: set.to_path_buf(),
        out: output.to_path_buf(),
        jobs,
        shard: shard.unwrap_or((1, 1)),
        progress: std::io::IsTerminal::is_terminal(&std::io::stderr()),
        frames_in_flight,
        sheet: sheet.map(Path::to_path_buf),
    };
    // Every check of the set before a device is opened or a directory made.
    let plan = capture::check(&options)?;
    if let Some(path) = sheet {
        // Often inside the output directory, which the capture makes.
        make_parent(path)?;
        check_png_path(path)?;
    }
    let ctx = Context::new(&ContextOptions {
        validation: validate || validation_requested_by_env(),
        device: None,
        window: None,
        pipeline_statistics: false,
        ..Default::default()
    })?;
    let report = capture::run_plan(&ctx, &options, plan)?;
    mirage::say!(
        "{} rendered, {} up to date, {} failed; index: {}",
        report.rendered,
        report.up_to_date,
        report.failures.len(),
        report.index.display()
    );
    if validate && report.up_to_date > 0 {
        // Validation watches what this run renders; kept images are not
        // rendered again, so a CI step over a cached directory says so.
        mirage::tell!(
            "note: --validate checked the {} image(s) rendered; the {} up to date were kept, not rendered (remove {} to validate them too)",
            report.rendered,
            report.up_to_date,
            report.index.display()
        );
    }
    if !report.removed.is_empty() {
        mirage::say!(
            "removed {} image(s) of the earlier run that this one no longer makes: {}",
            report.removed.len(),
            report.removed.join(", ")
        );
    }
    if let Some(path) = sheet {
        let index = mirage::capture::index::Index::load(&report.index)?;
        let files: Vec<(String, PathBuf)> = index
            .captures
            .iter()
            .map(|e| (e.name.clone(), output.join(&e.name)))
            .collect();
        diff::sheet::write(&diff::sheet::sheet_of(&files), path)?;
        mirage::say!("contact sheet: {}", path.display());
    }
    if report.failures.is_empty() {
        return Ok(());
    }
    for f in &report.failures {
        mirage::tell!("failed: {}: {}", f.name, f.error);
    }
    Err(Error::Threshold(format!(
        "{} capture(s) failed (listed above and in the index)",
        report.failures.len()
    )))
}

/// Where `mirage diff` writes its reports.
pub struct DiffOutputs<'a> {
    /// The HTML report.
    pub report: Option<&'a Path>,
    /// The JUnit XML.
    pub junit: Option<&'a Path>,
    /// The contact sheet of the new run.
    pub sheet: Option<&'a Path>,
}

/// Compares two capture runs; exit 1 when the diff fails.
pub fn diff(
    base: &Path,
    new: &[PathBuf],
    outputs: DiffOutputs,
    max_flip: Option<f32>,
    bless: bool,
) -> Result<(), Error> {
    let DiffOutputs {
        report,
        junit,
        sheet,
    } = outputs;
    if let Some(max) = max_flip.filter(|m| !(0.0..=1.0).contains(m)) {
        return Err(Error::Usage(format!(
            "--max-flip {max}: FLIP lies between 0 and 1"
        )));
    }
    if let Some(path) = sheet {
        mirage::output::check_png_name(path, "contact sheet")?;
    }
    let written: Vec<&Path> = report
        .iter()
        .chain(junit.iter())
        .chain(sheet.iter())
        .copied()
        .collect();
    for path in &written {
        // CI steps name a fresh report directory: make it.
        make_parent(path)?;
        mirage::output::check_output_path(path)?;
    }
    let flagged: Vec<(&str, &Path)> =
        [("--report", report), ("--junit", junit), ("--sheet", sheet)]
            .into_iter()
            .filter_map(|(flag, path)| Some((flag, path?)))
            .collect();
    mirage::output::check_distinct_outputs(&flagged)?;
    if bless && !base.is_dir() {
        return Err(Error::Usage(format!(
            "--bless copies into the base directory; {} is not one",
            base.display()
        )));
    }
    // A directory without an index is every PNG in it, and an earlier run
    // of this very diff may have left its sheet there: not an image to diff.
    let base_side = Side::load(&[base.to_path_buf()])?.without(&written);
    let new_side = Side::load(new)?.without(&written);
    if base_side.images.is_empty() && new_side.images.is_empty() {
        // A CI step whose artifacts never arrived must not pass.
        return Err(Error::Usage(format!(
            "no images in either run ({} and {}): nothing to compare",
            base.display(),
            new.iter()
                .map(|p| p.display().to_string())
                .collect::<Vec<_>>()
                .join(", ")
        )));
    }
    let inputs: Vec<&Path> = base_side
        .files()
        .into_iter()
        .chain(new_side.files())
        .collect();
    for (path, what) in [
        (report, "report"),
        (junit, "JUnit file"),
        (sheet, "contact sheet"),
    ] {
        if let Some(path) = path {
            mirage::output::check_not_input(path, what, &inputs)?;
        }
    }
    let result = Diff::run(&base_side, &new_side, max_flip);
    if bless {
        // Before any report is written: a bless that cannot be done is
        // refused whole.
        diff::check_bless(&result, &new_side, base)?;
    }
    mirage::put!("{}", result.summary());
    if let Some(path) = report {
        mirage::output::write_atomically(path, diff::report::html(&result)?.as_bytes())?;
        mirage::say!("report: {}", path.display());
    }
    if let Some(path) = junit {
        mirage::output::write_atomically(path, diff::junit::junit(&result).as_bytes())?;
        mirage::say!("junit: {}", path.display());
    }
    if let Some(path) = sheet {
        diff::sheet::write(&diff::sheet::diff_sheet(&result, &new_side), path)?;
        mirage::say!("contact sheet: {}", path.display());
    }
    if bless {
        let blessed = diff::bless(&result, &new_side, base)?;
        say_blessed(&blessed, base);
        return Ok(());
    }
    if result.failed() {
        // The image lines went to standard output, this to standard error:
        // it must stand on its own.
        let (failing, total) = result.failing_of_total();
        return Err(Error::Threshold(format!(
            "{failing} of {total} images failed the diff"
        )));
    }
    Ok(())
}

/// What `--bless` did to `base`, in words.
fn say_blessed(blessed: &diff::Blessed, base: &Path) {
    mirage::say!(
        "blessed {} image(s) into {}",
        blessed.copied,
        base.display()
    );
    if !blessed.removed.is_empty() {
        mirage::say!(
            "removed {} image(s) the new run no longer has from {} and its index: {}",
            blessed.removed.len(),
            base.display(),
            blessed.removed.join(", ")
        );
    }
    if blessed.wrote_index {
        mirage::say!(
            "wrote {}, the new run's index (the base had none)",
            mirage::capture::index_path(base).display()
        );
    }
    if !blessed.left.is_empty() {
        // Nothing lists a directory's loose PNGs, so none is removed.
        mirage::tell!(
            "warning: {} image(s) the new run no longer has stay in {}, which has no index.json: {}",
            blessed.left.len(),
            base.display(),
            blessed.left.join(", ")
        );
    }
}

/// `mirage accuracy`: the table of every scene × technique against the
/// reference, printed, and written with its scene digests to `output`;
/// `exclude` (`SCENE/TECHNIQUE`) leaves rows out, and the page says which.
pub fn accuracy(
    scenes: &[PathBuf],
    size: (u32, u32),
    output: Option<&Path>,
    exclude: &[String],
) -> Result<(), Error> {
    for e in exclude {
        let Some((_, t)) = e.split_once('/') else {
            return Err(Error::Usage(format!(
                "--exclude {e}: expected SCENE/TECHNIQUE, e.g. showcase/interpolated"
            )));
        };
        if ReflectTechnique::parse(t).is_err() && RefractTechnique::parse(t).is_err() {
            return Err(Error::Usage(format!(
                "--exclude {e}: `{t}` is not a technique"
            )));
        }
    }
    let named = !scenes.is_empty();
    let scenes = if scenes.is_empty() {
        let dir = Path::new("scenes");
        if !dir.is_dir() {
            return Err(Error::Usage(
                "no scene files given, and no scenes/ directory here (run from the repository, or name the scenes)".into(),
            ));
        }
        let files = accuracy::scene_files(dir)?;
        if files.is_empty() {
            return Err(Error::Usage(
                "no scene files given, and scenes/ holds no *.toml (name the scenes)".into(),
            ));
        }
        files
    } else {
        scenes.to_vec()
    };
    if let Some(path) = output {
        mirage::output::check_output_path(path)?;
        let read: Vec<&Path> = scenes.iter().map(PathBuf::as_path).collect();
        mirage::output::check_not_input(path, "table", &read)?;
    }
    // Every scene is read, and every --exclude matched, before anything
    // renders: a typo should not cost a whole run.
    let mut loaded: Vec<(&PathBuf, String, mirage::Scene)> = Vec::new();
    for path in &scenes {
        let scene = accuracy::load(path, size)?;
        let name = path
            .file_stem()
            .map(|s| s.to_string_lossy().into_owned())
            .unwrap_or_default();
        // Rows are named by the file stem (as --exclude names them): two
        // scenes of one stem would give rows no one could tell apart.
        if let Some((other, ..)) = loaded.iter().find(|(_, n, _)| *n == name) {
            return Err(Error::Usage(format!(
                "{} and {}: two scenes named `{name}` (each row is named by its scene file's stem); \
                 measure each once",
                other.display(),
                path.display()
            )));
        }
        loaded.push((path, name, scene));
    }
    let keys = |name: &str, scene: &mirage::Scene| -> Vec<String> {
        accuracy::choices(scene)
            .iter()
            .map(|c| format!("{name}/{}", c.technique()))
            .collect()
    };
    let all: Vec<String> = loaded.iter().flat_map(|(_, n, s)| keys(n, s)).collect();
    if let Some(e) = exclude.iter().find(|e| !all.contains(e)) {
        return Err(Error::Usage(format!(
            "--exclude {e}: no such row (scene file stem / technique) among the scenes measured"
        )));
    }
    let ctx = Context::new(&ContextOptions {
        validation: validation_requested_by_env(),
        device: None,
        window: None,
        pipeline_statistics: false,
        ..Default::default()
    })?;
    let (mut rows, mut digests, mut left_out) = (Vec::new(), Vec::new(), Vec::new());
    for (path, name, scene) in loaded {
        mirage::tell!("accuracy: {}", path.display());
        let reference = mirage::reference::render(&scene, false);
        for choice in accuracy::choices(&scene) {
            let key = format!("{name}/{}", choice.technique());
            if exclude.contains(&key) {
                left_out.push(key);
                continue;
            }
            rows.push(accuracy::measure_choice(
                &ctx, path, &scene, &reference, choice,
            )?);
        }
        digests.push((name, scene.digest));
    }
    let table = accuracy::table(&rows);
    mirage::put!("{table}");
    let Some(path) = output else {
        return Ok(());
    };
    // The page says how it was made: with the repository's own page that
    // is `mirage accuracy -o docs/accuracy.md --exclude ...`.
    let scene_args: String = if named {
        scenes.iter().map(|p| format!(" {}", p.display())).collect()
    } else {
        String::new()
    };
    let size_arg = if size == accuracy::DEFAULT_SIZE {
        String::new()
    } else {
        format!(" --size {}x{}", size.0, size.1)
    };
    let mut doc = format!(
        "# Accuracy of every technique on every scene\n\n\
         Written by `mirage accuracy{scene_args}{size_arg} -o {}{}` (do not edit by hand; \
         `tests/accuracy_doc.rs` fails when the repository's page is stale). {} at \
         {}×{}, with each technique that applies to it set on every object it fits \
         (the others keep the scene's own), against `mirage reference`: FLIP mean, the \
         share of pixels more than 32/255 off, and the time of the frame (the first \
         frame of a new renderer, recording to readback) on {}.\n\n",
        path.display(),
        exclude
            .iter()
            .map(|e| format!(" --exclude {e}"))
            .collect::<String>(),
        if named {
            "Each scene named"
        } else {
            "Each scene in `scenes/`"
        },
        size.0,
        size.1,
        ctx.driver()
    );
    doc += &table;
    if !left_out.is_empty() {
        doc += &format!(
            "\nNot measured (left out with `--exclude`): {}.\n",
            left_out
                .iter()
                .map(|e| format!("`{e}`"))
                .collect::<Vec<_>>()
                .join(", ")
        );
    }
    doc += "\nScene digests (SHA-256 of each scene file and every file it reads) the table was made from:\n\n| scene | digest |\n|---|---|\n";
    for (name, digest) in &digests {
        doc += &format!("| `{name}` | `{digest}` |\n");
    }
    mirage::output::write_atomically(path, doc.as_bytes())?;
    mirage::say!("wrote {}", path.display());
    Ok(())
}

/// Makes the directory `path` is to be written in, if it is missing.
fn make_parent(path: &Path) -> Result<(), Error> {
    match path.parent().filter(|d| !d.as_os_str().is_empty()) {
        Some(dir) => std::fs::create_dir_all(dir).map_err(|source| Error::Io {
            path: dir.to_path_buf(),
            source,
        }),
        None => Ok(()),
    }
}
