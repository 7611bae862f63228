//! Dynamic cube maps: `envmap` for curved reflectors, `envmap-vertex` and
//! `envmap-pixel` for closed refractors. Every frame, before the main pass,
//! each such object (a probe) gets its surroundings rendered into a cube map
//! from its centre — six passes, one per face, the object itself left out,
//! mirrors in view recursing — with each texel's distance from the centre in
//! alpha. Then, over the real scene, the object's surface looks the map up:
//!
//! - `envmap`: the reflected eye ray, from the surface point, parallax
//!   corrected against the stored distances;
//! - `envmap-vertex`: the classic technique — the eye ray refracted at each
//!   vertex (exact Snell vector) is the lookup direction, interpolated, the
//!   surroundings taken as infinitely far;
//! - `envmap-pixel`: per fragment and through both interfaces: a back-face
//!   pass stores the far surface's position and normal, the refracted ray
//!   leaves there, refracted again (or internally reflected), and the exit
//!   ray is parallax corrected.
//!
//! A cube map sees the scene from the object's centre, whatever the camera
//! does: it is drawn again only when what its faces see changes
//! (`Frame::kept_cubes`), so a frame whose camera moved reuses it.
//!
//! Objects with cube maps see each other's local colour only (one level:
//! every map is rendered from the real scene, so a single frame never
//! depends on an earlier one). Seen through a mirror, a probe shows its
//! local colour. The single-pass (multiview) rendering of a cube map is not
//! used: lavapipe 22's multiview renders only view 0 (docs/gpu.md).

use std::any::Any;
use std::sync::Arc;

use ash::vk;
use glam::Vec4;

use super::interreflection::draw_region;
use super::{Frame, Role, Technique};
use crate::error::Result;
use crate::gpu::commands::{transition, Transition};
use crate::gpu::descriptors::{DescriptorSet, SetLayout};
use crate::gpu::pipeline::{Blend, GraphicsDesc, Pipeline, PipelineLayout};
use crate::gpu::rendering::{self, AttachmentSet, ColorAttachment, ColorLoad, DepthAttachment};
use crate::gpu::shaders::spirv;
use crate::gpu::{Context, Image, ImageDesc, Sampler};
use crate::render::draw::Recorder;
use crate::render::gpu_data::PUSH_SIZE;
use crate::render::pipelines::{scene_desc, Layouts};
use crate::render::portal::{Kind, Portal};
use crate::render::probe::Probe;
use crate::render::resources::SceneResources;
use crate::render::state::{Depth, Stencil};
use crate::scene::{ReflectTechnique, RefractTechnique};

/// The distance a cube map stores where it sees nothing (within 16-bit float).
pub const FAR: f32 = 60_000.0;

/// The cube-map techniques and their pipelines.
pub struct Envmap {
    /// Set 2: the cube map, the back faces' positions and normals.
    images_layout: SetLayout,
    /// Set 0 scene data, set 1 the view, set 2 the images; push: ids + centre.
    layout: PipelineLayout,
    /// The object's surface.
    surface: Pipeline,
    /// envmap-pixel's back-face pass: positions and normals.
    backface: Pipeline,
    /// How the cube map is read: bilinear, clamped.
    cube_sampler: Sampler,
    /// The back-face images are fetched texel by texel.
    nearest: Sampler,
}

/// One probe's images in one frame slot.
struct ProbeTarget {
    probe: usize,
    cube: Image,
    /// Six layers: each face its own depth.
    cube_depth: Image,
    back_position: Image,
    back_normal: Image,
    back_depth: Image,
    set: DescriptorSet,
}

struct ProbeTargets(Vec<ProbeTarget>);

impl ProbeTargets {
    fn of(targets: Option<&dyn Any>) -> &[ProbeTarget] {
        targets
            .and_then(|t| t.downcast_ref::<ProbeTargets>())
            .map_or(&[], |t| &t.0)
    }
}

impl Envmap {
    /// Builds the pipelines.
    pub fn new(
        ctx: &Arc<Context>,
        resources: &SceneResources,
        layouts: &Layouts,
    ) -> Result<Envmap> {
        let sampled = (vk::DescriptorType::COMBINED_IMAGE_SAMPLER, 1);
        let images_layout = SetLayout::new(ctx, &[sampled, sampled, sampled])?;
        let layout = PipelineLayout::new(
            ctx,
            &[&resources.set_layout, layouts.view_set, &images_layout],
            2 * PUSH_SIZE,
        )?;
        let hdr = [ctx.hdr_format()];
        let surface = Pipeline::graphics(
            ctx,
            &layout,
            &GraphicsDesc {
                vertex: spirv::ENVMAP_SURFACE_VERT,
                ..scene_desc(
                    ctx,
                    resources,
                    &hdr,
                    spirv::ENVMAP_SURFACE_FRAG,
                    true,
                    Blend::Off,
                )
            },
        )?;
        let two = [ctx.hdr_format(), ctx.hdr_format()];
        let backface = Pipeline::graphics(
            ctx,
            layouts.scene,
            &GraphicsDesc {
                color_formats: &two,
                ..scene_desc(
                    ctx,
                    resources,
                    &hdr,
                    spirv::ENVMAP_BACKFACE_FRAG,
                    true,
                    Blend::Off,
                )
            },
        )?;
        Ok(Envmap {
            images_layout,
            layout,
            surface,
            backface,
            cube_sampler: Sampler::bilinear_clamp(ctx)?,
            nearest: Sampler::nearest_clamp(ctx)?,
        })
    }

    fn target(
        &self,
        ctx: &Arc<Context>,
        probe: usize,
        p: &Probe,
        extent: vk::Extent2D,
    ) -> Result<ProbeTarget> {
        let hdr = ctx.hdr_format();
        // The six faces side by side in one 2D image (3 × 2 faces), the face
        // selection done in the shader (envmap.glsl) as Vulkan's cube
        // sampling does it. Not a cube-compatible image: lavapipe (Mesa 22.3,
        // LLVM 15) fails to compile any fragment shader while a cube or 2D
        // array view of a float image is bound — even one that does not read
        // it ("Cannot select X86ISD::CVTP2SI" in its texture function).
        let r = p.resolution;
        let cube = Image::new(ctx, "cube map", ImageDesc::hdr_target(3 * r, 2 * r, hdr))?;
        let cube_depth = Image::new(
            ctx,
            "cube map depth",
            ImageDesc::depth_stencil(3 * r, 2 * r, ctx.depth_format()),
        )?;
        // Only envmap-pixel draws the back faces; the others bind 1 × 1
        // stand-ins (a change of technique remakes the targets).
        let (w, h) = if mode(p.technique) == 2 {
            (extent.width, extent.height)
        } else {
            (1, 1)
        };
        let back = |name| Image::new(ctx, name, ImageDesc::hdr_target(w, h, hdr));
        let back_position = back("back-face positions")?;
        let back_normal = back("back-face normals")?;
        let back_depth = Image::new(
            ctx,
            "back-face depth",
            ImageDesc::depth_stencil(w, h, ctx.depth_format()),
        )?;
        let set = DescriptorSet::new(ctx, &self.images_layout)?;
        set.write_textures(0, self.cube_sampler.handle(), &[cube.view()]);
        set.write_textures(1, self.nearest.handle(), &[back_position.view()]);
        set.write_textures(2, self.nearest.handle(), &[back_normal.view()]);
        Ok(ProbeTarget {
            probe,
            cube,
            cube_depth,
            back_position,
            back_normal,
            back_depth,
            set,
        })
    }

    /// Step 1: the six faces of one probe's cube map, each with the portals
    /// it sees, each in its own cell of the atlas (face i at column i % 3,
    /// row i / 3); the map is left ready for sampling.
    fn record_cube(&self, frame: &Frame, t: &ProbeTarget) {
        let rec = &frame.rec;
        let (device, cmd) = (rec.device, rec.cmd);
        let faces = &frame.tree.probes[t.probe];
        to_attachment(rec, &t.cube, Transition::COLOR_ATTACHMENT);
        to_attachment(rec, &t.cube_depth, Transition::DEPTH_STENCIL_ATTACHMENT);
        // Where the map sees nothing, the background, infinitely far.
        let background = frame.background.truncate().extend(FAR);
        let colors = [ColorAttachment::new(
            t.cube.view(),
            ColorLoad::Clear(background.to_array()),
        )];
        let set = AttachmentSet::new(t.cube.desc().extent, &colors)
            .with_depth(DepthAttachment::cleared(t.cube_depth.view()));
        rendering::begin_rendering(device, cmd, &set);
        let size = t.cube.desc().extent.height / 2;
        for (face, node) in faces.iter().enumerate() {
            let cell = vk::Offset2D {
                x: (face as u32 % 3 * size) as i32,
                y: (face as u32 / 3 * size) as i32,
            };
            let face_frame = Frame {
                rec: Recorder {
                    extent: vk::Extent2D {
                        width: size,
                        height: size,
                    },
                    origin: cell,
                    scissor: None,
                    ..*rec
                },
                background,
                ..*frame
            };
            draw_region(&face_frame, node, 0, None);
        }
        // SAFETY: rendering began above.
        unsafe { device.cmd_end_rendering(cmd) };
        to_sampled(rec, &t.cube);
    }

    /// Step 1 for `envmap-pixel`: the object's back faces from the camera,
    /// nearest first: where the refracted ray leaves, and the normal there.
    fn record_back_faces(&self, frame: &Frame, t: &ProbeTarget, object: usize) {
        let rec = &frame.rec;
        let (device, cmd) = (rec.device, rec.cmd);
        to_attachment(rec, &t.back_position, Transition::COLOR_ATTACHMENT);
        to_attachment(rec, &t.back_normal, Transition::COLOR_ATTACHMENT);
        to_attachment(rec, &t.back_depth, Transition::DEPTH_STENCIL_ATTACHMENT);
        let none = ColorLoad::Clear([0.0; 4]);
        let colors = [
            ColorAttachment::new(t.back_position.view(), none),
            ColorAttachment::new(t.back_normal.view(), none),
        ];
        let set = AttachmentSet::new(rec.extent, &colors)
            .with_depth(DepthAttachment::cleared(t.back_depth.view()));
        rendering::begin_rendering(device, cmd, &set);
        let camera = frame.camera;
        rec.state(camera.view.front_face, Depth::OPAQUE, Stencil::OFF);
        rec.cull(vk::CullModeFlags::FRONT);
        rec.bind(&self.backface, &rec.pipelines.scene_layout);
        for piece in rec.pieces_of(object) {
            rec.draw(&rec.pipelines.scene_layout, piece, camera);
        }
        // SAFETY: rendering began above.
        unsafe { device.cmd_end_rendering(cmd) };
        to_sampled(rec, &t.back_position);
        to_sampled(rec, &t.back_normal);
    }
}

/// The technique's mode as the surface shader reads it.
fn mode(kind: Kind) -> u32 {
    match kind {
        Kind::Refract(RefractTechnique::EnvmapVertex) => 1,
        Kind::Refract(RefractTechnique::EnvmapPixel) => 2,
        _ => 0,
    }
}

/// Counts the paths of a kept cube map's face as if drawn (the frame's
/// statistics do not depend on whether the map was kept).
fn count_paths(frame: &Frame, node: &crate::render::paths::PathNode) {
    frame.count_path(node.depth);
    node.children.iter().for_each(|c| count_paths(frame, c));
}

fn to_attachment(rec: &Recorder, image: &Image, to: Transition) {
    let range = image.desc().full_range();
    transition(rec.device, rec.cmd, image.handle(), range, to);
}

/// An image (written this frame, or not at all) to be sampled.
fn to_sampled(rec: &Recorder, image: &Image) {
    let range = image.desc().full_range();
    let t = Transition::COLOR_ATTACHMENT_TO_SAMPLED;
    transition(rec.device, rec.cmd, image.handle(), range, t);
}

impl Technique for Envmap {
    fn handles(&self, kind: Kind) -> bool {
        matches!(
            kind,
            Kind::Reflect(ReflectTechnique::Envmap)
                | Kind::Refract(RefractTechnique::EnvmapVertex | RefractTechnique::EnvmapPixel)
        )
    }

    fn role(&self, _bounces: u32) -> Role {
        Role::Custom
    }

    /// Per probe: its cube map, and frame-sized back-face images.
    fn targets(
        &self,
        ctx: &Arc<Context>,
        _portals: &[(usize, &Portal)],
        probes: &[(usize, &Probe)],
        extent: vk::Extent2D,
    ) -> Result<Option<Box<dyn Any>>> {
        let targets = probes
            .iter()
            .map(|&(i, p)| self.target(ctx, i, p, extent))
            .collect::<Result<Vec<_>>>()?;
        Ok(Some(Box::new(ProbeTargets(targets))))
    }

    fn frame_offscreen(&self, frame: &Frame, targets: Option<&dyn Any>) {
        for t in ProbeTargets::of(targets) {
            let Some(probe) = frame.probes.get(t.probe) else {
                continue;
            };
            // Every image the surface binds is made ready, drawn or not.
            let faces = frame.tree.probes.get(t.probe).filter(|f| !f.is_empty());
            if let Some(faces) = faces {
                if frame.kept_cubes.get(t.probe) == Some(&true) {
                    // Still in the sampled layout the frame that drew it left.
                    faces.iter().for_each(|f| count_paths(frame, f));
                } else {
                    self.record_cube(frame, t);
                }
            } else {
                to_attachment(&frame.rec, &t.cube, Transition::COLOR_ATTACHMENT);
                to_sampled(&frame.rec, &t.cube);
            }
            if mode(probe.technique) == 2 {
                self.record_back_faces(frame, t, probe.object);
            } else {
                for image in [&t.back_position, &t.back_normal] {
                    to_attachment(&frame.rec, image, Transition::COLOR_ATTACHMENT);
                    to_sampled(&frame.rec, image);
                }
            }
        }
    }

    /// Step 2, in the main pass after the real scene: each probe's surface.
    fn frame_after_scene(&self, frame: &Frame, targets: Option<&dyn Any>) {
        let rec = &frame.rec;
        let camera = frame.camera;
        for t in ProbeTargets::of(targets) {
            let Some(probe) = frame.probes.get(t.probe) else {
                continue;
            };
            let mut pieces = frame.rec.pieces_of(probe.object).peekable();
            if pieces
                .peek()
                .is_none_or(|&p| frame.roles.get(p) != Some(&Role::Custom))
            {
                continue;
            }
            // The reflected term is a reflection: it needs a bounce.
            let bounce_left = frame.bounces > 0;
            rec.state(camera.view.front_face, Depth::OPAQUE, Stencil::OFF);
            // A refractor's faces are interfaces seen from either side, but
            // from outside a closed mesh its back faces are always hidden:
            // drawn only when the eye is within its bounds.
            if mode(probe.technique) != 0 && probe.may_hold(camera.view.eye) {
                rec.cull(vk::CullModeFlags::NONE);
            }
            rec.bind(&self.surface, &self.layout);
            let centre: Vec4 = probe.centre.extend(0.0);
            let bytes: Vec<u8> = centre
                .to_array()
                .iter()
                .flat_map(|f| f.to_le_bytes())
                .collect();
            t.set.bind_graphics(rec.cmd, self.layout.handle(), 2, &[]);
            // SAFETY: the surface pipeline is bound; its push block has the
            // ids at 0 (pushed by the draw) and the centre at 16.
            unsafe {
                rec.device.cmd_push_constants(
                    rec.cmd,
                    self.layout.handle(),
                    crate::gpu::descriptors::STAGES,
                    PUSH_SIZE,
                    &bytes,
                );
            }
            let extra = [
                mode(probe.technique),
                probe.ior.to_bits(),
                u32::from(bounce_left),
            ];
            for piece in pieces {
                rec.draw_with(&self.layout, piece, camera, extra);
            }
            rec.cull(vk::CullModeFlags::BACK);
        }
    }
}
