//! The on-screen panel (egui through egui-ash-renderer): frame and pass times,
//! each mirror's technique and resolution, `bounces`; changes apply from the
//! next frame on.

use std::sync::Arc;

use ash::vk;
use egui_ash_renderer::{DynamicRendering, Options, RenderMode};
use winit::window::Window;

use crate::error::{Error, Result};
use crate::gpu::rendering::{self, AttachmentSet, ColorAttachment, ColorLoad};
use crate::gpu::Context;
use crate::render::portal::Kind;
use crate::render::timing::PASSES;
use crate::scene::{ReflectTechnique, RefractTechnique, Scene};
use crate::Renderer;

use super::truth::Mode;

/// egui's state and its Vulkan renderer.
pub struct Ui {
    egui: egui::Context,
    state: egui_winit::State,
    painter: egui_ash_renderer::Renderer<egui_ash_renderer::allocator::DefaultAllocator>,
    format: vk::Format,
    /// Per frame slot: textures egui released, freed once that frame is done.
    to_free: Vec<Vec<egui::TextureId>>,
    /// Smoothed frame time, milliseconds.
    frame_ms: f32,
    /// Whether the panel is shown (Tab toggles).
    pub visible: bool,
    /// The last scene reload's error, shown until a good edit replaces it.
    pub error: Option<String>,
    /// What the window shows against the truth, and the tracer's status.
    pub truth: Option<(Mode, String)>,
    /// The split's divider, as a fraction of the width.
    pub divider: f32,
    /// Keyframes recorded so far, and where they are saved.
    pub keyframes: (usize, String),
    /// The gallery's object, and each tile's place (window pixels) and label.
    pub gallery: Option<(usize, Vec<TileLabel>)>,
}

/// A gallery tile's place in the window (x, y, width, height, pixels) and
/// its label.
pub type TileLabel = ([u32; 4], String);

/// What the user changed in the panel this frame.
#[derive(Debug, Clone, PartialEq)]
pub enum Change {
    /// A new `bounces`.
    Bounces(u32),
    /// A planar mirror's technique and texture resolution.
    Mirror(usize, ReflectTechnique, Option<u32>),
    /// A planar refractor's technique and index of refraction.
    Refractor(usize, RefractTechnique, f32),
    /// A cube-map object's technique, face size and index of refraction.
    Probe(usize, Kind, u32, f32),
    /// A curved reflector's technique and map (or cube) size.
    Curved(usize, ReflectTechnique, u32),
    /// What the window shows against the reference.
    Truth(Mode),
    /// Save the keyframes as a capture set.
    SaveKeyframes,
    /// Show the technique gallery of this object (None: close it).
    Gallery(Option<usize>),
    /// `render.max_edge`: the longest edge of the geometry that exact
    /// refraction and the curved techniques bend.
    MaxEdge(f32),
}

fn ui_error(e: impl std::fmt::Display) -> Error {
    Error::NoVulkan(format!("the on-screen UI failed: {e}"))
}

impl Ui {
    /// A UI drawing into swapchain images of `format`.
    pub fn new(ctx: &Arc<Context>, window: &Window, format: vk::Format) -> Result<Ui> {
        let egui = egui::Context::default();
        let state = egui_winit::State::new(
            egui.clone(),
            egui::ViewportId::ROOT,
            window,
            Some(window.scale_factor() as f32),
            None,
            None,
        );
        let painter = egui_ash_renderer::Renderer::with_default_allocator(
            ctx.instance(),
            ctx.physical_device(),
            ctx.device().clone(),
            RenderMode::DynamicRendering(DynamicRendering {
                color_attachment_format: format,
                depth_attachment_format: None,
                stencil_attachment_format: None,
            }),
            // UNORM swapchain: egui's shader encodes its colours to sRGB itself.
            Options {
                in_flight_frames: super::FRAMES_IN_FLIGHT,
                srgb_framebuffer: false,
                ..Default::default()
            },
        )
        .map_err(ui_error)?;
        Ok(Ui {
            egui,
            state,
            painter,
            format,
            to_free: vec![Vec::new(); super::FRAMES_IN_FLIGHT],
            frame_ms: 0.0,
            visible: true,
            error: None,
            truth: None,
            divider: 0.5,
            keyframes: (0, String::new()),
            gallery: None,
        })
    }

    /// Feeds a window event to egui; true when egui used it (the camera should not).
    pub fn on_event(&mut self, window: &Window, event: &winit::event::WindowEvent) -> bool {
        // Tab is the viewer's (show / hide the panel), unless a text field is
        // being typed in: egui takes every Tab to move its keyboard focus,
        // and with its focus on a widget the shortcut keys went to it.
        if is_tab(event) && !self.state.egui_ctx().text_edit_focused() {
            return false;
        }
        self.state.on_window_event(window, event).consumed
    }

    /// Lays the panel out for this frame and records it into the swapchain image
    /// `view` (in COLOR_ATTACHMENT_OPTIMAL), showing `scene` as `renderer`
    /// draws it; `frame_s` is the last frame's time.
    pub fn record(
        &mut self,
        (ctx, window): (&Context, &Window),
        (cmd, pool, slot): (vk::CommandBuffer, vk::CommandPool, usize),
        (view, extent, format): (vk::ImageView, vk::Extent2D, vk::Format),
        (scene, renderer, frame_s): (&Scene, &Renderer, f32),
    ) -> Result<Vec<Change>> {
        if format != self.format {
            self.painter
                .set_render_mode(RenderMode::DynamicRendering(DynamicRendering {
                    color_attachment_format: format,
                    depth_attachment_format: None,
                    stencil_attachment_format: None,
                }))
                .map_err(ui_error)?;
            self.format = format;
        }
        self.frame_ms = if self.frame_ms == 0.0 {
            frame_s * 1e3
        } else {
            self.frame_ms * 0.9 + frame_s * 1e3 * 0.1
        };
        let mut changes = Vec::new();
        let input = super::window_gone::guarded(|| self.state.take_egui_input(window))?;
        let visible = self.visible;
        // The slot's previous frame is done, so its timestamps can be read.
        let status = Status {
            frame_ms: self.frame_ms,
            error: self.error.as_deref(),
            pass_times: renderer.pass_times(slot),
            truth: self.truth.as_ref(),
            keyframes: &self.keyframes,
            gallery: self.gallery.as_ref().map(|g| g.0),
        };
        let split = matches!(self.truth, Some((Mode::Split, _))) && self.gallery.is_none();
        let divider = self.divider;
        let gallery = self.gallery.clone();
        let mut output = self.egui.run_ui(input, |ui| {
            if let Some((_, tiles)) = &gallery {
                gallery_labels(ui.ctx(), tiles);
            }
            if split {
                // The line between the real-time frame and the reference.
                let screen = ui.ctx().viewport_rect();
                let x = screen.left() + screen.width() * divider;
                ui.ctx().layer_painter(egui::LayerId::background()).vline(
                    x,
                    screen.y_range(),
                    egui::Stroke::new(1.5, egui::Color32::WHITE),
                );
            }
            if visible {
                panel(ui.ctx(), scene, renderer, &status, &mut changes);
            }
        });
        self.state
            .handle_platform_output(window, output.platform_output);
        let primitives = self.egui.tessellate(output.shapes, output.pixels_per_point);
        {
            let queue = ctx.queue();
            for (id, deltas) in &output.textures_delta.set {
                for delta in deltas {
                    self.painter
                        .set_texture(*queue, pool, *id, delta)
                        .map_err(ui_error)?;
                }
            }
        }
        let device = ctx.device();
        let colors = [ColorAttachment::new(view, ColorLoad::Keep)];
        rendering::begin_rendering(device, cmd, &AttachmentSet::new(extent, &colors));
        let drawn = self
            .painter
            .cmd_draw(cmd, extent, output.pixels_per_point, &primitives)
            .map_err(ui_error);
        // SAFETY: rendering began above.
        unsafe { device.cmd_end_rendering(cmd) };
        drawn?;
        self.to_free[slot] = std::mem::take(&mut output.textures_delta.free)
            .into_iter()
            .collect();
        Ok(changes)
    }

    /// Frees the textures egui let go of; call once the frame has completed.
    pub fn after_frame(&mut self, slot: usize) -> Result<()> {
        for id in std::mem::take(&mut self.to_free[slot]) {
            self.painter.free_texture(id).map_err(ui_error)?;
        }
        Ok(())
    }
}

pub(super) const CUBE_REFRACTION: [RefractTechnique; 2] = [
    RefractTechnique::EnvmapVertex,
    RefractTechnique::EnvmapPixel,
];

pub(super) const CURVED: [ReflectTechnique; 4] = [
    ReflectTechnique::Envmap,
    ReflectTechnique::Facets,
    ReflectTechnique::Interpolated,
    ReflectTechnique::Explosion,
];

pub(super) const PLANAR_REFRACTION: [RefractTechnique; 2] =
    [RefractTechnique::VirtualEye, RefractTechnique::Exact];

pub(super) const PLANAR: [ReflectTechnique; 3] = [
    ReflectTechnique::Stencil,
    ReflectTechnique::StencilErase,
    ReflectTechnique::Texture,
];

/// What the panel reports besides the renderer's own state.
struct Status<'a> {
    frame_ms: f32,
    error: Option<&'a str>,
    pass_times: Option<Vec<f64>>,
    truth: Option<&'a (Mode, String)>,
    keyframes: &'a (usize, String),
    gallery: Option<usize>,
}

/// Each gallery tile's label, in its top-left corner.
fn gallery_labels(c: &egui::Context, tiles: &[TileLabel]) {
    let ppp = c.pixels_per_point();
    let painter = c.layer_painter(egui::LayerId::background());
    for ([x, y, _, _], label) in tiles {
        let at = egui::pos2(*x as f32 / ppp + 4.0, *y as f32 / ppp + 4.0);
        let font = egui::FontId::proportional(13.0);
        let galley = painter.layout_no_wrap(label.clone(), font, egui::Color32::WHITE);
        let back = egui::Rect::from_min_size(at, galley.size()).expand(3.0);
        painter.rect_filled(back, 3.0, egui::Color32::from_black_alpha(170));
        painter.galley(at, galley, egui::Color32::WHITE);
    }
}

fn panel(
    c: &egui::Context,
    scene: &Scene,
    renderer: &Renderer,
    status: &Status,
    changes: &mut Vec<Change>,
) {
    let frame_ms = status.frame_ms;
    // Scrolls where the window is shorter than the panel (it ran off the
    // bottom, out of reach, in a small window).
    let max_height = (c.content_rect().height() - 32.0).max(64.0);
    egui::Window::new("mirage")
        .default_pos([8.0, 8.0])
        .resizable(false)
        .vscroll(true)
        .max_height(max_height)
        .show(c, |ui| {
        if let Some(e) = status.error {
            ui.colored_label(egui::Color32::from_rgb(255, 90, 80), format!("scene not reloaded: {e}"));
            ui.separator();
        }
        ui.label(format!("frame {frame_ms:.1} ms ({:.0} fps)", 1000.0 / frame_ms.max(0.001)));
        if let Some((mode, line)) = status.truth {
            ui.horizontal(|ui| {
                ui.label("truth (T)");
                for m in Mode::ALL {
                    if ui.selectable_label(*mode == m, m.name()).clicked() && *mode != m {
                        changes.push(Change::Truth(m));
                    }
                }
            });
            if *mode != Mode::RealTime {
                ui.label(line.as_str());
            }
        }
        let pickable: Vec<(usize, &str)> = scene
            .objects
            .iter()
            .enumerate()
            .filter(|(i, _)| !super::gallery::techniques(renderer, *i).is_empty())
            .map(|(i, o)| (i, o.name.as_str()))
            .collect();
        if !pickable.is_empty() {
            ui.horizontal(|ui| {
                ui.label("gallery (G)");
                let name = |o: Option<usize>| {
                    o.and_then(|o| pickable.iter().find(|p| p.0 == o)).map_or("none", |p| p.1)
                };
                let mut chosen = status.gallery;
                egui::ComboBox::from_id_salt("gallery").selected_text(name(chosen)).show_ui(ui, |ui| {
                    ui.selectable_value(&mut chosen, None, "none");
                    for (i, n) in &pickable {
                        ui.selectable_value(&mut chosen, Some(*i), *n);
                    }
                });
                if chosen != status.gallery {
                    changes.push(Change::Gallery(chosen));
                }
            });
        }
        ui.horizontal(|ui| {
            let (count, path) = status.keyframes;
            ui.label(format!("keyframes (K): {count}"));
            if *count > 0 && ui.button("save as capture set").on_hover_text(path.as_str()).clicked() {
                changes.push(Change::SaveKeyframes);
            }
        });
        if let Some(times) = &status.pass_times {
            for (name, ms) in PASSES.iter().zip(times) {
                ui.label(format!("  {name}: {ms:.2} ms"));
            }
        }
        let stats = renderer.last_frame_stats();
        ui.label(format!("mirror paths per depth {:?}, {} draws", stats.paths, stats.draws));
        ui.separator();
        let mut bounces = renderer.bounces();
        if ui.add(egui::Slider::new(&mut bounces, 0..=8).text("bounces")).changed() {
            changes.push(Change::Bounces(bounces));
        }
        if let Some(edge) = renderer.max_edge() {
            // Applied when the slider is let go, since it rebuilds the
            // renderer; the value being dragged is kept in egui's memory.
            let id = egui::Id::new("max edge being dragged");
            let mut e = ui.data_mut(|d| *d.get_temp_mut_or(id, edge));
            let slider = egui::Slider::new(&mut e, 0.005..=1.0)
                .logarithmic(true)
                .text("max edge (bent geometry)");
            let response = ui.add(slider);
            if response.dragged() {
                ui.data_mut(|d| d.insert_temp(id, e));
            } else {
                ui.data_mut(|d| d.remove::<f32>(id));
                if e != edge {
                    changes.push(Change::MaxEdge(e));
                }
            }
        }
        for (object, technique, resolution) in renderer.mirrors() {
            let name = scene.objects.get(object).map_or("mirror", |o| o.name.as_str());
            ui.horizontal(|ui| {
                ui.label(name);
                let mut chosen = technique;
                egui::ComboBox::from_id_salt(("technique", object)).selected_text(chosen.to_string()).show_ui(ui, |ui| {
                    for t in PLANAR {
                        ui.selectable_value(&mut chosen, t, t.to_string());
                    }
                });
                let mut res = resolution.unwrap_or(0);
                let mut new_res = resolution;
                if chosen == ReflectTechnique::Texture
                    && ui.add(egui::Slider::new(&mut res, 0..=2048).text("resolution (0: frame)")).changed()
                {
                    new_res = (res >= 16).then_some(res);
                }
                if chosen != technique || new_res != resolution {
                    changes.push(Change::Mirror(object, chosen, new_res));
                }
            });
        }
        for (object, technique, ior) in renderer.refractors() {
            let name = scene.objects.get(object).map_or("refractor", |o| o.name.as_str());
            ui.horizontal(|ui| {
                ui.label(name);
                let mut chosen = technique;
                egui::ComboBox::from_id_salt(("refract", object)).selected_text(chosen.to_string()).show_ui(ui, |ui| {
                    for t in PLANAR_REFRACTION {
                        ui.selectable_value(&mut chosen, t, t.to_string());
                    }
                });
                let mut new_ior = ior;
                ui.add(egui::Slider::new(&mut new_ior, 1.0..=2.5).text("ior"));
                if chosen != technique || new_ior != ior {
                    changes.push(Change::Refractor(object, chosen, new_ior));
                }
            });
        }
        // Curved reflectors have their own row below, whichever technique draws them.
        for (object, technique, resolution, ior) in renderer.probes().into_iter().filter(|p| matches!(p.1, Kind::Refract(_))) {
            let name = scene.objects.get(object).map_or("object", |o| o.name.as_str());
            ui.horizontal(|ui| {
                ui.label(name);
                let mut chosen = technique;
                if let Kind::Refract(t) = technique {
                    let label = t.to_string();
                    egui::ComboBox::from_id_salt(("probe", object)).selected_text(label).show_ui(ui, |ui| {
                        for t in CUBE_REFRACTION {
                            ui.selectable_value(&mut chosen, Kind::Refract(t), t.to_string());
                        }
                    });
                } else {
                    ui.label("envmap");
                }
                let mut res = resolution;
                ui.add(egui::Slider::new(&mut res, 16..=1024).text("cube"));
                let mut new_ior = ior;
                if matches!(technique, Kind::Refract(_)) {
                    ui.add(egui::Slider::new(&mut new_ior, 1.0..=2.5).text("ior"));
                }
                if chosen != technique || res != resolution || new_ior != ior {
                    changes.push(Change::Probe(object, chosen, res, new_ior));
                }
            });
        }
        for (object, technique, size) in renderer.curved_reflectors() {
            let name = scene.objects.get(object).map_or("reflector", |o| o.name.as_str());
            ui.horizontal(|ui| {
                ui.label(name);
                let mut chosen = technique;
                egui::ComboBox::from_id_salt(("curved", object)).selected_text(chosen.to_string()).show_ui(ui, |ui| {
                    for t in CURVED {
                        ui.selectable_value(&mut chosen, t, t.to_string());
                    }
                });
                let mut new_size = size;
                let label = if chosen == ReflectTechnique::Envmap { "cube" } else { "map" };
                ui.add(egui::Slider::new(&mut new_size, 16..=1024).text(label));
                if chosen != technique || new_size != size {
                    changes.push(Change::Curved(object, chosen, new_size));
                }
            });
        }
        ui.separator();
        ui.small("drag: orbit · right-drag: look · WASD QE: fly · wheel: zoom\nR: reset · C: print camera · F12: screenshot · T: truth · [ ]: split\nK: keyframe · G: gallery of the object under the cursor · Tab: panel · Esc: quit");
    });
}

/// Whether `event` is the Tab key, pressed or released.
fn is_tab(event: &winit::event::WindowEvent) -> bool {
    use winit::keyboard::{KeyCode, PhysicalKey};
    matches!(
        event,
        winit::event::WindowEvent::KeyboardInput { event, .. }
            if event.physical_key == PhysicalKey::Code(KeyCode::Tab)
    )
}
