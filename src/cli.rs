//! The `mirage` command line's arguments: every command and flag, and the
//! parsers that refuse a bad value before any work (exit 2, the flag named).

use std::path::PathBuf;

use clap::{Parser, Subcommand};
use mirage::scene::{ReflectTechnique, RefractTechnique};

/// Classic real-time reflection and refraction on Vulkan, measured against a
/// ray-traced ground truth. With no command, renders the built-in showcase to
/// showcase.png.
#[derive(Parser)]
#[command(name = "mirage", version, about, disable_version_flag = true)]
pub struct Cli {
    #[command(subcommand)]
    pub command: Option<Command>,
    /// Print the version; with -v also the Vulkan device and driver that
    /// would be used (what decides the pixels of a capture).
    #[arg(short = 'V', long)]
    pub version: bool,
    /// Log more (-v: info, -vv: debug). RUST_LOG overrides.
    #[arg(short, long, action = clap::ArgAction::Count, global = true)]
    pub verbose: u8,
}

/// `mirage capture --help`'s exit statuses (CI steps branch on them).
const CAPTURE_EXIT: &str = "Exit status:
  0  every capture was rendered or up to date
  1  a capture failed (listed, and in index.json; the others are written), or a runtime error
  2  bad usage or a bad capture set, refused before anything renders or is written";

/// `mirage diff --help`'s exit statuses.
const DIFF_EXIT: &str = "Exit status:
  0  every image is within its threshold (or --bless made the base the new run)
  1  an image is over its threshold, cannot be compared, is missing or new, or a capture
     failed (a bless of such a run is refused); or a runtime error
  2  bad usage or input (a run that does not exist, an output onto an input), refused
     before anything is compared or written";

#[derive(Subcommand)]
pub enum Command {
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
    /// the split (or drag it); K: add a keyframe; G or Ctrl+click: technique
    /// gallery of the object under the cursor; Tab: show or hide the panel;
    /// Esc: quit. The scene file is reloaded when it changes.
    View {
        /// The scene file.
        scene: Option<PathBuf>,
        /// Initial window size WxH.
        #[arg(long, value_parser = parse_window_size)]
        size: Option<(u32, u32)>,
        /// Turn on the Vulkan validation layer.
        #[arg(long)]
        validate: bool,
        /// Scripted run: close after N frames (printing the final camera).
        #[arg(long, value_name = "N", value_parser = clap::value_parser!(u32).range(1..))]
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
        /// Where the panel saves K's keyframes as a capture set (default
        /// mirage-keyframes.toml); a scripted run saves them at its end only
        /// when this is given.
        #[arg(long, value_name = "SET.toml")]
        keyframes: Option<PathBuf>,
        /// Scripted run: add a keyframe after each of these frames (a
        /// comma-separated list), each with a screenshot keyframe-K.png
        /// (K: the keyframe's number, from 1).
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
        /// Frames timed per technique (30 to 100000).
        #[arg(long, default_value_t = 30, value_parser = clap::value_parser!(u32).range(30..=100000))]
        frames: u32,
        /// Also print each pass's GPU time (timestamps), the CPU time spent
        /// recording a frame and, where the device counts them, the main
        /// pass's triangles and fragments.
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
    #[command(after_help = CAPTURE_EXIT)]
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
    #[command(after_help = DIFF_EXIT)]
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
        /// Make the base match the new run, once the report has been looked
        /// at: copy the new images that changed (and the new ones) over it,
        /// and drop those the new run no longer has; exits 0. A run with
        /// failed captures is refused (exit 1).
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
        /// that would take too long); the page lists what was left out. One
        /// that names no row is refused before anything is measured.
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

pub fn parse_planar_refraction(s: &str) -> Result<RefractTechnique, String> {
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
pub struct BounceList(pub Vec<u32>);

/// The most bounce counts one `--bounces` list may name (the scene's limit on
/// bounces is far lower; this only keeps a huge range from filling memory).
pub const MAX_BOUNCE_LIST: usize = 256;

pub fn parse_list(s: &str) -> Result<BounceList, String> {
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
    // A count twice would only be timed twice.
    let mut seen = std::collections::HashSet::new();
    if let Some(b) = out.iter().find(|&&b| !seen.insert(b)) {
        return Err(format!("`{s}` names bounces {b} twice"));
    }
    Ok(BounceList(out))
}

/// `--seconds` of `mirage view`: a finite, positive number of seconds.
pub fn parse_seconds(s: &str) -> Result<f32, String> {
    match s.trim().parse::<f32>() {
        Ok(v) if v.is_finite() && v > 0.0 => Ok(v),
        Ok(v) if v == f32::INFINITY => Err(format!(
            "`{s}` is more seconds than a 32-bit float holds (3.4e38)"
        )),
        _ => Err(format!("`{s}` is not a positive number of seconds")),
    }
}

/// `--orbit` of `mirage view`: a finite number of degrees per frame.
pub fn parse_degrees(s: &str) -> Result<f32, String> {
    match s.trim().parse::<f32>() {
        Ok(v) if v.is_finite() && v.abs() <= 360.0 => Ok(v),
        _ => Err(format!(
            "`{s}` is not a number of degrees between -360 and 360"
        )),
    }
}

pub fn parse_truth(s: &str) -> Result<mirage::viewer::truth::Mode, String> {
    mirage::viewer::truth::Mode::parse(s)
        .ok_or_else(|| format!("{s:?}: the truth modes are off, split and heatmap"))
}

/// An image size WxH: each side at most a scene's [render] size may be
/// (a device may allow less, which the renderer says when it makes the
/// image).
pub fn parse_size(s: &str) -> Result<(u32, u32), String> {
    size_within(s, mirage::scene::MAX_IMAGE_SIDE)
}

/// The largest window side `mirage view` opens (X11's coordinates are 16-bit
/// signed, and winit panics past 65535; Vulkan devices draw at most 16384 or
/// 32768 pixels a side).
const MAX_WINDOW_SIDE: u32 = 32767;

/// A window size WxH (`mirage view --size`).
pub fn parse_window_size(s: &str) -> Result<(u32, u32), String> {
    size_within(s, MAX_WINDOW_SIDE)
}

fn size_within(s: &str, max: u32) -> Result<(u32, u32), String> {
    let (w, h) = s
        .split_once(['x', 'X'])
        .ok_or_else(|| format!("`{s}` is not WxH, e.g. 320x180"))?;
    let out_of_range = || format!("`{s}`: width and height must be between 1 and {max}");
    let parse = |v: &str| match v.trim().parse::<u32>() {
        Ok(n) if (1..=max).contains(&n) => Ok(n),
        Ok(_) => Err(out_of_range()),
        // Digits too many for a u32 are a number out of range, not a typo.
        Err(_) if !v.trim().is_empty() && v.trim().bytes().all(|b| b.is_ascii_digit()) => {
            Err(out_of_range())
        }
        Err(_) => Err(format!("`{s}` is not WxH, e.g. 320x180")),
    };
    Ok((parse(w)?, parse(h)?))
}

/// What `mirage render` (or plain `mirage`) was asked to do, besides the scene.
#[derive(clap::Args, Default)]
pub struct RenderJob {
    /// Output PNG [default: the scene's name with .png, in the current directory].
    #[arg(short, long)]
    pub output: Option<PathBuf>,
    /// Image size WxH, overriding [render] width and height.
    #[arg(long, value_parser = parse_size)]
    pub size: Option<(u32, u32)>,
    /// Turn on the Vulkan validation layer (as MIRAGE_VALIDATION=1 does).
    #[arg(long)]
    pub validate: bool,
    /// Most mirror reflections per path, overriding [render] bounces.
    #[arg(long, value_name = "N")]
    pub bounces: Option<u32>,
    /// Draw every planar mirror (stencil, stencil-erase, texture) or every
    /// curved reflector (envmap, facets, interpolated, explosion) with this technique.
    #[arg(long, value_name = "TECH", value_parser = ReflectTechnique::parse)]
    pub reflect: Option<ReflectTechnique>,
    /// Draw every planar refractor with this technique: virtual-eye or exact.
    #[arg(long, value_name = "TECH", value_parser = parse_planar_refraction)]
    pub refract: Option<RefractTechnique>,
    /// Also ray trace the reference, write it as OUT-reference.png with a FLIP
    /// heatmap OUT-flip.png, and print how the two differ.
    #[arg(long)]
    pub compare: bool,
}
