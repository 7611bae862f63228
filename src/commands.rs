//! `mirage capture` and `mirage diff`: the command-line side of the capture
//! workflow (the work is in `mirage::capture` and `mirage::diff`).

use std::path::{Path, PathBuf};

use mirage::capture::{self, CaptureOptions};
use mirage::diff::{self, Diff, Side};
use mirage::gpu::validation::validation_requested_by_env;
use mirage::gpu::{Context, ContextOptions};
use mirage::output::{check_png_path, write_png};
use mirage::Error;

/// Runs a capture set; exit 1 when a capture failed (the others are written).
pub fn capture(
    set: &Path,
    output: &Path,
    jobs: usize,
    shard: Option<(u32, u32)>,
    validate: bool,
    sheet: Option<&Path>,
) -> Result<(), Error> {
    if let Some(path) = sheet {
        check_png_path(path)?;
    }
    let options = CaptureOptions {
        set: set.to_path_buf(),
        out: output.to_path_buf(),
        jobs,
        shard: shard.unwrap_or((1, 1)),
        progress: std::io::IsTerminal::is_terminal(&std::io::stderr()),
    };
    capture::check(&options)?;
    let ctx = Context::new(&ContextOptions {
        validation: validate || validation_requested_by_env(),
        device: None,
        window: None,
    })?;
    let report = capture::run(&ctx, &options)?;
    println!(
        "{} rendered, {} up to date, {} failed; index: {}",
        report.rendered,
        report.up_to_date,
        report.failures.len(),
        report.index.display()
    );
    if let Some(path) = sheet {
        let index = mirage::capture::index::Index::load(&report.index)?;
        let files: Vec<(String, PathBuf)> = index
            .captures
            .iter()
            .map(|e| (e.name.clone(), output.join(&e.name)))
            .collect();
        write_png(&diff::sheet::sheet_of(&files)?, path)?;
        println!("contact sheet: {}", path.display());
    }
    if report.failures.is_empty() {
        return Ok(());
    }
    for f in &report.failures {
        eprintln!("failed: {}: {}", f.name, f.error);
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
    if let Some(path) = sheet {
        check_png_path(path)?;
    }
    if let Some(max) = max_flip.filter(|m| !(0.0..=1.0).contains(m)) {
        return Err(Error::Usage(format!(
            "--max-flip {max}: FLIP lies between 0 and 1"
        )));
    }
    for path in report.iter().chain(junit.iter()) {
        let dir = path
            .parent()
            .filter(|d| !d.as_os_str().is_empty())
            .unwrap_or(Path::new("."));
        if !dir.is_dir() || path.is_dir() {
            return Err(Error::Usage(format!(
                "{}: cannot be written (its directory must exist, and it must not be one)",
                path.display()
            )));
        }
    }
    if bless && !base.is_dir() {
        return Err(Error::Usage(format!(
            "--bless copies into the base directory; {} is not one",
            base.display()
        )));
    }
    let base_side = Side::load(&[base.to_path_buf()])?;
    let new_side = Side::load(new)?;
    let result = Diff::run(&base_side, &new_side, max_flip);
    print!("{}", result.summary());
    if let Some(path) = report {
        mirage::output::write_atomically(path, diff::report::html(&result)?.as_bytes())?;
        println!("report: {}", path.display());
    }
    if let Some(path) = junit {
        mirage::output::write_atomically(path, diff::junit::junit(&result).as_bytes())?;
        println!("junit: {}", path.display());
    }
    if let Some(path) = sheet {
        let files: Vec<(String, PathBuf)> = result
            .rows
            .iter()
            .map(|r| (r.name.clone(), r.new.clone()))
            .collect();
        write_png(&diff::sheet::sheet_of(&files)?, path)?;
        println!("contact sheet: {}", path.display());
    }
    if bless {
        let n = diff::bless(&result, &new_side, base)?;
        println!("blessed {n} image(s) into {}", base.display());
        return Ok(());
    }
    if result.failed() {
        return Err(Error::Threshold("the diff failed (see above)".into()));
    }
    Ok(())
}
