//! The lab side of the viewer: the truth beside the frame, the technique
//! gallery and keyframes — what `View` does besides drawing its frame.

use std::path::{Path, PathBuf};
use std::sync::Arc;
use std::time::{Duration, Instant};

use ash::vk;

use super::gallery::Gallery;
use super::truth::{self, Key, Mode};
use super::view::View;
use super::ViewerOptions;
use crate::error::{Error, Result, VkContext};
use crate::gpu::{Context, Image};
use crate::output::write_png;
use crate::Scene;

impl View {
    /// What the reference of a `size` frame depends on now: the camera, the
    /// panel's bounces and refractive indices, the scene.
    pub(super) fn truth_key(&self, size: (u32, u32)) -> Key {
        let mut iors: Vec<(usize, f32)> = self
            .renderer
            .refractors()
            .into_iter()
            .map(|(o, _, ior)| (o, ior))
            .collect();
        iors.extend(
            self.renderer
                .probes()
                .into_iter()
                .filter(|p| matches!(p.1, crate::render::portal::Kind::Refract(_)))
                .map(|(o, _, _, ior)| (o, ior)),
        );
        Key {
            camera: self.controls.camera,
            bounces: self.renderer.bounces(),
            size,
            scene: self.scene_generation,
            iors,
        }
    }

    /// The scene, shared with the background tracers: copied once per scene
    /// (at its first use after a load or reload), not once per trace.
    pub(super) fn shared_scene(&mut self, scene: &Scene) -> Arc<Scene> {
        match &self.shared {
            Some((generation, shared)) if *generation == self.scene_generation => shared.clone(),
            _ => {
                let shared = Arc::new(scene.clone());
                self.shared = Some((self.scene_generation, shared.clone()));
                shared
            }
        }
    }

    /// Opens the gallery of `object` (None: closes it). An object no
    /// technique applies to opens nothing.
    pub(super) fn open_gallery(&mut self, object: Option<usize>) -> Result<()> {
        self.idle()?; // the old grid may be on screen in a frame in flight
        self.gallery_image = None;
        self.gallery = object
            .filter(|&o| !super::gallery::techniques(&self.renderer, o).is_empty())
            .map(Gallery::new);
        Ok(())
    }

    /// The object under the mouse (the first one the eye ray through that
    /// pixel meets, as the reference ray tracer finds it).
    pub(super) fn object_under_cursor(&self, scene: &Scene) -> Option<usize> {
        let (x, y) = self.input.cursor?;
        let (w, h) = self.renderer.size();
        let mut seen = scene.clone();
        seen.camera = self.controls.camera;
        (seen.render.width, seen.render.height) = (w, h);
        let (x, y) = (x.max(0.0) as u32, y.max(0.0) as u32);
        let (x, y) = (x.min(w.saturating_sub(1)), y.min(h.saturating_sub(1)));
        crate::reference::Reference::new(&seen).object_at(x, y)
    }

    /// Adds the current camera as a keyframe.
    pub(super) fn add_keyframe(&mut self) {
        self.keyframes.push(self.controls.camera);
        let c = self.controls.camera;
        crate::say!(
            "keyframe {}: eye {:?}, target {:?}, fov_y {:?}",
            self.keyframes.len(),
            c.eye.to_array(),
            c.target.to_array(),
            c.fov_y
        );
    }

    /// Writes the keyframes as a capture set (docs/capture.md) over the
    /// scene file, at the window's size and the current bounces.
    pub(super) fn save_keyframes(&self, options: &ViewerOptions) -> Result<()> {
        let Some(file) = &options.scene else {
            return Err(Error::Usage(
                "the built-in showcase has no scene file for a capture set to name;                  open scenes/showcase.toml to record keyframes"
                    .into(),
            ));
        };
        let file = std::fs::canonicalize(file).map_err(|source| Error::Io {
            path: file.clone(),
            source,
        })?;
        let (w, h) = self.renderer.size();
        let text = crate::capture::keyframes::capture_set(
            &file,
            (w, h),
            self.renderer.bounces(),
            &self.keyframes,
        );
        let path = keyframes_path(options);
        crate::output::write_atomically(&path, text.as_bytes())?;
        crate::say!(
            "wrote {} ({} keyframes; mirage capture {} -o DIR renders them)",
            path.display(),
            self.keyframes.len(),
            path.display()
        );
        Ok(())
    }

    /// Keeps the background reference in step with what is on screen:
    /// restarts it when its key changes, gives the heatmap its real-time
    /// frame, and uploads what is new to show.
    pub(super) fn follow_truth(&mut self, scene: &Scene, extent: vk::Extent2D) -> Result<()> {
        self.truth.poll();
        let size = (extent.width, extent.height);
        let wanted = (self.truth.mode != Mode::RealTime)
            .then(|| (self.truth_key(size), self.shared_scene(scene)));
        self.truth.follow(wanted);
        if self.truth.needs_frame() {
            // Once per key, when the full-size reference is in: the frame as
            // `mirage render` makes it, to compare with.
            self.idle()?;
            let frame = self.renderer.render()?;
            self.truth.compare_with(frame);
        }
        // Worked out only while a gallery is open: no cost per frame otherwise.
        let inputs = self
            .gallery
            .is_some()
            .then(|| (self.truth_key(size), self.shared_scene(scene)));
        if let (Some(g), Some((key, base))) = (&mut self.gallery, inputs) {
            g.update(&self.ctx, &base, key, &self.renderer)?;
            if g.take_changed() {
                // The old grid may be on screen in a frame still in flight.
                if self.gallery_image.is_some() {
                    // SAFETY: plain wait.
                    unsafe { self.ctx.device().device_wait_idle() }.ctx("waiting for the GPU")?;
                }
                self.gallery_image = match &g.image {
                    Some(image) => Some(upload_for_blit(&self.ctx, image)?),
                    None => None,
                };
            }
        }
        if self.truth.take_changed() {
            // The old image may be in a frame still in flight (while the
            // camera moves there is none: no wait, frames stay in flight).
            if self.truth_image.is_some() {
                self.idle()?;
            }
            self.truth_image = match self.truth.overlay() {
                Some(image) => Some(upload_for_blit(&self.ctx, image)?),
                None => None,
            };
            if self.truth.complete() && self.truth_image.is_some() {
                // For scripts (and the tests): from the next frame on, the
                // window shows the finished comparison.
                crate::say!("# truth: {} complete on screen", self.truth.mode.name());
            }
        }
        Ok(())
    }

    /// The frame as `mirage render` writes it: same renderer, camera and size.
    /// In split or heatmap mode, what the window shows once the reference is
    /// complete (waited for): the halves of the frame and the reference, or
    /// their FLIP heatmap.
    pub(super) fn screenshot(&mut self, path: &Path, scene: &Scene) -> Result<()> {
        self.idle()?;
        let image = self.renderer.render()?;
        let image = match self.truth.mode {
            Mode::RealTime => image,
            mode => {
                let (w, h) = image.dimensions();
                let key = self.truth_key((w, h));
                let base = self.shared_scene(scene);
                self.truth.want(key, &base);
                let deadline = Instant::now() + Duration::from_secs(600);
                while !self.truth.complete() {
                    if Instant::now() > deadline {
                        return Err(Error::Timeout {
                            what: "the reference for the screenshot",
                            seconds: 600.0,
                        });
                    }
                    if self.truth.needs_frame() {
                        self.truth.compare_with(image.clone());
                    }
                    std::thread::sleep(Duration::from_millis(10));
                    self.truth.poll();
                }
                match (mode, &self.truth.reference, &self.truth.heat) {
                    (Mode::Split, Some((reference, true)), _) => {
                        truth::split(&image, reference, self.truth.divider)
                    }
                    (_, _, Some((heat, _))) => heat.clone(),
                    _ => image,
                }
            }
        };
        write_png(&image, path)
    }
}

/// `image` as an image to blit onto the window.
pub(super) fn upload_for_blit(ctx: &Arc<Context>, image: &image::RgbImage) -> Result<Image> {
    let rgba = image::DynamicImage::ImageRgb8(image.clone()).into_rgba8();
    let (w, h) = rgba.dimensions();
    crate::gpu::upload::blit_source_rgba8(ctx, "overlay", w, h, rgba.as_raw())
}

/// Where the keyframes are saved: `--keyframes`, else
/// `mirage-keyframes.toml` in the current directory.
pub(super) fn keyframes_path(options: &ViewerOptions) -> PathBuf {
    options
        .keyframes
        .clone()
        .unwrap_or_else(|| PathBuf::from("mirage-keyframes.toml"))
}
