//! `mirage view`: the scene live in a window, rendered by the same renderer
//! the captures use, with camera controls and reload on change.

mod camera;
mod frame;
mod gallery;
mod lab;
pub mod truth;
mod ui;
mod view;
mod window_gone;

use std::path::{Path, PathBuf};
use std::sync::Arc;
use std::time::{Duration, Instant, SystemTime};

use raw_window_handle::{HasDisplayHandle, HasWindowHandle};
use winit::application::ApplicationHandler;
use winit::dpi::PhysicalSize;
use winit::event::{ElementState, MouseButton, MouseScrollDelta, WindowEvent};
use winit::event_loop::{ActiveEventLoop, ControlFlow, EventLoop};
use winit::keyboard::{KeyCode, PhysicalKey};
use winit::window::{Window, WindowId};

pub use camera::Controls;
use view::{Input, View};

use crate::error::{Error, Result};
use crate::gpu::sync::FrameSync;
use crate::gpu::{Context, ContextOptions};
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
    /// What the window shows against the reference at first (`T` cycles).
    pub truth: truth::Mode,
    /// Where the keyframes (`K`) are saved as a capture set (the panel's
    /// button, or the end of a scripted run).
    pub keyframes: Option<PathBuf>,
    /// Scripted run: add a keyframe, and take a screenshot
    /// `keyframe-N.png`, after each of these frames.
    pub keyframe_at: Vec<u32>,
    /// Open the technique gallery of the object of this name.
    pub gallery: Option<String>,
}

/// Frames the CPU may record ahead of the GPU.
pub const FRAMES_IN_FLIGHT: usize = 2;

/// The screenshot key.
pub const SCREENSHOT_KEY: KeyCode = KeyCode::F12;

/// Opens the window and runs until it is closed (or the scripted frames are done).
pub fn run(options: ViewerOptions) -> Result<()> {
    // A bad scene is the user's first problem, display or not.
    let scene = load(options.scene.as_deref())?;
    let no_display =
        std::env::var_os("DISPLAY").is_none() && std::env::var_os("WAYLAND_DISPLAY").is_none();
    if no_display {
        return Err(no_display_error(
            "neither DISPLAY nor WAYLAND_DISPLAY is set",
        ));
    }
    let event_loop = event_loop()?;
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

/// The window system's event loop. winit tries Wayland first wherever
/// `WAYLAND_DISPLAY` is set, and one failed try is all it allows a process:
/// a stale `WAYLAND_DISPLAY` (its socket gone) beside a working `DISPLAY`
/// goes to X11 directly.
fn event_loop() -> Result<EventLoop<()>> {
    let mut builder = EventLoop::builder();
    if std::env::var_os("DISPLAY").is_some() && !wayland_socket_exists() {
        use winit::platform::x11::EventLoopBuilderExtX11;
        builder.with_x11();
    }
    builder.build().map_err(|e| {
        // winit's message starts with where in its source it failed.
        let text = e.to_string();
        let why = match text.strip_prefix("os error at ") {
            Some(rest) => rest
                .split_once(": ")
                .map_or(rest, |(_, why)| why)
                .to_string(),
            None => text,
        };
        no_display_error(&why)
    })
}

/// Whether `WAYLAND_DISPLAY` names a socket that exists (absolute, or in
/// `XDG_RUNTIME_DIR`).
fn wayland_socket_exists() -> bool {
    let Some(name) = std::env::var_os("WAYLAND_DISPLAY").filter(|n| !n.is_empty()) else {
        return false;
    };
    let name = PathBuf::from(name);
    let path = if name.is_absolute() {
        name
    } else {
        match std::env::var_os("XDG_RUNTIME_DIR") {
            Some(dir) => PathBuf::from(dir).join(name),
            None => return false,
        }
    };
    path.exists()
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
        if let WindowEvent::MouseInput {
            state: ElementState::Released,
            button,
            ..
        } = event
        {
            // A release ends its button's drag whoever gets it: egui's
            // hover lags a frame, so a press can orbit and its release go to
            // the panel, and the camera kept turning with the bare mouse.
            match button {
                MouseButton::Left => {
                    view.input.orbiting = false;
                    view.input.dragging = false;
                }
                MouseButton::Right => view.input.looking = false,
                _ => {}
            }
        }
        if consumed && input_event {
            return; // egui used it
        }
        match event {
            WindowEvent::CloseRequested => {
                self.result = ended_early(&self.options, view.frames);
                event_loop.exit();
            }
            // Remade at the next frame, once the GPU is done with the old one.
            WindowEvent::Resized(size) => {
                view.stale = true;
                view.size = size;
            }
            // A scripted run (--frames, --seconds) draws on: it would wait
            // for ever behind another window (X11 says fully obscured).
            WindowEvent::Occluded(hidden) => view.occluded = hidden && !scripted(&self.options),
            // Destroyed from outside (not closed): nothing is left to draw in.
            WindowEvent::Destroyed => {
                self.result = ended_early(&self.options, view.frames);
                self.view = None;
                event_loop.exit();
            }
            WindowEvent::RedrawRequested => {
                if let Err(e) = view.redraw(&self.options, &self.scene) {
                    // Destroyed from outside mid-frame: as on `Destroyed`.
                    self.result = match window_gone::is_window_gone(&e) {
                        true => ended_early(&self.options, view.frames),
                        false => Err(e),
                    };
                    event_loop.exit();
                } else if self.options.frames.is_some_and(|n| view.frames >= n)
                    || self
                        .options
                        .seconds
                        .is_some_and(|s| view.started.elapsed().as_secs_f32() >= s)
                {
                    self.result = view.finish(&self.options, &self.scene);
                    event_loop.exit();
                }
            }
            WindowEvent::KeyboardInput { event, .. } => {
                let PhysicalKey::Code(code) = event.physical_key else {
                    return;
                };
                if event.state == ElementState::Pressed {
                    view.input.keys.insert(code);
                    if code == KeyCode::Escape {
                        // Quitting is the user's choice, but what a scripted
                        // run was to write is not written: not a success.
                        self.result = ended_early(&self.options, view.frames);
                    }
                    if let Err(e) = view.key(code, event_loop, &self.scene) {
                        log::error!("{e}");
                    }
                } else {
                    view.input.keys.remove(&code);
                }
            }
            WindowEvent::MouseInput { state, button, .. } => {
                let down = state == ElementState::Pressed;
                let width = f64::from(view.size.width.max(1));
                let near_divider = view.input.cursor.is_some_and(|(x, _)| {
                    view.truth.mode == truth::Mode::Split
                        && (x - f64::from(view.truth.divider) * width).abs() <= 6.0
                });
                match button {
                    // Ctrl+click opens the gallery of the object clicked.
                    MouseButton::Left if down && view.input.ctrl => {
                        let picked = view.object_under_cursor(&self.scene);
                        if let Err(e) = view.open_gallery(picked) {
                            log::error!("{e}");
                        }
                    }
                    // Grabbing the split's divider drags it; elsewhere the
                    // left button orbits.
                    MouseButton::Left if down && near_divider => view.input.dragging = true,
                    MouseButton::Left => {
                        view.input.orbiting = down && !view.input.dragging;
                        if !down {
                            view.input.dragging = false;
                        }
                    }
                    MouseButton::Right => view.input.looking = down,
                    _ => {}
                }
            }
            WindowEvent::ModifiersChanged(m) => view.input.ctrl = m.state().control_key(),
            WindowEvent::CursorMoved { position, .. } => {
                if let Some((x, y)) = view.input.cursor {
                    let (dx, dy) = ((position.x - x) as f32, (position.y - y) as f32);
                    if view.input.dragging {
                        let width = f64::from(view.size.width.max(1));
                        view.truth.divider = (position.x / width).clamp(0.0, 1.0) as f32;
                    } else if view.input.orbiting {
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
        let size = view.size;
        if size.width == 0 || size.height == 0 || view.occluded {
            // Minimised or hidden: nothing to draw until the window is back.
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
            pipeline_statistics: false,
            ..Default::default()
        })?;
        let mut renderer = Renderer::with_context(ctx.clone(), &self.scene)?;
        renderer.set_frames_in_flight(FRAMES_IN_FLIGHT);
        let gallery = match &self.options.gallery {
            None => None,
            Some(name) => {
                // What a wrong name could have been: the objects that have one.
                let choices: Vec<String> = (0..self.scene.objects.len())
                    .filter(|&i| !gallery::techniques(&renderer, i).is_empty())
                    .map(|i| format!("'{}'", self.scene.objects[i].name))
                    .collect();
                let choices = match choices.is_empty() {
                    true => "no object of this scene has one".to_string(),
                    false => format!("objects with a gallery: {}", choices.join(", ")),
                };
                let object = self
                    .scene
                    .objects
                    .iter()
                    .position(|o| o.name == *name)
                    .ok_or_else(|| {
                        Error::Usage(format!(
                            "--gallery {name}: the scene has no object of that name ({choices})"
                        ))
                    })?;
                if gallery::techniques(&renderer, object).is_empty() {
                    return Err(Error::Usage(format!(
                        "--gallery {name}: no reflection or refraction technique applies to it \
                         ({choices})"
                    )));
                }
                Some(gallery::Gallery::new(object))
            }
        };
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
            size: window.inner_size(),
            occluded: false,
            swapchains: 0,
            renderer,
            ctx,
            controls: Controls::new(self.scene.camera),
            input: Input::default(),
            frames: 0,
            started: Instant::now(),
            last_frame: Instant::now(),
            watched,
            truth: truth::Truth::new(self.options.truth),
            scene_generation: 0,
            shared: None,
            frame_seconds: 0.0,
            truth_image: None,
            keyframes: Vec::new(),
            gallery,
            gallery_image: None,
            window,
        })
    }
}

/// Whether the run is scripted (`--frames`, `--seconds`): it ends by itself.
fn scripted(options: &ViewerOptions) -> bool {
    options.frames.is_some() || options.seconds.is_some()
}

/// The outcome of a run whose window went (Esc, the window manager's close,
/// destroyed from outside) after `frames` frames: fine for an interactive
/// run; for a scripted one an error, since its screenshot and keyframes
/// were not written and a zero exit would say they were.
fn ended_early(options: &ViewerOptions, frames: u32) -> Result<()> {
    let asked = match (options.frames, options.seconds) {
        (Some(n), _) => format!("{n} frames"),
        (None, Some(s)) => format!("{s} s"),
        (None, None) => return Ok(()),
    };
    Err(Error::Unfinished(format!(
        "the window was closed after {frames} frame(s), before the scripted run's {asked}: \
         nothing was written"
    )))
}
