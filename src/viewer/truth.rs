//! The truth beside the frame: the reference ray tracer's image of the
//! viewer's camera, traced on background threads while the window stays
//! live, shown split against the real-time frame or as their FLIP heatmap.
//!
//! A trace goes in three steps — a quarter, half, then the full size — each
//! shown as soon as it is done. Whatever the reference depends on (camera,
//! bounces, window size, the scene itself) is its [`Key`]; when the key
//! changes the trace in progress is cancelled within a row and a new one
//! starts. The heatmap is computed, also off the render thread, once the
//! full-size reference is there.

use std::sync::atomic::{AtomicU64, Ordering};
use std::sync::mpsc::{channel, Receiver, Sender};
use std::sync::Arc;
use std::thread::JoinHandle;

use image::RgbImage;

use crate::scene::{Camera, Scene};

/// What the window shows.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum Mode {
    /// The real-time frame only.
    #[default]
    RealTime,
    /// Real-time left of the divider, the reference right of it.
    Split,
    /// The FLIP heatmap of the real-time frame against the reference.
    Heatmap,
}

impl Mode {
    /// Every mode, in the order the key cycles through them.
    pub const ALL: [Mode; 3] = [Mode::RealTime, Mode::Split, Mode::Heatmap];

    /// The next mode (the `T` key).
    pub fn next(self) -> Mode {
        match self {
            Mode::RealTime => Mode::Split,
            Mode::Split => Mode::Heatmap,
            Mode::Heatmap => Mode::RealTime,
        }
    }

    /// Its name on the command line and in the panel.
    pub fn name(self) -> &'static str {
        match self {
            Mode::RealTime => "off",
            Mode::Split => "split",
            Mode::Heatmap => "heatmap",
        }
    }

    /// The mode named `text` (see [`Mode::name`]).
    pub fn parse(text: &str) -> Option<Mode> {
        Mode::ALL.into_iter().find(|m| m.name() == text)
    }
}

/// Everything the reference image depends on.
#[derive(Debug, Clone, PartialEq)]
pub struct Key {
    /// The viewer's camera.
    pub camera: Camera,
    /// `render.bounces` as the panel has it.
    pub bounces: u32,
    /// The frame's size.
    pub size: (u32, u32),
    /// Bumped at every scene reload.
    pub scene: u64,
    /// Refractive indices set in the panel, per object.
    pub iors: Vec<(usize, f32)>,
}

impl Key {
    /// `scene` as this key sees it: its camera, bounces, size, and the
    /// panel's refractive indices (each changed object gets a material of
    /// its own, so objects sharing its material keep theirs).
    pub fn scene(&self, scene: &Scene) -> Scene {
        let mut s = scene.clone();
        s.camera = self.camera;
        s.render.bounces = self.bounces;
        (s.render.width, s.render.height) = self.size;
        for &(object, ior) in &self.iors {
            let Some(m) = s.objects.get(object).map(|o| o.material) else {
                continue;
            };
            if s.materials[m].ior != ior {
                let mut own = s.materials[m].clone();
                own.ior = ior;
                s.materials.push(own);
                s.objects[object].material = s.materials.len() - 1;
            }
        }
        s
    }
}

/// Counts of traces, for the panel and the tests.
#[derive(Debug, Default)]
pub struct Stats {
    /// Traces begun.
    pub started: AtomicU64,
    /// Traces that reached the full size.
    pub finished: AtomicU64,
    /// Traces given up because the key changed.
    pub cancelled: AtomicU64,
}

enum Job {
    /// Trace `base` as `key` sees it. The scene is shared, not copied, so a
    /// camera that moves every frame costs the render thread no clone; the
    /// worker makes the one copy a trace it starts needs.
    Trace {
        generation: u64,
        key: Key,
        base: Arc<Scene>,
    },
    Heatmap {
        generation: u64,
        reference: RgbImage,
        frame: RgbImage,
    },
}

enum Done {
    Level {
        generation: u64,
        image: RgbImage,
        full: bool,
    },
    Heat {
        generation: u64,
        image: RgbImage,
        mean: f32,
    },
}

/// The background tracer and what it has delivered for the current key.
pub struct Truth {
    /// What the window shows.
    pub mode: Mode,
    /// Where the split is, as a fraction of the width from the left.
    pub divider: f32,
    key: Option<Key>,
    generation: Arc<AtomicU64>,
    /// Trace counts.
    pub stats: Arc<Stats>,
    jobs: Option<Sender<Job>>,
    results: Receiver<Done>,
    worker: Option<JoinHandle<()>>,
    /// The latest reference for the current key, and whether it is full size.
    pub reference: Option<(RgbImage, bool)>,
    /// The heatmap and FLIP mean for the current key.
    pub heat: Option<(RgbImage, f32)>,
    heat_asked: bool,
    /// Something new to show since [`Truth::take_changed`] last said so.
    changed: bool,
}

/// Sizes a trace goes through, as divisors of the frame's size.
const STEPS: [u32; 3] = [4, 2, 1];

impl Truth {
    /// Starts the worker (idle until a mode other than real-time asks).
    pub fn new(mode: Mode) -> Truth {
        let (jobs, inbox) = channel::<Job>();
        let (outbox, results) = channel::<Done>();
        let generation = Arc::new(AtomicU64::new(0));
        let stats = Arc::new(Stats::default());
        let worker = {
            let (generation, stats) = (generation.clone(), stats.clone());
            std::thread::Builder::new()
                .name("mirage-truth".into())
                .spawn(move || work(&inbox, &outbox, &generation, &stats))
                .ok()
        };
        Truth {
            mode,
            divider: 0.5,
            key: None,
            generation,
            stats,
            jobs: worker.is_some().then_some(jobs),
            results,
            worker,
            reference: None,
            heat: None,
            heat_asked: false,
            changed: false,
        }
    }

    /// Called each frame with what the reference would depend on now: a new
    /// key cancels the trace in progress and starts another.
    pub fn want(&mut self, key: Key, base: &Arc<Scene>) {
        if self.mode == Mode::RealTime {
            self.release();
            return;
        }
        if self.key.as_ref() == Some(&key) {
            return;
        }
        let generation = self.generation.fetch_add(1, Ordering::SeqCst) + 1;
        self.key = Some(key.clone());
        self.reference = None;
        self.heat = None;
        self.heat_asked = false;
        self.changed = true;
        self.send(Job::Trace {
            generation,
            key,
            base: base.clone(),
        });
    }

    /// What the viewer calls every frame, with what it wants traced where
    /// the mode traces (`None` in real-time mode, where nothing is worked
    /// out for it): [`Truth::release`] in real-time mode, else
    /// [`Truth::want`]. Switched back to real time, the overlay stayed on
    /// screen: the viewer asked nothing then, so nothing was released.
    pub fn follow(&mut self, wanted: Option<(Key, Arc<Scene>)>) {
        match wanted {
            _ if self.mode == Mode::RealTime => self.release(),
            Some((key, base)) => self.want(key, &base),
            None => {}
        }
    }

    /// Drops what was traced or is on screen (real-time mode): a later
    /// `take_changed` says so, and the window shows the live frame again.
    pub fn release(&mut self) {
        if self.key.is_some() || self.reference.is_some() || self.heat.is_some() {
            self.generation.fetch_add(1, Ordering::SeqCst);
            self.key = None;
            self.reference = None;
            self.heat = None;
            self.heat_asked = false;
            self.changed = true;
        }
    }

    /// Forgets the key, so the next [`Truth::want`] traces again (a
    /// technique changed: the real-time frame, hence the heatmap, did).
    pub fn invalidate(&mut self) {
        self.key = None;
    }

    fn send(&mut self, job: Job) {
        if let Some(jobs) = &self.jobs {
            if jobs.send(job).is_err() {
                log::error!("the background reference tracer stopped");
                self.jobs = None;
            }
        }
    }

    /// Takes what the worker delivered for the current key.
    pub fn poll(&mut self) {
        let current = self.generation.load(Ordering::SeqCst);
        while let Ok(done) = self.results.try_recv() {
            match done {
                Done::Level {
                    generation,
                    image,
                    full,
                } if generation == current => {
                    self.reference = Some((image, full));
                    self.changed = true;
                }
                Done::Heat {
                    generation,
                    image,
                    mean,
                } if generation == current => {
                    self.heat = Some((image, mean));
                    self.changed = true;
                }
                _ => {} // for a key that is gone
            }
        }
    }

    /// The full-size reference, when the heatmap still needs a real-time
    /// frame to compare it with (the caller renders one and calls
    /// [`Truth::compare_with`]).
    pub fn needs_frame(&self) -> bool {
        self.mode == Mode::Heatmap && !self.heat_asked && matches!(self.reference, Some((_, true)))
    }

    /// Starts the heatmap of `frame` against the full-size reference.
    pub fn compare_with(&mut self, frame: RgbImage) {
        let Some((reference, true)) = &self.reference else {
            return;
        };
        self.heat_asked = true;
        let job = Job::Heatmap {
            generation: self.generation.load(Ordering::SeqCst),
            reference: reference.clone(),
            frame,
        };
        self.send(job);
    }

    /// Whether there is something new to show (and clears the flag).
    pub fn take_changed(&mut self) -> bool {
        std::mem::take(&mut self.changed)
    }

    /// The image to show over the frame in the current mode, if there is one.
    pub fn overlay(&self) -> Option<&RgbImage> {
        match self.mode {
            Mode::RealTime => None,
            Mode::Split => self.reference.as_ref().map(|(i, _)| i),
            Mode::Heatmap => self.heat.as_ref().map(|(i, _)| i),
        }
    }

    /// Whether everything the mode shows is there at full size.
    pub fn complete(&self) -> bool {
        match self.mode {
            Mode::RealTime => true,
            Mode::Split => matches!(self.reference, Some((_, true))),
            Mode::Heatmap => self.heat.is_some(),
        }
    }

    /// One line for the panel.
    pub fn status(&self) -> String {
        let s = &self.stats;
        let progress = match (&self.reference, &self.heat) {
            (_, Some((_, mean))) => format!("FLIP mean {mean:.5}"),
            (Some((image, true)), None) => {
                format!("reference {}x{}", image.width(), image.height())
            }
            (Some((image, false)), None) => {
                format!("reference {}x{}, refining", image.width(), image.height())
            }
            (None, None) => "tracing".into(),
        };
        format!(
            "{progress} · traces {} started, {} finished, {} cancelled",
            s.started.load(Ordering::Relaxed),
            s.finished.load(Ordering::Relaxed),
            s.cancelled.load(Ordering::Relaxed)
        )
    }
}

impl Drop for Truth {
    fn drop(&mut self) {
        // Cancel what runs, close the queue, and wait (within a row).
        self.generation.fetch_add(1, Ordering::SeqCst);
        self.jobs = None;
        if let Some(worker) = self.worker.take() {
            let _ = worker.join();
        }
    }
}

/// The worker: traces the latest job's scene step by step, and computes
/// heatmaps; a job for an old key is skipped.
fn work(inbox: &Receiver<Job>, outbox: &Sender<Done>, generation: &AtomicU64, stats: &Stats) {
    // One core is left to the real-time renderer (a CPU driver renders on
    // the others' threads too, but never starves).
    let threads =
        std::thread::available_parallelism().map_or(1, |n| n.get().saturating_sub(1).max(1));
    let Ok(pool) = rayon::ThreadPoolBuilder::new()
        .num_threads(threads)
        .thread_name(|i| format!("mirage-truth-{i}"))
        .build()
    else {
        log::error!("cannot start the background reference tracer's threads");
        return;
    };
    while let Ok(job) = inbox.recv() {
        let live = |g: u64| generation.load(Ordering::SeqCst) == g;
        match job {
            Job::Trace {
                generation: g,
                key,
                base,
            } => {
                if !live(g) {
                    continue; // superseded before it began
                }
                stats.started.fetch_add(1, Ordering::SeqCst);
                let mut scene = key.scene(&base);
                if !pool.install(|| trace_steps(&mut scene, g, outbox, &live, stats)) {
                    stats.cancelled.fetch_add(1, Ordering::SeqCst);
                }
            }
            Job::Heatmap {
                generation: g,
                reference,
                frame,
            } => {
                if !live(g) {
                    continue;
                }
                let done =
                    pool.install(|| crate::compare::compare_with_heatmap(&reference, &frame));
                match done {
                    Ok((metrics, image)) => {
                        let _ = outbox.send(Done::Heat {
                            generation: g,
                            image,
                            mean: metrics.flip_mean,
                        });
                    }
                    Err(e) => log::error!("the heatmap failed: {e}"),
                }
            }
        }
    }
}

/// Traces `scene` at each of [`STEPS`] (resizing it in place), sending each
/// image; false when cancelled on the way. A trace is counted finished
/// before its full-size image is sent, so whoever sees that image sees the
/// count too.
fn trace_steps(
    scene: &mut Scene,
    g: u64,
    outbox: &Sender<Done>,
    live: &(dyn Fn(u64) -> bool + Sync),
    stats: &Stats,
) -> bool {
    let (w, h) = (scene.render.width, scene.render.height);
    for divisor in STEPS {
        scene.render.width = (w / divisor).max(1);
        scene.render.height = (h / divisor).max(1);
        let cancelled = || !live(g);
        let Some(image) = crate::reference::render_unless(scene, &cancelled) else {
            return false;
        };
        let full = divisor == 1;
        if full {
            stats.finished.fetch_add(1, Ordering::SeqCst);
        }
        if outbox
            .send(Done::Level {
                generation: g,
                image,
                full,
            })
            .is_err()
        {
            return false;
        }
    }
    true
}

/// `frame` with the columns from `divider` (a fraction of the width) on
/// taken from `reference` (the same size): what split mode shows.
pub fn split(frame: &RgbImage, reference: &RgbImage, divider: f32) -> RgbImage {
    let mut out = frame.clone();
    let column = split_column(frame.width(), divider);
    for (x, y, p) in out.enumerate_pixels_mut() {
        if x >= column {
            if let Some(r) = reference.get_pixel_checked(x, y) {
                *p = *r;
            }
        }
    }
    out
}

/// The first column of the reference's side for a frame `width` wide.
pub fn split_column(width: u32, divider: f32) -> u32 {
    ((divider.clamp(0.0, 1.0) * width as f32).round() as u32).min(width)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn modes_cycle_and_parse_by_name() {
        assert_eq!(Mode::RealTime.next().next().next(), Mode::RealTime);
        for m in Mode::ALL {
            assert_eq!(Mode::parse(m.name()), Some(m));
        }
        assert_eq!(Mode::parse("sideways"), None);
    }

    fn glass_scene() -> Scene {
        Scene::from_toml(
            GLASS,
            std::path::Path::new("t.toml"),
            crate::scene::Files::disk("."),
        )
        .unwrap()
    }

    /// Back to real-time, the trace stops and what was shown goes.
    #[test]
    fn switching_to_real_time_clears_the_overlay() {
        let scene = glass_scene();
        let key = Key {
            camera: scene.camera,
            bounces: 1,
            size: (32, 18),
            scene: 0,
            iors: Vec::new(),
        };
        let scene = Arc::new(scene);
        let mut truth = Truth::new(Mode::Split);
        truth.want(key.clone(), &scene);
        let deadline = std::time::Instant::now() + std::time::Duration::from_secs(60);
        while !truth.complete() && std::time::Instant::now() < deadline {
            std::thread::sleep(std::time::Duration::from_millis(5));
            truth.poll();
        }
        assert!(truth.overlay().is_some(), "{}", truth.status());
        assert_eq!(truth.stats.finished.load(Ordering::SeqCst), 1);
        truth.take_changed();
        truth.mode = Mode::RealTime;
        // As the viewer does each frame (it asked nothing in real-time mode,
        // and the last overlay stayed on screen).
        truth.follow(None);
        assert!(truth.take_changed(), "the overlay would stay on screen");
        assert!(truth.overlay().is_none() && truth.reference.is_none());
    }

    const GLASS: &str = r#"
[camera]
eye = [0.0, 1.0, 4.0]
target = [0.0, 0.0, 0.0]
[materials.glass]
diffuse = [0.0, 0.0, 0.0]
transmittance = [1.0, 1.0, 1.0]
ior = 1.5
[[object]]
primitive = "sphere"
material = "glass"
[[object]]
primitive = "cube"
material = "glass"
translate = [2.0, 0.0, 0.0]
"#;

    #[test]
    fn a_panel_ior_reaches_only_its_own_object() {
        let scene = glass_scene();
        let key = Key {
            camera: scene.camera,
            bounces: 2,
            size: (64, 36),
            scene: 0,
            iors: vec![(0, 1.33), (1, 1.5)],
        };
        let traced = key.scene(&scene);
        let ior = |o: usize| traced.materials[traced.objects[o].material].ior;
        assert_eq!((ior(0), ior(1)), (1.33, 1.5));
        assert_eq!(traced.render.bounces, 2);
        assert_eq!((traced.render.width, traced.render.height), (64, 36));
        assert_eq!(scene.materials.len() + 1, traced.materials.len());
    }

    #[test]
    fn split_takes_the_reference_from_the_divider_on() {
        let a = RgbImage::from_pixel(10, 2, image::Rgb([1, 1, 1]));
        let b = RgbImage::from_pixel(10, 2, image::Rgb([9, 9, 9]));
        let s = split(&a, &b, 0.3);
        assert_eq!(s.get_pixel(2, 1).0, [1, 1, 1]);
        assert_eq!(s.get_pixel(3, 0).0, [9, 9, 9]);
        assert_eq!(split_column(10, 1.5), 10);
    }
}
