//! The renderers of one scene's captures, one per (reflect, refract)
//! choice, kept for its other captures (bounces, size and camera are set
//! on it). A capture is started — planned, recorded and submitted — while
//! the one before it may still be on the GPU, and finished — waited for and
//! read back — after the next has started: each renderer has two frame
//! slots and alternates between them, so the GPU is not idle while a frame
//! is read back and handed to the PNG encoders. Not on a CPU device
//! (lavapipe), whose frames run on the cores that reading back and encoding
//! need: there two in flight measured no faster at 160×90 and 4 % slower at
//! 1280×720 (docs/performance.md), and frames go one at a time.

use std::collections::HashMap;
use std::sync::Arc;

use image::RgbImage;

use super::set::Capture;
use crate::error::{Error, Result};
use crate::gpu::Context;
use crate::{Renderer, Scene};

/// Frames in flight per renderer, on a GPU: the capture being finished and
/// the one being recorded.
const SLOTS: usize = 2;

/// A capture submitted and not yet finished.
pub struct Started {
    key: String,
    slot: usize,
    /// Validation messages while it was recorded and submitted.
    messages: u32,
}

/// The renderers of one scene, each with the slot its next capture takes.
pub struct Frames<'a> {
    ctx: &'a Arc<Context>,
    scene: &'a Scene,
    renderers: HashMap<String, (Renderer, usize)>,
    /// Frame slots per renderer.
    slots: usize,
}

impl<'a> Frames<'a> {
    /// No renderer yet for `scene`; each will keep `in_flight` frames in
    /// flight (None: [`SLOTS`], or 1 on a CPU device; at most [`SLOTS`]
    /// are used).
    pub fn new(ctx: &'a Arc<Context>, scene: &'a Scene, in_flight: Option<usize>) -> Frames<'a> {
        let default = if ctx.is_cpu() { 1 } else { SLOTS };
        Frames {
            ctx,
            scene,
            renderers: HashMap::new(),
            slots: in_flight.unwrap_or(default).clamp(1, SLOTS),
        }
    }

    /// Whether capture `c` starts before the one before it is finished
    /// (then [`Frames::start`], then [`Frames::finish`] of the one before;
    /// else the other way round): where frames may overlap and its renderer
    /// is made (making one takes longer than a frame, and would count in
    /// the time of the frame in flight).
    pub fn overlaps(&self, c: &Capture) -> bool {
        self.slots > 1 && self.renderers.contains_key(&key(c))
    }

    /// Submits capture `c` on its renderer (made at its first capture),
    /// in the slot after the one its last capture took.
    pub fn start(&mut self, c: &Capture) -> Result<Started> {
        let key = key(c);
        if !self.renderers.contains_key(&key) {
            let mut base = self.scene.clone();
            if let Some(t) = c.reflect {
                base.set_reflect_technique(t);
            }
            if let Some(t) = c.refract {
                base.set_planar_refraction(t);
            }
            let mut renderer = Renderer::with_context(self.ctx.clone(), &base)?;
            renderer.set_frames_in_flight(self.slots);
            self.renderers.insert(key.clone(), (renderer, 0));
        }
        let (renderer, next) = self.renderers.get_mut(&key).expect("inserted above");
        let slot = *next;
        *next = (slot + 1) % self.slots;
        let scene = self.scene;
        let (width, height) = c.size.unwrap_or((scene.render.width, scene.render.height));
        renderer.set_size(width, height);
        renderer.set_bounces(c.bounces.unwrap_or(scene.render.bounces))?;
        renderer.set_camera(c.camera);
        let counts = self.ctx.validation();
        let before = counts.total();
        renderer.submit_frame(slot)?;
        Ok(Started {
            key,
            slot,
            messages: counts.total().saturating_sub(before),
        })
    }

    /// Waits for `started` and reads its image back, with its frame time in
    /// ms (planning to the GPU's fence, or to this call where the next
    /// capture was started first: then it includes that capture's planning
    /// and recording); an error where the validation
    /// layer reported anything while it was recorded, submitted or waited for.
    pub fn finish(&mut self, started: Started) -> Result<(RgbImage, f64)> {
        let Started {
            key,
            slot,
            messages,
        } = started;
        let renderer = &mut self
            .renderers
            .get_mut(&key)
            .ok_or_else(|| Error::Usage(format!("no renderer for {key}")))?
            .0;
        let counts = self.ctx.validation();
        let before = counts.total();
        let time = renderer.finish_frame(slot)?;
        let image = renderer.read_frame(slot)?;
        if messages + counts.total().saturating_sub(before) > 0 {
            return Err(Error::NoVulkan(
                "the Vulkan validation layer reported problems (see above)".into(),
            ));
        }
        Ok((image, time.wall.as_secs_f64() * 1e3))
    }
}

/// The renderer a capture is drawn by: its reflect and refract choice.
fn key(c: &Capture) -> String {
    format!("{:?}/{:?}", c.reflect, c.refract)
}
