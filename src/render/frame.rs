//! One frame, step by step: every technique's offscreen passes, the main pass
//! (techniques that finish their regions first, the real scene with its
//! portal regions, techniques that draw after it), the sRGB encode and the
//! copy back. This file names no technique.

use std::any::Any;
use std::cell::{Cell, RefCell};
use std::hash::{Hash, Hasher};

use ash::vk;
use glam::Vec4;

use super::draw::Recorder;
use super::encode::Coverage;
use super::paths::{PathNode, PathTree};
use super::screen::drawn_rect;
use super::targets::FrameTargets;
use super::techniques::interreflection::draw_region;
use super::techniques::{decide_roles, Frame, FrameStats, Technique};
use super::view::VertexProgram;
use super::Renderer;
use crate::gpu::commands::{transition, Transition};
use crate::gpu::rendering::{self, AttachmentSet, ColorAttachment, ColorLoad, DepthAttachment};
use crate::gpu::{readback, Image};

/// One technique's step for one portal: (technique, portal node, its targets).
type Step<'a> = dyn Fn(&dyn Technique, &PathNode, Option<&dyn Any>) + 'a;

impl Renderer {
    /// Records the frame whose paths are `tree` (its views already written to
    /// `targets.views`); with `readback`, also the copy to the host buffer
    /// (else the output is left in TRANSFER_SRC_OPTIMAL for a blit).
    pub(super) fn record_frame(
        &self,
        cmd: vk::CommandBuffer,
        targets: &FrameTargets,
        tree: &PathTree,
        readback: bool,
    ) -> FrameStats {
        let device = self.ctx.device();
        let stats = RefCell::new(FrameStats::default());
        let draws = Cell::new(0);
        let roles = decide_roles(
            tree,
            &self.portals,
            &self.techniques,
            &self.probes,
            &self.pieces,
            self.bounces,
        );
        // A probe's cube map is kept from the frame that drew it while what
        // its faces see is the same.
        let kept_cubes: Vec<bool> = tree
            .probes
            .iter()
            .zip(&targets.cubes)
            .map(|(faces, drawn)| {
                let key = (!faces.is_empty()).then(|| cube_key(self.generation, faces));
                let kept = key.is_some() && drawn.get() == key;
                drawn.set(key);
                kept
            })
            .collect();
        let frame = Frame {
            rec: Recorder {
                device,
                cmd,
                resources: &self.resources,
                pieces: &self.pieces,
                views: &targets.views.set,
                view_stride: targets.views.stride,
                pipelines: &self.pipelines,
                extent: targets.extent(),
                origin: vk::Offset2D::default(),
                draws: &draws,
                maps: targets.views.maps.handle(),
                scissor: None,
            },
            camera: &tree.root,
            tree,
            probes: &self.probes,
            portals: &self.portals,
            roles: &roles,
            background: self.background.extend(1.0),
            stats: &stats,
            bounces: self.bounces,
            kept_cubes: &kept_cubes,
        };
        // Each step visits the portals the camera sees, nearest first, with
        // the technique that draws each and that technique's targets.
        let each = |step: &Step| {
            for node in &tree.root.children {
                let Some(index) = node
                    .portal
                    .and_then(|p| self.techniques.index_of(self.portals[p].technique))
                else {
                    continue;
                };
                if let Some(t) = self.techniques.get(index) {
                    let own = targets.techniques.get(index).and_then(|t| t.as_deref());
                    step(t, node, own);
                }
            }
        };
        let timer = targets.timer.as_ref();
        targets.timed.set(timer.is_some());
        if let Some(t) = timer {
            t.start(cmd);
        }
        // 1. Offscreen passes: first the once-per-frame ones (explosion maps,
        //    which any view may read, then cube maps), then each portal's
        //    (texture mirrors' and refractors' images).
        self.each_technique(targets, |t, own| t.frame_offscreen(&frame, own));
        if let Some(t) = timer {
            t.end_of(cmd, 0);
        }
        each(&|t, node, own| t.offscreen(&frame, node, own));
        if let Some(t) = timer {
            t.end_of(cmd, 1);
        }
        if let Some(t) = timer {
            // The views are looked at only on the driver that needs it.
            let crashes = self.ctx.statistics_crash_interpolated()
                && tree
                    .views
                    .iter()
                    .any(|v| v.program == VertexProgram::CurvedInterpolated);
            t.count_from(cmd, crashes);
        }
        // 2. The main pass: far depth, stencil 0, colour only where drawn.
        attachments_writable(device, cmd, [&targets.hdr, &targets.output, &targets.depth]);
        // Its depth is kept: the encode pass reads where something was drawn.
        begin_rendering(
            device,
            cmd,
            &targets.hdr,
            &targets.depth,
            frame.background,
            Scope::Main,
            None,
        );
        // 3. Portals finished before the real scene (they need the untouched
        //    image around them).
        each(&|t, node, own| t.before_scene(&frame, node, own));
        // 4. The real scene through the main camera, with the portals whose
        //    role is `Portal`, recursively.
        draw_region(&frame, &tree.root, 0, Some(&roles));
        // 5. Portals drawn over the real scene by their own techniques.
        each(&|t, node, own| t.after_scene(&frame, node, own));
        self.each_technique(targets, |t, own| t.frame_after_scene(&frame, own));
        // SAFETY: rendering began in begin_rendering.
        unsafe { device.cmd_end_rendering(cmd) };
        if let Some(t) = timer {
            t.count_to(cmd);
            t.end_of(cmd, 2);
        }
        // 6. Linear HDR to exact 8-bit sRGB where something was drawn (the
        //    background elsewhere), then back to the host.
        let hdr = (targets.hdr.handle(), targets.hdr.desc().full_range());
        transition(
            device,
            cmd,
            hdr.0,
            hdr.1,
            Transition::COLOR_ATTACHMENT_TO_STORAGE_READ,
        );
        let depth = (targets.depth.handle(), targets.depth.desc().full_range());
        let area = frame.rec.area();
        transition(
            device,
            cmd,
            depth.0,
            depth.1,
            Transition::DEPTH_WRITTEN_TO_TESTED,
        );
        self.encoder.record(
            cmd,
            &targets.encode_set,
            &targets.output,
            &targets.depth,
            Coverage::Drawn {
                clear: self.encoded_background,
                rect: drawn_rect(&tree.root.view, self.resources.bounds.iter().copied(), area),
            },
        );
        if let Some(t) = timer {
            t.end_of(cmd, 3);
        }
        transition(
            device,
            cmd,
            targets.output.handle(),
            targets.output.desc().full_range(),
            Transition::OUTPUT_TO_TRANSFER,
        );
        if readback {
            readback::record_copy(device, cmd, &targets.output, &targets.readback);
        }
        if let Some(t) = timer {
            t.end_of(cmd, 4);
        }
        let mut stats = stats.into_inner();
        stats.draws = draws.get();
        stats
    }
}

impl Renderer {
    /// Calls `step` with every technique and its targets, in registration order.
    fn each_technique(
        &self,
        targets: &FrameTargets,
        step: impl Fn(&dyn Technique, Option<&dyn Any>),
    ) {
        for (i, t) in self.techniques.iter().enumerate() {
            step(t, targets.techniques.get(i).and_then(|t| t.as_deref()));
        }
    }
}

/// Everything a cube map's faces show: the renderer's generation and each
/// node of the face trees — its portal, what it leaves out, its depth and
/// its view, bit for bit (the place of a view's explosion maps aside, which
/// moves with the camera's paths).
fn cube_key(generation: u64, faces: &[PathNode]) -> u64 {
    fn node(n: &PathNode, h: &mut impl Hasher, bytes: &mut Vec<u8>) {
        (n.portal, n.excluded, n.depth).hash(h);
        let mut view = n.view;
        view.curved[2] = 0;
        view.placed = 0;
        bytes.clear();
        view.write(bytes);
        bytes.hash(h);
        n.children.len().hash(h);
        n.children.iter().for_each(|c| node(c, h, bytes));
    }
    let mut h = std::collections::hash_map::DefaultHasher::new();
    let mut bytes = Vec::new();
    generation.hash(&mut h);
    faces.iter().for_each(|f| node(f, &mut h, &mut bytes));
    h.finish()
}

/// A frame's attachments — its HDR target and 8-bit output, and its depth —
/// from "don't care" to writable.
pub(super) fn attachments_writable(
    device: &ash::Device,
    cmd: vk::CommandBuffer,
    [hdr, output, depth]: [&Image; 3],
) {
    for image in [hdr, output] {
        transition(
            device,
            cmd,
            image.handle(),
            image.desc().full_range(),
            Transition::COLOR_ATTACHMENT,
        );
    }
    transition(
        device,
        cmd,
        depth.handle(),
        depth.desc().full_range(),
        Transition::DEPTH_STENCIL_ATTACHMENT,
    );
}

/// How a rendering scope into an HDR colour target and its depth-stencil
/// target starts and ends. Depth always starts at the far plane and the
/// stencil at 0.
#[derive(Clone, Copy, PartialEq, Eq, Debug)]
pub enum Scope {
    /// An image read as a whole afterwards (a texture mirror's or
    /// refractor's image, a cube face): colour cleared to the background
    /// (its alpha: what a cube map stores as the distance of what it does
    /// not see); depth and stencil discarded after it.
    Image,
    /// The main pass: colour not cleared, depth and stencil kept. The encode
    /// pass reads only pixels whose depth is nearer than the far plane, and
    /// every draw that writes such a depth writes its colour too (the region
    /// fills write the background at the far plane), so no pixel it reads
    /// is one the clear would have set: clearing 16 bytes a pixel for
    /// nothing was about a third of an empty frame on lavapipe
    /// (docs/performance.md).
    Main,
}

/// Begins dynamic rendering into `color` and `depth` (depth + stencil) as
/// `scope` says, with `background` the linear colour an image is cleared to:
/// how the main pass and every offscreen image of a virtual scene start.
/// With an `area`, only that part of the images is cleared and drawn.
pub fn begin_rendering(
    device: &ash::Device,
    cmd: vk::CommandBuffer,
    color: &Image,
    depth: &Image,
    background: Vec4,
    scope: Scope,
    area: Option<vk::Rect2D>,
) {
    let load = match scope {
        Scope::Image => ColorLoad::Clear(background.to_array()),
        Scope::Main => ColorLoad::Discard,
    };
    let colors = [ColorAttachment::new(color.view(), load)];
    let mut set = AttachmentSet::new(color.desc().extent, &colors).with_depth(DepthAttachment {
        store: scope == Scope::Main,
        ..DepthAttachment::cleared(depth.view())
    });
    if let Some(area) = area {
        set = set.with_area(area);
    }
    rendering::begin_rendering(device, cmd, &set);
}
