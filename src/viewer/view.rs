//! What exists while the window is open, and one frame of it: wait, acquire,
//! record the renderer's frame, blit it, draw the panel, present.

use std::collections::HashSet;
use std::path::PathBuf;
use std::sync::Arc;
use std::time::{Duration, Instant, SystemTime};

use ash::vk;
use winit::dpi::PhysicalSize;
use winit::event_loop::ActiveEventLoop;
use winit::keyboard::KeyCode;
use winit::window::Window;

use super::frame::{record_blit, record_present, Overlay};
use super::gallery::Gallery;
use super::lab::keyframes_path;
use super::truth::{self, Mode, Truth};
use super::ui::{Change, Ui};
use super::{modified, Controls, ViewerOptions, FRAMES_IN_FLIGHT, SCREENSHOT_KEY};
use crate::error::{Error, Result, VkContext};
use crate::gpu::swapchain::Swapchain;
use crate::gpu::sync::FrameSync;
use crate::gpu::{Context, Image};
use crate::output::write_png;
use crate::{Renderer, Scene};

/// Everything that exists while the window is open. Field order is drop
/// order: GPU objects, then the context (which destroys the surface), then
/// the window the surface belongs to.
pub(super) struct View {
    /// The reference on screen (split or heatmap), uploaded from `truth`.
    pub(super) truth_image: Option<Image>,
    pub(super) ui: Option<Ui>,
    /// One per frame in flight; `slot` is the one the next frame uses.
    pub(super) syncs: Vec<FrameSync>,
    pub(super) slot: usize,
    pub(super) swapchain: Option<Swapchain>,
    /// The swapchain no longer fits the window.
    pub(super) stale: bool,
    /// The window's inner size, as its last `Resized` said: asking the
    /// window each frame panics inside winit once it was destroyed from
    /// outside (X11's GetGeometry fails).
    pub(super) size: winit::dpi::PhysicalSize<u32>,
    /// Hidden (minimised, unmapped, covered): nothing is drawn.
    pub(super) occluded: bool,
    /// Swapchains made so far.
    pub(super) swapchains: u32,
    pub(super) renderer: Renderer,
    pub(super) ctx: Arc<Context>,
    pub(super) controls: Controls,
    pub(super) input: Input,
    pub(super) frames: u32,
    pub(super) started: Instant,
    pub(super) last_frame: Instant,
    pub(super) watched: Option<(PathBuf, Option<SystemTime>, Instant)>,
    /// The background reference and what the window shows of it.
    pub(super) truth: Truth,
    /// Bumped at each scene reload (part of the reference's key).
    pub(super) scene_generation: u64,
    /// The scene shared with the background tracers, and its generation
    /// (`lab::shared_scene`).
    pub(super) shared: Option<(u64, Arc<Scene>)>,
    /// Sum of frame times so far, for the scripted run's report.
    pub(super) frame_seconds: f64,
    /// Cameras added with `K`, in order.
    pub(super) keyframes: Vec<crate::scene::Camera>,
    /// The technique gallery, when one is open.
    pub(super) gallery: Option<Gallery>,
    /// Its grid on screen.
    pub(super) gallery_image: Option<Image>,
    pub(super) window: Arc<Window>,
}

#[derive(Default)]
pub(super) struct Input {
    pub(super) keys: HashSet<KeyCode>,
    pub(super) orbiting: bool,
    pub(super) looking: bool,
    pub(super) cursor: Option<(f64, f64)>,
    /// The split view's divider is being dragged.
    pub(super) dragging: bool,
    /// Ctrl is held (Ctrl+click picks the gallery's object).
    pub(super) ctrl: bool,
}

impl Drop for View {
    fn drop(&mut self) {
        // SAFETY: nothing may be destroyed while the GPU still uses it.
        unsafe {
            let _ = self.ctx.device().device_wait_idle();
        }
    }
}

impl View {
    pub(super) fn redraw(&mut self, options: &ViewerOptions, scene: &Scene) -> Result<()> {
        let size = self.size;
        if size.width == 0 || size.height == 0 {
            return Ok(());
        }
        let slot = self.slot;
        self.syncs[slot].wait()?;
        if let Some(ui) = &mut self.ui {
            ui.after_frame(slot)?;
        }
        let now = Instant::now();
        let frame_s = now.duration_since(self.last_frame).as_secs_f32();
        if self.frames > 0 {
            self.frame_seconds += f64::from(frame_s);
        }
        self.step_camera(
            options,
            now.duration_since(self.last_frame).as_secs_f32().min(0.1),
        );
        self.last_frame = now;
        let fits = self.swapchain.as_ref().is_some_and(|s| {
            s.extent
                == vk::Extent2D {
                    width: size.width,
                    height: size.height,
                }
        });
        if self.stale || !fits {
            // SAFETY: the previous frame is done (waited above); idling also
            // covers presentation, which still uses the old swapchain.
            unsafe { self.ctx.device().device_wait_idle() }.ctx("waiting for the GPU")?;
            let new = Swapchain::new(
                &self.ctx,
                (size.width, size.height),
                self.swapchain.as_ref(),
            )?;
            if self.ui.is_none() {
                self.ui = Some(Ui::new(&self.ctx, &self.window, new.format)?);
            }
            self.swapchain = Some(new);
            self.stale = false;
            self.swapchains += 1;
        }
        let Some(extent) = self.swapchain.as_ref().map(|s| s.extent) else {
            return Ok(());
        };
        self.renderer.set_size(extent.width, extent.height);
        self.renderer.set_camera(self.controls.camera);
        self.follow_truth(scene, extent)?;
        let Some(swapchain) = self.swapchain.as_ref() else {
            return Ok(());
        };
        let sync = &self.syncs[slot];
        let Some(index) = swapchain.acquire(sync.acquired())? else {
            self.stale = true;
            return Ok(());
        };
        let device = self.ctx.device();
        // The fence was waited for above, so the command buffer is free.
        let cmd = sync.begin()?;
        let output = self.renderer.record_for_present(cmd, slot)?;
        let image = swapchain.images[index as usize];
        let overlay = match (&self.gallery_image, &self.truth_image) {
            (Some(i), _) => Some(Overlay {
                image: i.handle(),
                extent: i.desc().extent,
                from_column: 0,
            }),
            (None, Some(i)) => Some(Overlay {
                image: i.handle(),
                extent: i.desc().extent,
                from_column: match self.truth.mode {
                    Mode::Split => truth::split_column(swapchain.extent.width, self.truth.divider),
                    _ => 0,
                },
            }),
            (None, None) => None,
        };
        record_blit(device, cmd, output, (image, swapchain.extent), overlay);
        let mut changes = Vec::new();
        if let Some(ui) = &mut self.ui {
            ui.truth = Some((self.truth.mode, self.truth.status()));
            ui.divider = self.truth.divider;
            ui.keyframes = (
                self.keyframes.len(),
                keyframes_path(options).display().to_string(),
            );
            ui.gallery = self.gallery.as_ref().map(|g| {
                let labels = g.labels();
                (g.object, g.tiles.iter().copied().zip(labels).collect())
            });
            let target = (
                swapchain.views[index as usize],
                swapchain.extent,
                swapchain.format,
            );
            changes = ui.record(
                (&self.ctx, &self.window),
                (cmd, sync.pool(), slot),
                target,
                (scene, &self.renderer, frame_s),
            )?;
        }
        record_present(device, cmd, image);
        let waits = [vk::SemaphoreSubmitInfo::default()
            .semaphore(sync.acquired())
            .stage_mask(vk::PipelineStageFlags2::BLIT)];
        let signals = [vk::SemaphoreSubmitInfo::default()
            .semaphore(swapchain.rendered[index as usize].handle())
            .stage_mask(vk::PipelineStageFlags2::ALL_COMMANDS)];
        let cmds = [vk::CommandBufferSubmitInfo::default().command_buffer(cmd)];
        let submit = [vk::SubmitInfo2::default()
            .wait_semaphore_infos(&waits)
            .command_buffer_infos(&cmds)
            .signal_semaphore_infos(&signals)];
        let fresh = {
            let queue = self.ctx.queue();
            // SAFETY: recording is complete; the queue is locked.
            unsafe {
                device.end_command_buffer(cmd).ctx("ending commands")?;
                device
                    .queue_submit2(*queue, &submit, sync.done())
                    .ctx("submitting a frame")?;
            }
            swapchain.present(*queue, index)?
        };
        if !fresh {
            self.stale = true;
        }
        self.frames += 1;
        self.slot = (slot + 1) % FRAMES_IN_FLIGHT;
        if options.keyframe_at.contains(&self.frames) {
            self.add_keyframe();
            let shot = PathBuf::from(format!("keyframe-{}.png", self.keyframes.len()));
            self.screenshot(&shot, scene)?;
            crate::say!("wrote {}", shot.display());
        }
        for change in changes {
            if change == Change::SaveKeyframes {
                if let Err(e) = self.save_keyframes(options) {
                    log::error!("{e}");
                    if let Some(ui) = &mut self.ui {
                        ui.error = Some(e.to_string());
                    }
                }
                continue;
            }
            if let Change::Gallery(object) = change {
                self.open_gallery(object)?;
                continue;
            }
            // Any change of technique changes the real-time frame, so the
            // heatmap (and, for bounces, the reference) must be made again.
            self.truth.invalidate();
            if let Some(g) = &mut self.gallery {
                g.invalidate();
            }
            match change {
                Change::Truth(mode) => self.truth.mode = mode,
                Change::MaxEdge(edge) => self.rebuild_with_max_edge(scene, edge)?,
                change => super::gallery::apply(&mut self.renderer, &change)?,
            }
        }
        if options.resize && self.frames % 4 == 0 {
            let (w, h) = if (self.frames / 4) % 2 == 1 {
                (size.width * 3 / 4, size.height * 3 / 4)
            } else {
                (size.width * 4 / 3, size.height * 4 / 3)
            };
            let _ = self
                .window
                .request_inner_size(PhysicalSize::new(w.max(16), h.max(16)));
        }
        Ok(())
    }

    /// Rebuilds the renderer with the scene's geometry subdivided to `edge`
    /// (`render.max_edge`, which only the renderer's building uses), with
    /// the old renderer's settings.
    fn rebuild_with_max_edge(&mut self, scene: &Scene, edge: f32) -> Result<()> {
        self.idle()?;
        let mut fine = scene.clone();
        fine.render.max_edge = Some(edge);
        let mut renderer = Renderer::with_context(self.ctx.clone(), &fine)?;
        renderer.set_frames_in_flight(FRAMES_IN_FLIGHT);
        for change in super::gallery::settings(&self.renderer) {
            super::gallery::apply(&mut renderer, &change)?;
        }
        self.renderer = renderer;
        Ok(())
    }

    /// Waits until no frame is in flight.
    pub(super) fn idle(&self) -> Result<()> {
        // SAFETY: plain wait; nothing is recorded meanwhile.
        unsafe { self.ctx.device().device_wait_idle() }.ctx("waiting for the GPU")
    }

    pub(super) fn step_camera(&mut self, options: &ViewerOptions, dt: f32) {
        if options.orbit != 0.0 {
            self.controls.orbit(options.orbit.to_radians() / 0.005, 0.0);
        }
        let axis = |plus: KeyCode, minus: KeyCode| {
            f32::from(u8::from(self.input.keys.contains(&plus)))
                - f32::from(u8::from(self.input.keys.contains(&minus)))
        };
        let (f, r, u) = (
            axis(KeyCode::KeyW, KeyCode::KeyS),
            axis(KeyCode::KeyD, KeyCode::KeyA),
            axis(KeyCode::KeyE, KeyCode::KeyQ),
        );
        if f != 0.0 || r != 0.0 || u != 0.0 {
            self.controls.fly(f, r, u, dt);
        }
    }

    pub(super) fn key(
        &mut self,
        code: KeyCode,
        event_loop: &ActiveEventLoop,
        scene: &Scene,
    ) -> Result<()> {
        match code {
            KeyCode::Escape => event_loop.exit(),
            KeyCode::KeyR => self.controls.reset(),
            KeyCode::Tab => {
                if let Some(ui) = &mut self.ui {
                    ui.visible = !ui.visible;
                }
            }
            KeyCode::KeyC => crate::say!("{}", self.controls.toml()),
            KeyCode::KeyK => self.add_keyframe(),
            KeyCode::KeyG => {
                let picked = if self.gallery.is_some() {
                    None
                } else {
                    self.object_under_cursor(scene)
                };
                self.open_gallery(picked)?;
            }
            KeyCode::KeyT => {
                self.truth.mode = self.truth.mode.next();
                self.truth.invalidate();
            }
            KeyCode::BracketLeft => self.truth.divider = (self.truth.divider - 0.05).max(0.0),
            KeyCode::BracketRight => self.truth.divider = (self.truth.divider + 0.05).min(1.0),
            SCREENSHOT_KEY => {
                let path = next_screenshot_path();
                self.screenshot(&path, scene)?;
                crate::say!("wrote {}", path.display());
            }
            _ => {}
        }
        Ok(())
    }

    /// Scripted runs end here: screenshot and the final camera on stdout.
    pub(super) fn finish(&mut self, options: &ViewerOptions, scene: &Scene) -> Result<()> {
        let frames = self.frames.saturating_sub(1).max(1);
        crate::say!(
            "# mean frame {:.1} ms over {} frames",
            self.frame_seconds * 1e3 / f64::from(frames),
            frames
        );
        if let Some(g) = &mut self.gallery {
            // Scripted runs report the gallery once its figures are in.
            let deadline = Instant::now() + Duration::from_secs(600);
            while !g.complete() && Instant::now() < deadline {
                std::thread::sleep(Duration::from_millis(10));
                g.poll();
            }
            let name = scene.objects.get(g.object).map_or("?", |o| o.name.as_str());
            crate::say!("# gallery {name}: {}", g.labels().join(", "));
            if let (Some(path), Some(grid)) = (&options.screenshot, &g.image) {
                write_png(grid, path)?;
                crate::say!("wrote {}", path.display());
            }
        } else if let Some(path) = &options.screenshot {
            self.screenshot(path, scene)?;
            crate::say!("wrote {}", path.display());
        }
        if self.truth.mode != Mode::RealTime {
            crate::say!("# truth: {}", self.truth.status());
        }
        if !self.keyframes.is_empty() && options.keyframes.is_some() {
            self.save_keyframes(options)?;
        }
        // The size of the last frame drawn (the window may be changing already).
        let size = self
            .swapchain
            .as_ref()
            .map_or((0, 0), |s| (s.extent.width, s.extent.height));
        crate::say!(
            "# window {}x{} after {} frames, {} swapchain(s)\n{}",
            size.0,
            size.1,
            self.frames,
            self.swapchains,
            self.controls.toml()
        );
        let counts = self.ctx.validation();
        if counts.total() > 0 {
            return Err(Error::NoVulkan(format!(
                "the Vulkan validation layer reported {} error(s) and {} warning(s)",
                counts.errors(),
                counts.warnings()
            )));
        }
        Ok(())
    }

    /// Reloads the scene when its file changes; a broken edit keeps the last
    /// good scene and shows the error in the title bar.
    pub(super) fn reload_if_changed(&mut self, scene: &mut Scene) {
        let Some((path, stamp, checked)) = &mut self.watched else {
            return;
        };
        if checked.elapsed() < Duration::from_millis(300) {
            return;
        }
        *checked = Instant::now();
        let now = modified(path);
        if now == *stamp {
            return;
        }
        *stamp = now;
        let path = path.clone();
        match Scene::load(&path).and_then(|s| {
            self.idle()?;
            let mut renderer = Renderer::with_context(self.ctx.clone(), &s)?;
            renderer.set_frames_in_flight(FRAMES_IN_FLIGHT);
            Ok((s, renderer))
        }) {
            Ok((new, renderer)) => {
                if new.camera != scene.camera {
                    self.controls = Controls::new(new.camera);
                }
                self.renderer = renderer;
                *scene = new;
                self.scene_generation += 1;
                // A new scene starts from its own settings; its objects
                // may not be the old ones, so the gallery closes.
                self.gallery = None;
                self.gallery_image = None;
                self.window
                    .set_title(&format!("mirage — {}", path.display()));
                if let Some(ui) = &mut self.ui {
                    ui.error = None;
                }
                log::info!("reloaded {}", path.display());
            }
            Err(e) => {
                if let Some(ui) = &mut self.ui {
                    ui.error = Some(e.to_string());
                }
                log::error!("{e}");
                self.window
                    .set_title(&format!("mirage — {} — ERROR: {e}", path.display()));
            }
        }
    }
}

fn next_screenshot_path() -> PathBuf {
    (1..)
        .map(|i| PathBuf::from(format!("mirage-screenshot-{i}.png")))
        .find(|p| !p.exists())
        .unwrap_or_else(|| PathBuf::from("mirage-screenshot.png"))
}
