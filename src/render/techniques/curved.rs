//! Curved reflectors by virtual objects: `facets`, `interpolated` and
//! `explosion`. A curved reflector is a portal like a planar mirror — its
//! region is marked in the stencil, filled with its virtual scene, covered
//! by its surface, recursing through the planar mirrors it shows — but its
//! virtual scene is placed vertex by vertex by a curved vertex program
//! (`shaders/curved/virtual.vert`, `optics::curved`). So the stencil
//! recursion draws it, and this technique's own step is the one thing the
//! recursion lacks: before the main pass, the two explosion maps of every
//! `explosion` view of the frame (`shaders/curved/map.*`,
//! `optics::explosion`), rendered with integer triangle IDs into one
//! offscreen image, copied into the frame's map buffer that the vertex
//! program reads.

use std::any::Any;
use std::sync::Arc;

use ash::vk;

use super::{Frame, Role, Technique};
use crate::error::Result;
use crate::gpu::commands::{transition, Transition};
use crate::gpu::descriptors::STAGES;
use crate::gpu::pipeline::{Blend, GraphicsDesc, Pipeline};
use crate::gpu::rendering::{self, AttachmentSet, ColorAttachment, ColorLoad, DepthAttachment};
use crate::gpu::shaders::spirv;
use crate::gpu::{Context, Image, ImageDesc};
use crate::render::curved::is_virtual_object;
use crate::render::draw::wholly_clipped;
use crate::render::draw::Recorder;
use crate::render::gpu_data::Push;
use crate::render::paths::PathNode;
use crate::render::pipelines::Layouts;
use crate::render::portal::{Kind, Portal, PortalTransform};
use crate::render::probe::Probe;
use crate::render::resources::FineGeometry;
use crate::render::state::{Depth, Stencil};
use crate::render::view::VertexProgram;
use crate::scene::ReflectTechnique;

/// The curved-reflector techniques and the explosion-map pipeline.
pub struct Curved {
    map: Pipeline,
}

/// One frame slot's map image: two maps side by side at the largest map size.
struct Targets {
    ids: Image,
    depth: Image,
}

impl Curved {
    /// Builds the map pipeline (scene sets 0 and 1, no vertex buffer).
    pub fn new(ctx: &Arc<Context>, layouts: &Layouts) -> Result<Curved> {
        let formats = [vk::Format::R32_UINT];
        let desc = GraphicsDesc {
            vertex: spirv::CURVED_MAP_VERT,
            fragment: spirv::CURVED_MAP_FRAG,
            vertices: None,
            color_formats: &formats,
            depth_format: Some(ctx.depth_format()),
            color_write: true,
            blend: Blend::Off,
            per_attachment: &[],
            view_mask: 0,
            constants: &[],
        };
        Ok(Curved {
            map: Pipeline::graphics(ctx, layouts.scene, &desc)?,
        })
    }
}

impl Technique for Curved {
    fn handles(&self, kind: Kind) -> bool {
        is_virtual_object(kind)
    }

    fn role(&self, _bounces: u32) -> Role {
        Role::Portal
    }

    fn targets(
        &self,
        ctx: &Arc<Context>,
        portals: &[(usize, &Portal)],
        _probes: &[(usize, &Probe)],
        _extent: vk::Extent2D,
    ) -> Result<Option<Box<dyn Any>>> {
        // Only `explosion` has maps; `facets` and `interpolated` need nothing.
        let Some(size) = portals
            .iter()
            .filter_map(|(_, p)| match (p.technique, p.transform) {
                (Kind::Reflect(ReflectTechnique::Explosion), PortalTransform::Curved(c)) => {
                    Some(c.map_size.max(1))
                }
                _ => None,
            })
            .max()
        else {
            return Ok(None);
        };
        let ids = Image::new(ctx, "explosion maps", ImageDesc::id_target(2 * size, size))?;
        let depth = Image::new(
            ctx,
            "explosion map depth",
            ImageDesc::depth_stencil(2 * size, size, ctx.depth_format()),
        )?;
        Ok(Some(Box::new(Targets { ids, depth })))
    }

    fn frame_offscreen(&self, frame: &Frame, targets: Option<&dyn Any>) {
        let mut nodes = Vec::new();
        collect(&frame.tree.root, &mut nodes);
        // Kept cube maps are not drawn again: their views need no maps.
        for (faces, kept) in frame.tree.probes.iter().zip(frame.kept_cubes) {
            if !kept {
                faces.iter().for_each(|face| collect(face, &mut nodes));
            }
        }
        if nodes.is_empty() {
            return;
        }
        // Views with the same maps share them (`PathTree::map_words`): render each once.
        if let Some(t) = targets.and_then(|t| t.downcast_ref::<Targets>()) {
            let mut seen = std::collections::HashSet::new();
            for node in &nodes {
                if node.view.program == VertexProgram::CurvedExplosion
                    && seen.insert(node.view.curved[2])
                {
                    self.render_maps(frame, t, node);
                }
            }
        }
        // The maps land before the placement pass reads them (as texels).
        let barrier = [vk::MemoryBarrier2::default()
            .src_stage_mask(vk::PipelineStageFlags2::COPY)
            .src_access_mask(vk::AccessFlags2::TRANSFER_WRITE)
            .dst_stage_mask(vk::PipelineStageFlags2::COMPUTE_SHADER)
            .dst_access_mask(vk::AccessFlags2::SHADER_SAMPLED_READ)];
        let dep = vk::DependencyInfo::default().memory_barriers(&barrier);
        // SAFETY: cmd is recording outside a rendering scope.
        unsafe { frame.rec.device.cmd_pipeline_barrier2(frame.rec.cmd, &dep) };
        place(frame, &nodes);
        // The placed vertices land before any vertex shader of the main pass
        // reads them (as texels; only the placement pass reads the maps).
        let barrier = [vk::MemoryBarrier2::default()
            .src_stage_mask(vk::PipelineStageFlags2::COMPUTE_SHADER)
            .src_access_mask(vk::AccessFlags2::SHADER_STORAGE_WRITE)
            .dst_stage_mask(vk::PipelineStageFlags2::VERTEX_SHADER)
            .dst_access_mask(vk::AccessFlags2::SHADER_SAMPLED_READ)];
        let dep = vk::DependencyInfo::default().memory_barriers(&barrier);
        // SAFETY: cmd is recording outside a rendering scope.
        unsafe { frame.rec.device.cmd_pipeline_barrier2(frame.rec.cmd, &dep) };
    }
}

/// Runs the placement pass for each of `nodes` (views that place their
/// vertices first, [`collect`]): the subdivided vertices its draws can read
/// ([`placed_runs`]), 64 to a workgroup, into the view's slot of the placed
/// vertices.
fn place(frame: &Frame, nodes: &[&PathNode]) {
    let rec = &frame.rec;
    let (Some(fine), Some(pipeline)) = (rec.resources.fine.as_ref(), &rec.pipelines.place) else {
        return;
    };
    let layout = rec.pipelines.scene_layout.handle();
    // SAFETY: cmd is recording outside a rendering scope; the sets match the
    // scene layout, each offset lies in the view buffer and each view's slot
    // in the placed buffer (the frame's targets were sized for the tree);
    // the push block is the scene layout's.
    unsafe {
        rec.device
            .cmd_bind_pipeline(rec.cmd, vk::PipelineBindPoint::COMPUTE, pipeline.handle());
        rec.device.cmd_bind_descriptor_sets(
            rec.cmd,
            vk::PipelineBindPoint::COMPUTE,
            layout,
            0,
            &[rec.resources.set.handle()],
            &[],
        );
        let mut placed = 0;
        for node in nodes {
            rec.device.cmd_bind_descriptor_sets(
                rec.cmd,
                vk::PipelineBindPoint::COMPUTE,
                layout,
                1,
                &[rec.views.handle()],
                &[node.slot * rec.view_stride],
            );
            for (first, end) in placed_runs(frame, node, fine).into_iter().flat_map(chunks) {
                placed += end - first;
                // ids: y the run's first vertex, z its end (place.comp).
                let push = Push {
                    material: 0,
                    extra: [first, end, 0],
                };
                rec.device
                    .cmd_push_constants(rec.cmd, layout, STAGES, 0, &push.bytes());
                rec.device
                    .cmd_dispatch(rec.cmd, (end - first).div_ceil(64), 1, 1);
            }
        }
        log::debug!(
            "placement: {placed} vertices for {} views of {} each",
            nodes.len(),
            fine.vertex_count
        );
    }
}

/// The most vertices one dispatch places: 65 535 workgroups of 64, the
/// smallest `maxComputeWorkGroupCount` Vulkan allows (lavapipe's).
const MAX_DISPATCH: u32 = 65_535 * 64;

/// `run` in dispatches of at most [`MAX_DISPATCH`] vertices.
fn chunks((first, end): (u32, u32)) -> impl Iterator<Item = (u32, u32)> {
    (first..end)
        .step_by(MAX_DISPATCH as usize)
        .map(move |start| (start, end.min(start + MAX_DISPATCH)))
}

/// The runs of subdivided vertices `node`'s draws can read, adjacent ones
/// merged: every object's but those its exclusion hides whole (the
/// reflector itself) and those wholly clipped by its clip plane. No draw of
/// the view reaches the first; the second's triangles are clipped whatever
/// their placed positions, since every vertex program clips the real one.
/// A curved view through a mirror no longer places what lies behind it,
/// nor what lies outside the shaft that the mirror shows (no draw of the
/// view reaches it either, `Recorder::drawable`).
fn placed_runs(frame: &Frame, node: &PathNode, fine: &FineGeometry) -> Vec<(u32, u32)> {
    let rec = &frame.rec;
    let mut runs: Vec<(u32, u32)> = Vec::new();
    for object in 0..fine.objects.len() {
        let hidden = rec
            .pieces_of(object)
            .all(|piece| node.excluded.hides(piece, object));
        let bounds = rec.resources.bounds[object];
        let clipped = wholly_clipped(node.view.clip_plane, bounds);
        let unseen = node
            .shaft
            .as_ref()
            .is_some_and(|s| !s.may_hold(node.view.pre, bounds));
        let (first, end) = fine.vertex_range(object);
        if hidden || clipped || unseen || first == end {
            continue;
        }
        match runs.last_mut() {
            Some(run) if run.1 == first => run.1 = end,
            _ => runs.push((first, end)),
        }
    }
    runs
}

/// Every `interpolated` and `explosion` view under `node`.
fn collect<'a>(node: &'a PathNode, out: &mut Vec<&'a PathNode>) {
    if node.view.program.places_first() {
        out.push(node);
    }
    for child in &node.children {
        collect(child, out);
    }
}

impl Curved {
    /// Renders `node`'s near and far maps side by side, then copies each
    /// into the map buffer at the view's words.
    fn render_maps(&self, frame: &Frame, t: &Targets, node: &PathNode) {
        let rec = &frame.rec;
        let (device, cmd) = (rec.device, rec.cmd);
        let [_, count, base, size] = node.view.curved;
        // Earlier copies out of the image (the previous view's maps) finish
        // before it is drawn again.
        let ids = (t.ids.handle(), t.ids.desc().full_range());
        transition(device, cmd, ids.0, ids.1, Transition::COLOR_ATTACHMENT);
        let depth = (t.depth.handle(), t.depth.desc().full_range());
        transition(
            device,
            cmd,
            depth.0,
            depth.1,
            Transition::DEPTH_STENCIL_ATTACHMENT,
        );
        let colors = [ColorAttachment::new(
            t.ids.view(),
            ColorLoad::ClearUint([0; 4]),
        )];
        let set = AttachmentSet::new(t.ids.desc().extent, &colors)
            .with_depth(DepthAttachment::cleared(t.depth.view()));
        rendering::begin_rendering(device, cmd, &set);
        for which in 0..2u32 {
            let area = Recorder {
                origin: vk::Offset2D {
                    x: (which * size) as i32,
                    y: 0,
                },
                extent: vk::Extent2D {
                    width: size,
                    height: size,
                },
                scissor: None,
                ..*rec
            };
            area.state(
                vk::FrontFace::COUNTER_CLOCKWISE,
                Depth::OPAQUE,
                Stencil::OFF,
            );
            // A reflected beam can turn either way round in the map.
            area.cull(vk::CullModeFlags::NONE);
            area.draw_generated(&self.map, node, [which, 0, 0], 3 * count);
        }
        rendering::end_rendering(device, cmd);
        transition(
            device,
            cmd,
            ids.0,
            ids.1,
            Transition {
                old: vk::ImageLayout::COLOR_ATTACHMENT_OPTIMAL,
                new: vk::ImageLayout::TRANSFER_SRC_OPTIMAL,
                src_stage: vk::PipelineStageFlags2::COLOR_ATTACHMENT_OUTPUT,
                src_access: vk::AccessFlags2::COLOR_ATTACHMENT_WRITE,
                dst_stage: vk::PipelineStageFlags2::COPY,
                dst_access: vk::AccessFlags2::TRANSFER_READ,
            },
        );
        let regions: Vec<vk::BufferImageCopy> = (0..2u32)
            .map(|which| {
                vk::BufferImageCopy::default()
                    .buffer_offset(
                        4 * (u64::from(base) + u64::from(which) * u64::from(size).pow(2)),
                    )
                    .image_subresource(
                        vk::ImageSubresourceLayers::default()
                            .aspect_mask(vk::ImageAspectFlags::COLOR)
                            .layer_count(1),
                    )
                    .image_offset(vk::Offset3D {
                        x: (which * size) as i32,
                        y: 0,
                        z: 0,
                    })
                    .image_extent(vk::Extent3D {
                        width: size,
                        height: size,
                        depth: 1,
                    })
            })
            .collect();
        // SAFETY: cmd is recording outside a rendering scope; the image is in
        // TRANSFER_SRC_OPTIMAL and the buffer holds the tree's map words
        // (the frame's targets were sized for them).
        unsafe {
            device.cmd_copy_image_to_buffer(
                cmd,
                ids.0,
                vk::ImageLayout::TRANSFER_SRC_OPTIMAL,
                rec.maps,
                &regions,
            )
        };
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_long_run_is_split_into_dispatches_the_device_allows() {
        assert_eq!(chunks((5, 9)).collect::<Vec<_>>(), vec![(5, 9)]);
        let run = (10, 10 + 2 * MAX_DISPATCH + 3);
        let parts: Vec<_> = chunks(run).collect();
        assert_eq!(parts.len(), 3);
        assert_eq!(parts[0], (10, 10 + MAX_DISPATCH));
        assert_eq!(parts[2], (10 + 2 * MAX_DISPATCH, run.1));
        assert!(parts.windows(2).all(|w| w[0].1 == w[1].0));
        assert_eq!(chunks((7, 7)).count(), 0);
    }
}
