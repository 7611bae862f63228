//! The `mirage` command line: parse, call the library, map errors to exit codes
//! (0 ok, 1 runtime failure, 2 bad input or usage).

use std::path::{Path, PathBuf};
use std::process::ExitCode;
use std::time::Instant;

mod commands;

use clap::{Parser, Subcommand};
use mirage::gpu::validation::validation_requested_by_env;
use mirage::gpu::{Context, ContextOptions};
use mirage::output::{check_png_path, write_png};
use mirage::render_compare::{render_and_compare, ComparisonPaths};
use mirage::scene::{ReflectTechnique, RefractTechnique};
use mirage::{Error, RenderOptions, Renderer, Scene};

/// Classic real-time reflection and refraction on Vulkan, measured against a
/// ray-traced ground truth. With no command, renders the built-in showcase to
/// showcase.png.
#[derive(Parser)]
#[command(name = "mirage", version, about, disable_version_flag = true)]
struct Cli {
    #[command(subcommand)]
    command: Option<Command>,
    /// Print the version; with -v also the Vulkan device and driver that
    /// would be used (what decides the pixels of a capture).
    #[arg(short = 'V', long)]
    version: bool,
    /// Log more (-v: info, -vv: debug). RUST_LOG overrides.
    #[arg(short, long, action = clap::ArgAction::Count, global = true)]
    verbose: u8,
}

#[derive(Subcommand)]
enum Command {
    /// Render a scene file to a PNG with the rasterizer.
    Render {
        /// The scene file (TOML, see docs/scene-format.md).
        scene: PathBuf,
        #[command(flatten)]
        job: RenderJob,
    },
    /// Open a window and render the scene live (the showcase when no scene is
    /// given). Drag: orbit; right-drag: look around; W A S D Q E: fly; wheel:
    /// zoom; R: reset the camera; C: print it as [camera] TOML; F12: screenshot;
    /// T: real-time / split against the reference / FLIP heatmap; [ ]: move
    /// the split (or drag it); Esc: quit. The scene file is reloaded when it
    /// changes.
    View {
        /// The scene file.
        scene: Option<PathBuf>,
        /// Initial window size WxH.
        #[arg(long, value_parser = parse_size)]
        size: Option<(u32, u32)>,
        /// Turn on the Vulkan validation layer.
        #[arg(long)]
        validate: bool,
        /// Scripted run: close after N frames (printing the final camera).
        #[arg(long, value_name = "N")]
        frames: Option<u32>,
        /// Scripted run: close after S seconds (printing the final camera).
        #[arg(long, value_name = "S", value_parser = parse_seconds)]
        seconds: Option<f32>,
        /// Scripted run: write the last frame to this PNG before closing.
        #[arg(long, value_name = "OUT.png")]
        screenshot: Option<PathBuf>,
        /// Scripted camera: orbit this many degrees per frame.
        #[arg(long, default_value_t = 0.0, value_name = "DEG", value_parser = parse_degrees)]
        orbit: f32,
        /// Scripted window: resize it every four frames.
        #[arg(long)]
        resize: bool,
        /// Show the reference ray tracer's image beside the frame: off,
        /// split (real-time left, reference right) or heatmap (their FLIP).
        /// The reference is traced in the background; a --screenshot waits
        /// for it.
        #[arg(long, default_value = "off", value_name = "MODE", value_parser = parse_truth)]
        truth: mirage::viewer::truth::Mode,
        /// Where K's keyframes are saved as a capture set (default
        /// mirage-keyframes.toml; a scripted run saves them at its end).
        #[arg(long, value_name = "SET.toml")]
        keyframes: Option<PathBuf>,
        /// Scripted run: add a keyframe after each of these frames (a
        /// comma-separated list), with a screenshot keyframe-N.png.
        #[arg(long, value_name = "N,M,..", value_delimiter = ',')]
        keyframe_at: Vec<u32>,
        /// Open the technique gallery of this object (by its scene name):
        /// every technique that applies to it side by side, each with its
        /// FLIP against the reference. G opens it for the object under the
        /// cursor.
        #[arg(long, value_name = "OBJECT")]
        gallery: Option<String>,
    },
    /// Time each technique the scene can use (and virtual scenes off) on a scene.
    Bench {
        /// The scene file.
        scene: PathBuf,
        /// Image size WxH, overriding [render] width and height.
        #[arg(long, value_parser = parse_size)]
        size: Option<(u32, u32)>,
        /// Sweep these bounce counts instead of comparing techniques, e.g. 0-6 or
        /// 1,2,4: frame time, mirror paths per depth and the ratio to the first.
        #[arg(long, value_name = "LIST", value_parser = parse_list)]
        bounces: Option<BounceList>,
        /// Frames timed per technique (at least 30).
        #[arg(long, default_value_t = 30, value_parser = clap::value_parser!(u32).range(30..=100000))]
        frames: u32,
        /// Also print each pass's GPU time (timestamps) and the CPU time spent
        /// recording a frame.
        #[arg(long)]
        passes: bool,
        /// Also time the reference ray tracer on the same image (same scene,
        /// size and bounces; in this process, no PNG encoding) and print how
        /// many times faster each frame is.
        #[arg(long)]
        vs_reference: bool,
        /// Also time frames read back to the host as `capture` reads them, one
        /// at a time and with two in flight (each frame recorded while the one
        /// before it is still on the GPU), and print both.
        #[arg(long)]
        in_flight: bool,
    },
    /// Ray trace the physical ground truth of a scene to a PNG.
    Reference {
        /// The scene file.
        scene: PathBuf,
        /// Most mirror reflections per path, overriding [render] bounces.
        #[arg(long, value_name = "N")]
        bounces: Option<u32>,
        /// Output PNG [default: the scene's name with -reference.png].
        #[arg(short, long)]
        output: Option<PathBuf>,
        /// Image size WxH, overriding [render] width and height.
        #[arg(long, value_parser = parse_size)]
        size: Option<(u32, u32)>,
    },
    /// Render every image of a capture set (scenes × techniques × bounces ×
    /// sizes × camera paths, docs/capture.md) into a directory, with an
    /// index.json and metadata in each PNG. A rerun renders only what changed.
    /// Exits 1 when a capture failed (the others are still written).
    Capture {
        /// The capture-set file (TOML).
        set: PathBuf,
        /// The output directory (made if missing).
        #[arg(short, long)]
        output: PathBuf,
        /// Threads that encode and write PNGs [default: the CPU count].
        #[arg(long, value_parser = clap::value_parser!(u32).range(1..=256))]
        jobs: Option<u32>,
        /// Capture only the K-th of N stable shares of the set (for a CI matrix).
        #[arg(long, value_name = "K/N", value_parser = mirage::capture::parse_shard)]
        shard: Option<(u32, u32)>,
        /// Turn on the Vulkan validation layer (as MIRAGE_VALIDATION=1 does).
        #[arg(long)]
        validate: bool,
        /// Also write a contact sheet of the run's images (a labelled grid) here.
        #[arg(long, value_name = "SHEET.png")]
        sheet: Option<PathBuf>,
        /// Frames in flight, 1 or 2: with 2 the next capture is recorded while
        /// the one before is on the GPU [default: 2 on a GPU, 1 on a CPU
        /// device such as lavapipe, whose frames run on the cores the read
        /// back needs].
        #[arg(long, value_name = "N", value_parser = clap::value_parser!(u32).range(1..=2))]
        frames_in_flight: Option<u32>,
    },
    /// Compare two capture runs image by image (paired by name): FLIP mean and
    /// percentiles, largest channel difference, share over 2, 8 and 32 steps.
    /// Exits 1 when an image is over its threshold, missing, new, or failed.
    Diff {
        /// The baseline: a capture directory or its index.json.
        base: PathBuf,
        /// The new run: a capture directory or index.json, or several (the
        /// shards of one set).
        #[arg(required = true)]
        new: Vec<PathBuf>,
        /// Write a self-contained HTML report here, worst first.
        #[arg(long, value_name = "FILE.html")]
        report: Option<PathBuf>,
        /// Write a JUnit XML report here.
        #[arg(long, value_name = "FILE.xml")]
        junit: Option<PathBuf>,
        /// The FLIP mean allowed per image, instead of the capture set's
        /// max_flip (without either, any change fails).
        #[arg(long)]
        max_flip: Option<f32>,
        /// Copy the new images that changed (and the new ones) over the base,
        /// once the report has been looked at; exits 0.
        #[arg(long)]
        bless: bool,
        /// Write a contact sheet of the new run's images, worst first, here.
        #[arg(long, value_name = "SHEET.png")]
        sheet: Option<PathBuf>,
    },
    /// Render every scene with every technique that applies to it and compare
    /// each with the reference ray tracer: a markdown table of FLIP, share
    /// of pixels over 32/255 and frame time (docs/accuracy.md).
    Accuracy {
        /// Scene files [default: every scenes/*.toml].
        scenes: Vec<PathBuf>,
        /// Image size WxH.
        #[arg(long, value_parser = parse_size, default_value = "320x180")]
        size: (u32, u32),
        /// Also write the table, with the scenes' digests, as a markdown page.
        #[arg(short, long, value_name = "FILE.md")]
        output: Option<PathBuf>,
        /// Leave out one scene's technique, e.g. showcase/interpolated (a frame
        /// that would take too long); the page lists what was left out.
        #[arg(long, value_name = "SCENE/TECH")]
        exclude: Vec<String>,
    },
    /// Compare two images: FLIP mean, largest channel difference, share of
    /// pixels over 2, 8 and 32 steps of 255. Exits 1 when over --max-flip.
    Compare {
        /// The reference image.
        reference: PathBuf,
        /// The image under test.
        test: PathBuf,
        /// Write the FLIP error map, colour-coded, to this PNG.
        #[arg(long)]
        heatmap: Option<PathBuf>,
        /// Fail (exit 1) when the FLIP mean is above this.
        #[arg(long)]
        max_flip: Option<f32>,
    },
}

fn parse_planar_refraction(s: &str) -> Result<RefractTechnique, String> {
    let t = RefractTechnique::parse(s)?;
    if !t.is_planar() {
        return Err(format!(
            "`{s}` is not a planar-refraction technique (virtual-eye, exact)"
        ));
    }
    Ok(t)
}

/// `--bounces 0-6` or `--bounces 1,2,4` of `mirage bench`.
#[derive(Clone)]
struct BounceList(Vec<u32>);

/// The most bounce counts one `--bounces` list may name (the scene's limit on
/// bounces is far lower; this only keeps a huge range from filling memory).
const MAX_BOUNCE_LIST: usize = 256;

fn parse_list(s: &str) -> Result<BounceList, String> {
    let bad = || format!("`{s}` is not a list of bounce counts such as 0-6 or 1,2,4");
    let long = || format!("`{s}` names more than {MAX_BOUNCE_LIST} bounce counts");
    let mut out = Vec::new();
    for part in s.split(',') {
        match part.split_once('-') {
            Some((a, b)) => {
                let (a, b) = (
                    a.trim().parse::<u32>().map_err(|_| bad())?,
                    b.trim().parse::<u32>().map_err(|_| bad())?,
                );
                if a > b {
                    return Err(bad());
                }
                if (b - a) as usize >= MAX_BOUNCE_LIST - out.len().min(MAX_BOUNCE_LIST) {
                    return Err(long());
                }
                out.extend(a..=b);
            }
            None => out.push(part.trim().parse().map_err(|_| bad())?),
        }
        if out.len() > MAX_BOUNCE_LIST {
            return Err(long());
        }
    }
    Ok(BounceList(out))
}

/// `--seconds` of `mirage view`: a finite, positive number of seconds.
fn parse_seconds(s: &str) -> Result<f32, String> {
    match s.trim().parse::<f32>() {
        Ok(v) if v.is_finite() && v > 0.0 => Ok(v),
        _ => Err(format!("`{s}` is not a positive number of seconds")),
    }
}

/// `--orbit` of `mirage view`: a finite number of degrees per frame.
fn parse_degrees(s: &str) -> Result<f32, String> {
    match s.trim().parse::<f32>() {
        Ok(v) if v.is_finite() && v.abs() <= 360.0 => Ok(v),
        _ => Err(format!(
            "`{s}` is not a number of degrees between -360 and 360"
        )),
    }
}

fn parse_truth(s: &str) -> Result<mirage::viewer::truth::Mode, String> {
    mirage::viewer::truth::Mode::parse(s)
        .ok_or_else(|| format!("{s:?}: the truth modes are off, split and heatmap"))
}

fn parse_size(s: &str) -> Result<(u32, u32), String> {
    let (w, h) = s
        .split_once(['x', 'X'])
        .ok_or_else(|| format!("`{s}` is not WxH, e.g. 320x180"))?;
    let parse = |v: &str| match v.trim().parse::<u32>() {
        Ok(0) => Err(format!(
            "`{s}`: width and height must be between 1 and the device's largest image size"
        )),
        Ok(n) => Ok(n),
        Err(_) => Err(format!("`{s}` is not WxH, e.g. 320x180")),
    };
    Ok((parse(w)?, parse(h)?))
}

fn main() -> ExitCode {
    // First, before any thread exists: Ctrl-C must not leave temporary files.
    mirage::interrupt::install();
    let cli = Cli::parse();
    let level = match cli.verbose {
        0 => "warn",
        1 => "info",
        _ => "debug",
    };
    env_logger::Builder::from_env(env_logger::Env::default().default_filter_or(level))
        .format_timestamp(None)
        .init();
    if cli.version {
        return version(cli.verbose > 0);
    }
    let result = match cli.command {
        None => render(
            None,
            RenderJob {
                output: Some(PathBuf::from("showcase.png")),
                ..RenderJob::default()
            },
        ),
        Some(Command::Render { scene, job }) => render(Some(&scene), job),
        Some(Command::Bench {
            scene,
            size,
            bounces,
            frames,
            passes,
            vs_reference,
            in_flight,
        }) => bench(
            &scene,
            size,
            bounces,
            mirage::bench::Options {
                frames: frames as usize,
                passes,
                vs_reference,
                in_flight,
            },
        ),
        Some(Command::Reference {
            scene,
            bounces,
            output,
            size,
        }) => reference(&scene, output, size, bounces),
        Some(Command::View {
            scene,
            size,
            validate,
            frames,
            seconds,
            screenshot,
            orbit,
            resize,
            truth,
            keyframes,
            keyframe_at,
            gallery,
        }) => view(mirage::viewer::ViewerOptions {
            scene,
            size,
            validation: validate,
            frames,
            seconds,
            screenshot,
            orbit,
            resize,
            truth,
            keyframes,
            keyframe_at,
            gallery,
        }),
        Some(Command::Compare {
            reference,
            test,
            heatmap,
            max_flip,
        }) => compare(&reference, &test, heatmap.as_deref(), max_flip),
        Some(Command::Capture {
            set,
            output,
            jobs,
            shard,
            validate,
            sheet,
            frames_in_flight,
        }) => {
            let jobs = jobs.map_or_else(
                || std::thread::available_parallelism().map_or(1, |n| n.get()),
                |j| j as usize,
            );
            let frames = frames_in_flight.map(|n| n as usize);
            commands::capture(
                &set,
                &output,
                (jobs, frames),
                shard,
                validate,
                sheet.as_deref(),
            )
        }
        Some(Command::Accuracy {
            scenes,
            size,
            output,
            exclude,
        }) => commands::accuracy(&scenes, size, output.as_deref(), &exclude),
        Some(Command::Diff {
            base,
            new,
            report,
            junit,
            max_flip,
            bless,
            sheet,
        }) => commands::diff(
            &base,
            &new,
            commands::DiffOutputs {
                report: report.as_deref(),
                junit: junit.as_deref(),
                sheet: sheet.as_deref(),
            },
            max_flip,
            bless,
        ),
    };
    let code = match result {
        Ok(()) => 0,
        Err(e) => {
            eprintln!("error: {e}");
            e.exit_code()
        }
    };
    if let Some(line) = mirage::gpu::fault::report() {
        eprintln!("{line}");
    }
    if mirage::gpu::context::any_stuck() {
        exit_now(code);
    }
    ExitCode::from(code as u8)
}

/// Ends the process at once, without the exit handlers and static
/// destructors of the libraries loaded: after a GPU timeout the driver's
/// threads may still be running (lavapipe's are), and tearing the driver
/// down under them crashes the process instead of exiting with `code`.
fn exit_now(code: i32) -> ! {
    use std::io::Write;
    let _ = std::io::stdout().flush();
    let _ = std::io::stderr().flush();
    // SAFETY: _exit takes any status and never returns; everything worth
    // keeping was written (and flushed) above, and output files are only
    // ever renamed into place whole.
    unsafe { libc::_exit(code) }
}

/// `mirage --version [-v]`.
fn version(verbose: bool) -> ExitCode {
    println!("mirage {}", env!("CARGO_PKG_VERSION"));
    if !verbose {
        return ExitCode::SUCCESS;
    }
    match Context::new(&ContextOptions::default()) {
        Ok(ctx) => {
            println!("Vulkan: {}", ctx.driver());
            ExitCode::SUCCESS
        }
        Err(e) => {
            eprintln!("error: {e}");
            ExitCode::from(e.exit_code() as u8)
        }
    }
}

/// What `mirage render` (or plain `mirage`) was asked to do, besides the scene.
#[derive(clap::Args, Default)]
struct RenderJob {
    /// Output PNG [default: the scene's name with .png, in the current directory].
    #[arg(short, long)]
    output: Option<PathBuf>,
    /// Image size WxH, overriding [render] width and height.
    #[arg(long, value_parser = parse_size)]
    size: Option<(u32, u32)>,
    /// Turn on the Vulkan validation layer (as MIRAGE_VALIDATION=1 does).
    #[arg(long)]
    validate: bool,
    /// Most mirror reflections per path, overriding [render] bounces.
    #[arg(long, value_name = "N")]
    bounces: Option<u32>,
    /// Draw every planar mirror (stencil, stencil-erase, texture) or every
    /// curved reflector (envmap, facets, interpolated, explosion) with this technique.
    #[arg(long, value_name = "TECH", value_parser = ReflectTechnique::parse)]
    reflect: Option<ReflectTechnique>,
    /// Draw every planar refractor with this technique: virtual-eye or exact.
    #[arg(long, value_name = "TECH", value_parser = parse_planar_refraction)]
    refract: Option<RefractTechnique>,
    /// Also ray trace the reference, write it as OUT-reference.png with a FLIP
    /// heatmap OUT-flip.png, and print how the two differ.
    #[arg(long)]
    compare: bool,
}

/// Loads the scene (or the showcase) and applies --size and --bounces.
fn load_scene(
    path: Option<&Path>,
    size: Option<(u32, u32)>,
    bounces: Option<u32>,
) -> Result<Scene, Error> {
    let mut scene = match path {
        Some(path) => Scene::load(path)?,
        None => Scene::showcase()?,
    };
    if let Some((w, h)) = size {
        scene.set_size(w, h)?;
    }
    if let Some(b) = bounces {
        scene.set_bounces(b)?;
    }
    Ok(scene)
}

fn render(scene_path: Option<&Path>, job: RenderJob) -> Result<(), Error> {
    let start = Instant::now();
    let mut scene = load_scene(scene_path, job.size, job.bounces)?;
    if let Some(technique) = job.reflect {
        scene.set_reflect_technique(technique);
    }
    if let Some(technique) = job.refract {
        scene.set_planar_refraction(technique);
    }
    let output = job.output.unwrap_or_else(|| {
        let stem = scene_path
            .and_then(Path::file_stem)
            .map(|s| s.to_os_string())
            .unwrap_or_else(|| "showcase".into());
        PathBuf::from(stem).with_extension("png")
    });
    let paths = ComparisonPaths::for_output(&output);
    if job.compare {
        paths.check()?;
    } else {
        check_png_path(&output)?;
    }
    let ctx = Context::new(&ContextOptions {
        validation: job.validate || validation_requested_by_env(),
        device: None,
        window: None,
    })?;
    let counts = ctx.validation();
    // Both branches drop the renderer and the context before they return, so
    // `counts` then includes the leak reports made when the device is destroyed.
    let metrics = if job.compare {
        let comparison = render_and_compare(ctx, &scene, progress_bar())?;
        comparison.write(&paths)?;
        Some(comparison.metrics)
    } else {
        let image = Renderer::with_context(ctx, &scene)?.render()?;
        write_png(&image, &output)?;
        None
    };
    print_wrote(&output, &scene, start);
    if let Some(metrics) = metrics {
        println!(
            "reference: {}, FLIP heatmap: {}",
            paths.reference.display(),
            paths.heatmap.display()
        );
        println!("{metrics}");
    }
    if counts.total() > 0 {
        eprintln!(
            "validation: {} error(s), {} warning(s)",
            counts.errors(),
            counts.warnings()
        );
        return Err(Error::NoVulkan(
            "the Vulkan validation layer reported problems (see above)".into(),
        ));
    }
    Ok(())
}

fn reference(
    scene_path: &Path,
    output: Option<PathBuf>,
    size: Option<(u32, u32)>,
    bounces: Option<u32>,
) -> Result<(), Error> {
    let start = Instant::now();
    let scene = load_scene(Some(scene_path), size, bounces)?;
    let output = output.unwrap_or_else(|| {
        let stem = scene_path
            .file_stem()
            .map(|s| s.to_string_lossy().into_owned())
            .unwrap_or_default();
        PathBuf::from(format!("{stem}-reference.png"))
    });
    check_png_path(&output)?;
    // The image (3 bytes a pixel) and its PNG encoding's buffers: refused
    // before tracing when the machine cannot hold them.
    let (w, h) = (scene.render.width, scene.render.height);
    mirage::host::check_memory(u64::from(w) * u64::from(h) * 4, || {
        format!("tracing a {w}x{h} image")
    })
    .map_err(Error::Usage)?;
    let image = mirage::reference::render(&scene, progress_bar());
    write_png(&image, &output)?;
    print_wrote(&output, &scene, start);
    Ok(())
}

/// Says where the image went (absolute, so it can be found from anywhere),
/// its size and how long the command took.
fn print_wrote(output: &Path, scene: &Scene, start: Instant) {
    let shown = std::fs::canonicalize(output).unwrap_or_else(|_| output.to_path_buf());
    println!(
        "wrote {} ({}x{}) in {:.2} s",
        shown.display(),
        scene.render.width,
        scene.render.height,
        start.elapsed().as_secs_f64()
    );
}

/// Ray tracing shows a progress bar only where someone can watch it.
fn progress_bar() -> bool {
    std::io::IsTerminal::is_terminal(&std::io::stderr())
}

fn compare(
    reference: &Path,
    test: &Path,
    heatmap: Option<&Path>,
    max_flip: Option<f32>,
) -> Result<(), Error> {
    if let Some(path) = heatmap {
        check_png_path(path)?;
    }
    if let Some(max) = max_flip.filter(|m| !(0.0..=1.0).contains(m)) {
        return Err(Error::Usage(format!(
            "--max-flip {max}: FLIP lies between 0 and 1"
        )));
    }
    let (a, b) = (
        mirage::compare::load(reference)?,
        mirage::compare::load(test)?,
    );
    if a.dimensions() != b.dimensions() {
        return Err(Error::input(
            test,
            "image",
            format!(
                "it is {}x{} but {} is {}x{}; compare needs two images of one size",
                b.width(),
                b.height(),
                reference.display(),
                a.width(),
                a.height()
            ),
        ));
    }
    mirage::host::check_memory(
        mirage::compare::working_memory(a.width(), a.height(), heatmap.is_some()),
        || format!("comparing two {}x{} images", a.width(), a.height()),
    )
    .map_err(|m| {
        Error::Usage(format!(
            "{} and {}: {m}",
            reference.display(),
            test.display()
        ))
    })?;
    let metrics = match heatmap {
        Some(path) => {
            let (metrics, map) = mirage::compare::compare_with_heatmap(&a, &b)?;
            drop((a, b));
            println!("{metrics}");
            write_png(&map, path)?;
            println!("heatmap: {}", path.display());
            metrics
        }
        None => {
            let metrics = mirage::compare::compare(&a, &b)?;
            println!("{metrics}");
            metrics
        }
    };
    match max_flip {
        Some(max) if metrics.flip_mean > max => Err(Error::Threshold(format!(
            "FLIP mean {:.5} is above --max-flip {max}",
            metrics.flip_mean
        ))),
        _ => Ok(()),
    }
}

fn bench(
    scene_path: &Path,
    size: Option<(u32, u32)>,
    bounces: Option<BounceList>,
    options: mirage::bench::Options,
) -> Result<(), Error> {
    let mut scene = load_scene(Some(scene_path), size, None)?;
    match bounces {
        Some(BounceList(list)) => {
            // Refuse a count the renderer would refuse before any GPU work, with
            // the flag's name. The sweep sets each count itself, so the one left
            // on the scene does not matter.
            for &b in &list {
                scene.set_bounces(b)?;
            }
            print!(
                "{}",
                mirage::bench::sweep_bounces(&scene, &RenderOptions::default(), &list, options)?
            )
        }
        None => print!(
            "{}",
            mirage::bench::run(&scene, &RenderOptions::default(), options)?
        ),
    }
    Ok(())
}

fn view(options: mirage::viewer::ViewerOptions) -> Result<(), Error> {
    if let Some(path) = &options.screenshot {
        check_png_path(path)?;
        if options.frames.is_none() && options.seconds.is_none() {
            return Err(Error::Usage(
                "--screenshot needs --frames N or --seconds S (a scripted run)".into(),
            ));
        }
    }
    mirage::viewer::run(options)
}
