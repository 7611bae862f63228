//! `mirage bench`: median frame times of each applicable technique, measured
//! in one run on one device, reported as ratios to the scene with reflections
//! off and, with `--vs-reference`, to the reference ray tracer's time for the
//! same image. Timings are never asserted in tests.

use std::fmt;
use std::time::{Duration, Instant};

use crate::error::Result;
use crate::render::portal::Kind;
use crate::render::timing::PASSES;
use crate::scene::{ReflectTechnique, RefractTechnique, Scene};
use crate::{RenderOptions, Renderer};

/// Frames rendered before timing starts (pipeline caches, allocations, JIT).
pub const WARM_UP: usize = 5;

/// One row of the table.
#[derive(Debug, Clone)]
pub struct Row {
    /// "off", the technique's name, or the bounce count.
    pub name: String,
    /// Median frame time.
    pub median: Duration,
    /// Fastest frame.
    pub min: Duration,
    /// The first frame after the row's change (the first warm-up frame):
    /// it draws what later frames keep (cube maps) and makes new targets.
    pub first: Duration,
    /// Mirror paths drawn per depth in the last frame.
    pub paths: Vec<u32>,
    /// Median CPU time recording a frame's commands.
    pub record: Duration,
    /// Median GPU milliseconds of each of [`PASSES`], where timestamps work.
    pub passes: Option<Vec<f64>>,
    /// The main pass's triangles drawn and fragments shaded in the last
    /// frame, where the device counts them (pipeline statistics).
    pub counts: Option<[u64; 2]>,
    /// The bounce count the row was rendered with.
    pub bounces: u32,
    /// The reference tracer's time for the same image (`--vs-reference`).
    pub reference: Option<Duration>,
    /// Frames read back, one at a time and two in flight (`--in-flight`).
    pub read_back: Option<ReadBack>,
}

/// What `mirage bench` measures besides frame times.
#[derive(Debug, Clone, Copy)]
pub struct Options {
    /// Frames timed per row (at least one is).
    pub frames: usize,
    /// Print the GPU time of each pass and the CPU recording time.
    pub passes: bool,
    /// Also time the reference tracer on each row's image.
    pub vs_reference: bool,
    /// Also time frames read back to the host, one at a time and two in
    /// flight ([`ReadBack`]).
    pub in_flight: bool,
    /// Show which row is being timed on stderr (a terminal's): a bench of
    /// every technique of a large scene runs for minutes.
    pub progress: bool,
}

/// A progress bar of `len` steps named `name` on stderr, or a hidden one.
fn progress(bench: &Options, name: &str, len: usize) -> indicatif::ProgressBar {
    if !bench.progress {
        return indicatif::ProgressBar::hidden();
    }
    let bar = indicatif::ProgressBar::new(len as u64);
    bar.set_style(
        indicatif::ProgressStyle::with_template("bench {msg:<16} {bar:30} {pos}/{len} {elapsed}")
            .unwrap_or_else(|_| indicatif::ProgressStyle::default_bar()),
    );
    bar.set_message(name.to_string());
    bar
}

/// Mean time per frame of frames read back to the host as `mirage capture`
/// reads them (the copy back waited for, then converted to an RGB image),
/// one at a time and with two in flight: each frame planned, recorded and
/// submitted while the one before it is still on the GPU, then read.
#[derive(Debug, Clone, Copy)]
pub struct ReadBack {
    /// One frame at a time.
    pub serial: Duration,
    /// Two frames in flight.
    pub overlapped: Duration,
}

/// The result of a benchmark run.
#[derive(Debug, Clone)]
pub struct Report {
    /// The device, its driver and version, and the Vulkan version (`Context::driver`).
    pub device: String,
    /// Frame size.
    pub size: (u32, u32),
    /// Frames timed per row.
    pub frames: usize,
    /// "off" first, then each technique.
    pub rows: Vec<Row>,
    /// Whether the pass breakdown is shown.
    pub show_passes: bool,
}

/// [`ReadBack`] over `frames` frames each way.
fn read_back(renderer: &mut Renderer, frames: usize) -> Result<ReadBack> {
    let frames = frames.max(1);
    renderer.set_frames_in_flight(2);
    // The second slot's first frame makes its targets and its cube maps.
    renderer.submit_frame(1)?;
    renderer.finish_frame(1)?;
    let start = Instant::now();
    for _ in 0..frames {
        renderer.submit_frame(0)?;
        renderer.finish_frame(0)?;
        renderer.read_frame(0)?;
    }
    let serial = start.elapsed() / frames as u32;
    let start = Instant::now();
    renderer.submit_frame(0)?;
    for k in 1..=frames {
        if k < frames {
            renderer.submit_frame(k % 2)?;
        }
        renderer.finish_frame((k - 1) % 2)?;
        renderer.read_frame((k - 1) % 2)?;
    }
    let overlapped = start.elapsed() / frames as u32;
    renderer.set_frames_in_flight(1);
    Ok(ReadBack { serial, overlapped })
}

/// Times `frames` frames (after [`WARM_UP`]) with every virtual scene off and
/// with each planar refraction, cube-map, curved-reflector and planar mirror
/// technique the scene can use.
pub fn run(scene: &Scene, options: &RenderOptions, bench: Options) -> Result<Report> {
    let mut renderer = Renderer::new(scene, options)?;
    let device = renderer.context().driver().to_string();
    let mut rows = Vec::new();
    renderer.set_virtual_scenes(false);
    let mut off = time(&mut renderer, "off", &bench)?;
    off.bounces = 0; // with virtual scenes off, the image of bounces 0
    rows.push(off);
    renderer.set_virtual_scenes(true);
    renderer.set_bounces(scene.render.bounces.max(1))?;
    if renderer.has_planar_refractors() {
        for technique in [RefractTechnique::VirtualEye, RefractTechnique::Exact] {
            renderer.set_planar_refraction(technique);
            rows.push(time(&mut renderer, &technique.to_string(), &bench)?);
        }
    }
    let probes = renderer.probes();
    let curved = renderer.curved_reflectors();
    if probes.iter().any(|p| matches!(p.1, Kind::Refract(_))) {
        for technique in [
            RefractTechnique::EnvmapVertex,
            RefractTechnique::EnvmapPixel,
        ] {
            for &(object, kind, resolution, ior) in &probes {
                if let Kind::Refract(_) = kind {
                    renderer.set_probe(object, Kind::Refract(technique), resolution, ior);
                }
            }
            rows.push(time(&mut renderer, &technique.to_string(), &bench)?);
        }
    } else if !probes.is_empty() && curved.is_empty() {
        rows.push(time(&mut renderer, "envmap", &bench)?);
    }
    if !curved.is_empty() {
        for technique in [
            ReflectTechnique::Envmap,
            ReflectTechnique::Facets,
            ReflectTechnique::Interpolated,
            ReflectTechnique::Explosion,
        ] {
            for &(object, _, size) in &curved {
                renderer.set_curved(object, technique, size);
            }
            rows.push(time(&mut renderer, &technique.to_string(), &bench)?);
        }
    }
    if renderer.has_planar_mirrors() {
        for technique in [
            ReflectTechnique::Stencil,
            ReflectTechnique::StencilErase,
            ReflectTechnique::Texture,
        ] {
            renderer.set_planar_technique(technique);
            rows.push(time(&mut renderer, &technique.to_string(), &bench)?);
        }
    }
    finish(scene, device, rows, bench)
}

/// Times the scene's own techniques at each bounce count in `bounces`.
pub fn sweep_bounces(
    scene: &Scene,
    options: &RenderOptions,
    bounces: &[u32],
    bench: Options,
) -> Result<Report> {
    let mut renderer = Renderer::new(scene, options)?;
    let device = renderer.context().driver().to_string();
    let mut rows = Vec::new();
    for &b in bounces {
        renderer.set_bounces(b)?;
        rows.push(time(&mut renderer, &format!("bounces {b}"), &bench)?);
    }
    finish(scene, device, rows, bench)
}

/// Runs of the reference tracer timed per bounce count (its median is used).
const REFERENCE_RUNS: usize = 3;

/// The report of `rows`, with the reference tracer timed once per bounce
/// count they use when `bench.vs_reference`.
fn finish(scene: &Scene, device: String, mut rows: Vec<Row>, bench: Options) -> Result<Report> {
    if bench.vs_reference {
        let mut timed: Vec<(u32, Duration)> = Vec::new();
        for row in &mut rows {
            let known = timed.iter().find(|(b, _)| *b == row.bounces).map(|t| t.1);
            let time = match known {
                Some(t) => t,
                None => {
                    let bar = progress(&bench, &format!("reference (bounces {})", row.bounces), 1);
                    let t = time_reference(scene, row.bounces)?;
                    bar.finish_and_clear();
                    timed.push((row.bounces, t));
                    t
                }
            };
            row.reference = Some(time);
        }
    }
    Ok(Report {
        device,
        size: (scene.render.width, scene.render.height),
        frames: bench.frames,
        rows,
        show_passes: bench.passes,
    })
}

/// The median time of the reference tracer on `scene` at `bounces`, in this
/// process, without PNG encoding.
fn time_reference(scene: &Scene, bounces: u32) -> Result<Duration> {
    let mut scene = scene.clone();
    scene.set_bounces(bounces)?;
    let times = (0..REFERENCE_RUNS)
        .map(|_| {
            let start = Instant::now();
            let image = crate::reference::render(&scene, false);
            let elapsed = start.elapsed();
            std::hint::black_box(image);
            elapsed
        })
        .collect();
    Ok(median(times))
}

/// The middle value of `values` (the default of `T` when there are none).
fn median<T: Copy + Default + PartialOrd>(mut values: Vec<T>) -> T {
    values.sort_by(|a, b| a.partial_cmp(b).unwrap_or(std::cmp::Ordering::Equal));
    values.get(values.len() / 2).copied().unwrap_or_default()
}

fn time(renderer: &mut Renderer, name: &str, bench: &Options) -> Result<Row> {
    let frames = bench.frames;
    let bar = progress(bench, name, WARM_UP + frames.max(1));
    let first = renderer.time_frame()?.wall;
    bar.inc(1);
    for _ in 1..WARM_UP {
        renderer.time_frame()?;
        bar.inc(1);
    }
    let timed = (0..frames.max(1))
        .map(|_| {
            let t = renderer.time_frame();
            bar.inc(1);
            t
        })
        .collect::<Result<Vec<_>>>()?;
    bar.finish_and_clear();
    let walls: Vec<Duration> = timed.iter().map(|t| t.wall).collect();
    let min = walls.iter().copied().min().unwrap_or_default();
    // Each pass's median on its own, where every frame has timestamps.
    let passes = timed
        .iter()
        .map(|t| t.passes.clone())
        .collect::<Option<Vec<_>>>()
        .map(|all| {
            (0..PASSES.len())
                .map(|p| median(all.iter().filter_map(|t| t.get(p).copied()).collect()))
                .collect()
        });
    Ok(Row {
        name: name.to_string(),
        median: median(walls),
        min,
        first,
        paths: renderer.last_frame_stats().paths.clone(),
        record: median(timed.iter().map(|t| t.record).collect()),
        passes,
        counts: timed.last().and_then(|t| t.counts),
        bounces: renderer.bounces(),
        reference: None,
        read_back: bench
            .in_flight
            .then(|| read_back(renderer, frames))
            .transpose()?,
    })
}

impl fmt::Display for Report {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        writeln!(
            f,
            "{}x{} on {}, median of {} frames after {} warm-up (planning to fence, copy back included; \
             first: the first warm-up frame, which draws the cube maps later frames keep)",
            self.size.0, self.size.1, self.device, self.frames, WARM_UP
        )?;
        let base = self.rows.first();
        let base_name = base.map_or("off", |r| r.name.as_str());
        let with_reference = self.rows.iter().any(|r| r.reference.is_some());
        write!(
            f,
            // A space before the ratio's heading, which grows with the name.
            "{:<16}{:>12}{:>12}{:>12} {:>13}",
            "",
            "median ms",
            "min ms",
            "first ms",
            format!("vs {base_name}")
        )?;
        if with_reference {
            write!(f, "{:>14}{:>14}", "reference ms", "faster")?;
        }
        writeln!(f, "   mirror paths per depth")?;
        let base = base.map_or(1.0, |r| r.median.as_secs_f64());
        for r in &self.rows {
            let median = r.median.as_secs_f64();
            write!(
                f,
                "{:<16}{:>12.3}{:>12.3}{:>12.3}{:>13.2}x",
                r.name,
                median * 1e3,
                r.min.as_secs_f64() * 1e3,
                r.first.as_secs_f64() * 1e3,
                median / base,
            )?;
            if let Some(reference) = r.reference {
                let reference = reference.as_secs_f64();
                write!(f, "{:>14.1}{:>13.1}x", reference * 1e3, reference / median)?;
            }
            writeln!(f, "   {:?}", r.paths)?;
        }
        if self.show_passes {
            self.fmt_passes(f)?;
        }
        self.fmt_read_back(f)
    }
}

impl Report {
    /// The table of `--in-flight`, where the rows have it.
    fn fmt_read_back(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        if self.rows.iter().all(|r| r.read_back.is_none()) {
            return Ok(());
        }
        writeln!(
            f,
            "\nread back as capture does, mean ms per frame (one at a time; two in flight)"
        )?;
        writeln!(f, "{:<16}{:>12}{:>14}{:>12}", "", "one", "two", "ratio")?;
        for r in &self.rows {
            if let Some(b) = r.read_back {
                let (one, two) = (b.serial.as_secs_f64(), b.overlapped.as_secs_f64());
                writeln!(
                    f,
                    "{:<16}{:>12.3}{:>14.3}{:>11.2}x",
                    r.name,
                    one * 1e3,
                    two * 1e3,
                    one / two.max(1e-12)
                )?;
            }
        }
        Ok(())
    }

    /// The table of `--passes`: CPU recording time and each pass's GPU time.
    fn fmt_passes(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        writeln!(f, "\nmedian per pass, ms (CPU recording; GPU timestamps); the main pass's triangles and fragments")?;
        write!(f, "{:<16}{:>12}", "", "record")?;
        for pass in PASSES {
            write!(f, "{pass:>20}")?;
        }
        write!(f, "{:>12}{:>12}", "triangles", "fragments")?;
        let counted = self.rows.iter().any(|r| r.counts.is_some());
        writeln!(f)?;
        for r in &self.rows {
            write!(f, "{:<16}{:>12.3}", r.name, r.record.as_secs_f64() * 1e3)?;
            match &r.passes {
                Some(passes) => {
                    for ms in passes {
                        write!(f, "{ms:>20.3}")?;
                    }
                }
                None => write!(f, "{:>20}", "no timestamps")?,
            }
            match r.counts {
                Some([triangles, fragments]) => write!(f, "{triangles:>12}{fragments:>12}")?,
                None if counted => write!(f, "{:>12}{:>12}", "-", "-")?,
                None => {}
            }
            writeln!(f)?;
        }
        if counted && self.rows.iter().any(|r| r.counts.is_none()) {
            // Lavapipe of Mesa 22 crashes drawing `interpolated` views while
            // a statistics query is active (Context::statistics_crash_interpolated);
            // a count the driver had not made available ends the same way.
            writeln!(
                f,
                "-: not counted (this driver cannot count such frames: lavapipe of Mesa 22 \
                 crashes counting interpolated views)"
            )?;
        }
        Ok(())
    }
}
