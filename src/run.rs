//! What `mirage render`, `reference`, `compare`, `bench` and `view` do
//! (`commands.rs` holds `capture`, `diff` and `accuracy`).

use std::path::{Path, PathBuf};
use std::time::Instant;

use mirage::gpu::validation::validation_requested_by_env;
use mirage::gpu::{Context, ContextOptions};
use mirage::output::{check_png_path, write_png};
use mirage::render_compare::{render_and_compare, ComparisonPaths};
use mirage::{Error, RenderOptions, Renderer, Scene};

use crate::cli::{BounceList, RenderJob};

/// Loads the scene (or the showcase) and applies --size and --bounces.
pub fn load_scene(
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

pub fn render(scene_path: Option<&Path>, job: RenderJob) -> Result<(), Error> {
    let start = Instant::now();
    let mut scene = load_scene(scene_path, job.size, job.bounces)?;
    // A flag that fits nothing would change nothing: say so (the scene
    // file's own technique that does not fit its object is an error too).
    if let Some(technique) = job.reflect {
        scene
            .reflect_fits(technique)
            .map_err(|why| Error::Usage(format!("--reflect {technique}: {why}")))?;
        scene.set_reflect_technique(technique);
    }
    if let Some(technique) = job.refract {
        scene
            .planar_refraction_fits()
            .map_err(|why| Error::Usage(format!("--refract {technique}: {why}")))?;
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
        for path in [&paths.image, &paths.reference, &paths.heatmap] {
            check_not_texture(path, &scene)?;
        }
    } else {
        check_png_path(&output)?;
        check_not_texture(&output, &scene)?;
    }
    let ctx = Context::new(&ContextOptions {
        validation: job.validate || validation_requested_by_env(),
        device: None,
        window: None,
        pipeline_statistics: false,
        ..Default::default()
    })?;
    let counts = ctx.validation();
    // Both branches drop the renderer and the context before they return, so
    // `counts` then includes the leak reports made when the device is destroyed.
    let metrics = if job.compare {
        let comparison = render_and_compare(ctx, &scene, progress_bar())?;
        comparison.write(&paths)?;
        Some(comparison.metrics)
    } else {
        let mut renderer = Renderer::with_context(ctx, &scene)?;
        let image = renderer.render()?;
        // The PNG is encoded and flushed to disk while the renderer and
        // the device are torn down (on lavapipe 6-12 ms and 14-27 ms,
        // docs/performance.md change 32): both are done before the command
        // says anything or returns.
        std::thread::scope(|s| {
            let written = s.spawn(|| write_png(&image, &output));
            drop(renderer);
            written
                .join()
                .unwrap_or_else(|panic| std::panic::resume_unwind(panic))
        })?;
        None
    };
    print_wrote(&output, &scene, start);
    if let Some(metrics) = metrics {
        mirage::say!(
            "reference: {}, FLIP heatmap: {}",
            paths.reference.display(),
            paths.heatmap.display()
        );
        mirage::say!("{metrics}");
    }
    if counts.total() > 0 {
        mirage::tell!(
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

pub fn reference(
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
    check_not_texture(&output, &scene)?;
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

/// Refuses an output that is the scene file or one of the textures the
/// scene was read with (the built-in showcase's are compiled in, so none
/// is on disk).
fn check_not_texture(output: &Path, scene: &Scene) -> Result<(), Error> {
    if scene.source == Path::new(mirage::scene::files::SHOWCASE_NAME) {
        return Ok(());
    }
    let reads: Vec<&Path> = std::iter::once(scene.source.as_path())
        .chain(scene.textures.iter().map(|t| t.path.as_path()))
        .collect();
    mirage::output::check_not_input(output, "image", &reads)
}

/// Says where the image went (absolute, so it can be found from anywhere),
/// its size and how long the command took.
pub fn print_wrote(output: &Path, scene: &Scene, start: Instant) {
    let shown = std::fs::canonicalize(output).unwrap_or_else(|_| output.to_path_buf());
    mirage::say!(
        "wrote {} ({}x{}) in {:.2} s",
        shown.display(),
        scene.render.width,
        scene.render.height,
        start.elapsed().as_secs_f64()
    );
}

/// Ray tracing shows a progress bar only where someone can watch it.
pub fn progress_bar() -> bool {
    std::io::IsTerminal::is_terminal(&std::io::stderr())
}

pub fn compare(
    reference: &Path,
    test: &Path,
    heatmap: Option<&Path>,
    max_flip: Option<f32>,
) -> Result<(), Error> {
    if let Some(path) = heatmap {
        check_png_path(path)?;
        mirage::output::check_not_input(path, "heatmap", &[reference, test])?;
    }
    if let Some(max) = max_flip.filter(|m| !(0.0..=1.0).contains(m)) {
        return Err(Error::Usage(format!(
            "--max-flip {max}: FLIP lies between 0 and 1"
        )));
    }
    let with_heatmap = heatmap.is_some();
    let (a, b) = mirage::compare::load_pair(reference, test, |w, h| {
        mirage::compare::working_memory(w, h, with_heatmap)
    })?;
    let metrics = match heatmap {
        Some(path) => {
            let (metrics, map) = mirage::compare::compare_with_heatmap(&a, &b)?;
            drop((a, b));
            mirage::say!("{metrics}");
            write_png(&map, path)?;
            mirage::say!("heatmap: {}", path.display());
            metrics
        }
        None => {
            let metrics = mirage::compare::compare(&a, &b)?;
            mirage::say!("{metrics}");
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

pub fn bench(
    scene_path: &Path,
    size: Option<(u32, u32)>,
    bounces: Option<BounceList>,
    options: mirage::bench::Options,
) -> Result<(), Error> {
    let mut scene = load_scene(Some(scene_path), size, None)?;
    let render = RenderOptions {
        draw_counts: options.passes,
        ..RenderOptions::default()
    };
    match bounces {
        Some(BounceList(list)) => {
            // Refuse a count the renderer would refuse before any GPU work, with
            // the flag's name. The sweep sets each count itself, so the one left
            // on the scene does not matter.
            for &b in &list {
                scene.set_bounces(b)?;
            }
            mirage::put!(
                "{}",
                mirage::bench::sweep_bounces(&scene, &render, &list, options)?
            )
        }
        None => mirage::put!("{}", mirage::bench::run(&scene, &render, options)?),
    }
    Ok(())
}

pub fn view(options: mirage::viewer::ViewerOptions) -> Result<(), Error> {
    if let Some(path) = &options.keyframes {
        // Written at the end of the run: refused before it, as --screenshot is.
        mirage::output::check_output_path(path)?;
    }
    if let Some(&k) = options
        .keyframe_at
        .iter()
        .find(|&&k| k == 0 || options.frames.is_some_and(|n| k > n))
    {
        return Err(Error::Usage(format!(
            "--keyframe-at {k}: a keyframe is added after frame 1 to {} of the run",
            options
                .frames
                .map_or("the last".to_string(), |n| n.to_string())
        )));
    }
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
