//! `mirage view`: the scene live in a window, rendered by the same renderer
//! the captures use, with camera controls and reload on change.

mod camera;
mod frame;
mod swapchain;
mod ui;

use std::collections::HashSet;
use std::path::{Path, PathBuf};
use std::sync::Arc;
use std::time::{Duration, Instant, SystemTime};

use ash::vk;
use raw_window_handle::{HasDisplayHandle, HasWindowHandle};
use winit::application::ApplicationHandler;
use winit::dpi::PhysicalSize;
use winit::event::{ElementState, MouseButton, MouseScrollDelta, WindowEvent};
use winit::event_loop::{ActiveEventLoop, ControlFlow, EventLoop};
use winit::keyboard::{KeyCode, PhysicalKey};
use winit::window::{Window, WindowId};

pub use camera::Controls;
use frame::{record_blit, record_present, FrameSync};
use swapchain::Swapchain;
use ui::{Change, Ui};

use crate::error::{Error, Result, VkContext};
use crate::gpu::{Context, ContextOptions};
use crate::output::write_png;
use crate::{Renderer, Scene};

/// What `mirage view` was asked to do.
#[derive(Debug, Clone, Default)]
pub struct ViewerOptions {
    /// The scene file; `None` opens the built-in showcase.
    pub scene: Option<PathBuf>,
    /// Initial window size (default: the scene's `[render]` size).
    pub size: Option<(u32, u32)>,
    /// Validation layer on.
    pub validation: bool,
    /// Scripted run: exit after this many frames.
    pub frames: Option<u32>,
    /// Scripted run: exit after this many seconds.
    pub seconds: Option<f32>,
    /// Scripted run: write the last frame here before exiting.
    pub screenshot: Option<PathBuf>,
    /// Scripted camera: orbit this many degrees per frame.
    pub orbit: f32,
    /// Scripted window: resize every few frames (exercises swapchain recreation).
    pub resize: bool,
}

/// Frames the CPU may record ahead of the GPU.
pub const FRAMES_IN_FLIGHT: usize = 2;

/// The screenshot key.
pub const SCREENSHOT_KEY: KeyCode = KeyCode::F12;

/// Opens the window and runs until it is closed (or the scripted frames are done).
pub fn run(options: ViewerOptions) -> Result<()> {
    let no_display =
        std::env::var_os("DISPLAY").is_none() && std::env::var_os("WAYLAND_DISPLAY").is_none();
    if no_display {
        return Err(no_display_error(
            "neither DISPLAY nor WAYLAND_DISPLAY is set",
        ));
    }
    let scene = load(options.scene.as_deref())?;
    let event_loop = EventLoop::new().map_err(|e| no_display_error(&e.to_string()))?;
    let mut app = App {
        options,
        scene,
        view: None,
        result: Ok(()),
    };
    event_loop
        .run_app(&mut app)
        .map_err(|e| Error::NoVulkan(format!("the window system failed: {e}")))?;
    app.result
}

fn no_display_error(why: &str) -> Error {
    Error::NoVulkan(format!(
        "mirage view needs a display ({why}); to render without one use `mirage render SCENE -o OUT.png`"
    ))
}

fn load(path: Option<&Path>) -> Result<Scene> {
    match path {
        Some(p) => Scene::load(p),
        None => Scene::showcase(),
    }
}

fn modified(path: &Path) -> Option<SystemTime> {
    std::fs::metadata(path).and_then(|m| m.modified()).ok()
}

struct App {
    options: ViewerOptions,
    scene: Scene,
    view: Option<View>,
    result: Result<()>,
}

/// Everything that exists while the window is open. Field order is drop
/// order: GPU objects, then the context (which destroys the surface), then
/// the window the surface belongs to.
struct View {
    ui: Option<Ui>,
    /// One per frame in flight; `slot` is the one the next frame uses.
    syncs: Vec<FrameSync>,
    slot: usize,
    swapchain: Option<Swapchain>,
    /// The swapchain no longer fits the window.
    stale: bool,
    /// Swapchains made so far.
    swapchains: u32,
    renderer: Renderer,
    ctx: Arc<Context>,
    controls: Controls,
    input: Input,
    frames: u32,
    started: Instant,
    last_frame: Instant,
    watched: Option<(PathBuf, Option<SystemTime>, Instant)>,
    window: Arc<Window>,
}

#[derive(Default)]
struct Input {
    keys: HashSet<KeyCode>,
    orbiting: bool,
    looking: bool,
    cursor: Option<(f64, f64)>,
}

impl Drop for View {
    fn drop(&mut self) {
        // SAFETY: nothing may be destroyed while the GPU still uses it.
        unsafe {
            let _ = self.ctx.device().device_wait_idle();
        }
    }
}

impl ApplicationHandler for App {
    fn resumed(&mut self, event_loop: &ActiveEventLoop) {
        if self.view.is_some() {
            return;
        }
        match self.open(event_loop) {
            Ok(view) => self.view = Some(view),
            Err(e) => {
                self.result = Err(e);
                event_loop.exit();
            }
        }
    }

    fn window_event(&mut self, event_loop: &ActiveEventLoop, _id: WindowId, event: WindowEvent) {
        let Some(view) = self.view.as_mut() else {
            return;
        };
        let window = view.window.clone();
        let consumed = view
            .ui
            .as_mut()
            .is_some_and(|ui| ui.on_event(&window, &event));
        let input_event = matches!(
            event,
            WindowEvent::KeyboardInput { .. }
                | WindowEvent::MouseInput { .. }
                | WindowEvent::MouseWheel { .. }
        );
        if consumed && input_event {
            return; // egui used it
        }
        match event {
            WindowEvent::CloseRequested => event_loop.exit(),
            // Remade at the next frame, once the GPU is done with the old one.
            WindowEvent::Resized(_) => view.stale = true,
            WindowEvent::RedrawRequested => {
                if let Err(e) = view.redraw(&self.options, &self.scene) {
                    self.result = Err(e);
                    event_loop.exit();
                } else if self.options.frames.is_some_and(|n| view.frames >= n)
                    || self
                        .options
                        .seconds
                        .is_some_and(|s| view.started.elapsed().as_secs_f32() >= s)
                {
                    self.result = view.finish(&self.options);
                    event_loop.exit();
                }
            }
            WindowEvent::KeyboardInput { event, .. } => {
                let PhysicalKey::Code(code) = event.physical_key else {
                    return;
                };
                if event.state == ElementState::Pressed {
                    view.input.keys.insert(code);
                    if let Err(e) = view.key(code, event_loop) {
                        log::error!("{e}");
                    }
                } else {
                    view.input.keys.remove(&code);
                }
            }
            WindowEvent::MouseInput { state, button, .. } => {
                let down = state == ElementState::Pressed;
                match button {
                    MouseButton::Left => view.input.orbiting = down,
                    MouseButton::Right => view.input.looking = down,
                    _ => {}
                }
            }
            WindowEvent::CursorMoved { position, .. } => {
                if let Some((x, y)) = view.input.cursor {
                    let (dx, dy) = ((position.x - x) as f32, (position.y - y) as f32);
                    if view.input.orbiting {
                        view.controls.orbit(dx, dy);
                    } else if view.input.looking {
                        view.controls.look(dx, dy);
                    }
                }
                view.input.cursor = Some((position.x, position.y));
            }
            WindowEvent::MouseWheel { delta, .. } => {
                let steps = match delta {
                    MouseScrollDelta::LineDelta(_, y) => y,
                    MouseScrollDelta::PixelDelta(p) => p.y as f32 / 40.0,
                };
                view.controls.zoom(steps);
            }
            _ => {}
        }
    }

    fn about_to_wait(&mut self, event_loop: &ActiveEventLoop) {
        let Some(view) = self.view.as_mut() else {
            return;
        };
        view.reload_if_changed(&mut self.scene);
        let size = view.window.inner_size();
        if size.width == 0 || size.height == 0 {
            // Minimised: nothing to draw until the window comes back.
            event_loop.set_control_flow(ControlFlow::WaitUntil(
                Instant::now() + Duration::from_millis(100),
            ));
        } else {
            event_loop.set_control_flow(ControlFlow::Poll);
            view.window.request_redraw();
        }
    }
}

impl App {
    fn open(&self, event_loop: &ActiveEventLoop) -> Result<View> {
        let (w, h) = self
            .options
            .size
            .unwrap_or((self.scene.render.width, self.scene.render.height));
        let title = format!("mirage — {}", self.scene.source.display());
        let attributes = Window::default_attributes()
            .with_title(title)
            .with_inner_size(PhysicalSize::new(w, h));
        let window = Arc::new(
            event_loop
                .create_window(attributes)
                .map_err(|e| no_display_error(&format!("cannot open a window: {e}")))?,
        );
        let handles = (
            window
                .display_handle()
                .map_err(|e| no_display_error(&e.to_string()))?
                .as_raw(),
            window
                .window_handle()
                .map_err(|e| no_display_error(&e.to_string()))?
                .as_raw(),
        );
        let validation =
            self.options.validation || crate::gpu::validation::validation_requested_by_env();
        let ctx = Context::new(&ContextOptions {
            validation,
            device: None,
            window: Some(handles),
        })?;
        let mut renderer = Renderer::with_context(ctx.clone(), &self.scene)?;
        renderer.set_frames_in_flight(FRAMES_IN_FLIGHT);
        let watched = self.options.scene.clone().map(|p| {
            let t = modified(&p);
            (p, t, Instant::now())
        });
        Ok(View {
            ui: None,
            syncs: (0..FRAMES_IN_FLIGHT)
                .map(|_| FrameSync::new(&ctx))
                .collect::<Result<_>>()?,
            slot: 0,
            swapchain: None,
            stale: false,
            swapchains: 0,
            renderer,
            ctx,
            controls: Controls::new(self.scene.camera),
            input: Input::default(),
            frames: 0,
            started: Instant::now(),
            last_frame: Instant::now(),
            watched,
            window,
        })
    }
}

impl View {
    fn redraw(&mut self, options: &ViewerOptions, scene: &Scene) -> Result<()> {
        let size = self.window.inner_size();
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
        let Some(swapchain) = self.swapchain.as_ref() else {
            return Ok(());
        };
        let sync = &self.syncs[slot];
        let Some(index) = swapchain.acquire(sync.acquired)? else {
            self.stale = true;
            return Ok(());
        };
        let device = self.ctx.device();
        let cmd = sync.cmd;
        // SAFETY: the fence says the command buffer is no longer in use.
        unsafe {
            device.reset_fences(&[sync.done]).ctx("resetting a fence")?;
            device
                .reset_command_buffer(cmd, vk::CommandBufferResetFlags::empty())
                .ctx("resetting commands")?;
            device
                .begin_command_buffer(
                    cmd,
                    &vk::CommandBufferBeginInfo::default()
                        .flags(vk::CommandBufferUsageFlags::ONE_TIME_SUBMIT),
                )
                .ctx("beginning commands")?;
        }
        self.renderer
            .set_size(swapchain.extent.width, swapchain.extent.height);
        self.renderer.set_camera(self.controls.camera);
        let output = self.renderer.record_for_present(cmd, slot)?;
        let image = swapchain.images[index as usize];
        record_blit(device, cmd, output, image, swapchain.extent);
        let mut changes = Vec::new();
        if let Some(ui) = &mut self.ui {
            let target = (
                swapchain.views[index as usize],
                swapchain.extent,
                swapchain.format,
            );
            changes = ui.record(
                &self.ctx,
                &self.window,
                (cmd, sync.pool, slot),
                target,
                scene,
                &self.renderer,
                frame_s,
            )?;
        }
        record_present(device, cmd, image);
        let waits = [vk::SemaphoreSubmitInfo::default()
            .semaphore(sync.acquired)
            .stage_mask(vk::PipelineStageFlags2::BLIT)];
        let signals = [vk::SemaphoreSubmitInfo::default()
            .semaphore(swapchain.rendered[index as usize])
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
                    .queue_submit2(*queue, &submit, sync.done)
                    .ctx("submitting a frame")?;
            }
            swapchain.present(*queue, index)?
        };
        if !fresh {
            self.stale = true;
        }
        self.frames += 1;
        self.slot = (slot + 1) % FRAMES_IN_FLIGHT;
        for change in changes {
            match change {
                Change::Bounces(b) => self.renderer.set_bounces(b)?,
                Change::Mirror(object, technique, resolution) => {
                    self.renderer.set_mirror(object, technique, resolution)
                }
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

    /// Waits until no frame is in flight.
    fn idle(&self) -> Result<()> {
        // SAFETY: plain wait; nothing is recorded meanwhile.
        unsafe { self.ctx.device().device_wait_idle() }.ctx("waiting for the GPU")
    }

    fn step_camera(&mut self, options: &ViewerOptions, dt: f32) {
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

    fn key(&mut self, code: KeyCode, event_loop: &ActiveEventLoop) -> Result<()> {
        match code {
            KeyCode::Escape => event_loop.exit(),
            KeyCode::KeyR => self.controls.reset(),
            KeyCode::Tab => {
                if let Some(ui) = &mut self.ui {
                    ui.visible = !ui.visible;
                }
            }
            KeyCode::KeyC => println!("{}", self.controls.toml()),
            SCREENSHOT_KEY => {
                let path = next_screenshot_path();
                self.screenshot(&path)?;
                println!("wrote {}", path.display());
            }
            _ => {}
        }
        Ok(())
    }

    /// The frame as `mirage render` writes it: same renderer, camera and size.
    fn screenshot(&mut self, path: &Path) -> Result<()> {
        self.idle()?;
        let image = self.renderer.render()?;
        write_png(&image, path)
    }

    /// Scripted runs end here: screenshot and the final camera on stdout.
    fn finish(&mut self, options: &ViewerOptions) -> Result<()> {
        if let Some(path) = &options.screenshot {
            self.screenshot(path)?;
            println!("wrote {}", path.display());
        }
        // The size of the last frame drawn (the window may be changing already).
        let size = self
            .swapchain
            .as_ref()
            .map_or((0, 0), |s| (s.extent.width, s.extent.height));
        println!(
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
    fn reload_if_changed(&mut self, scene: &mut Scene) {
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
