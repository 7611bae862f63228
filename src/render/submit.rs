//! Frames submitted and read back: one at a time ([`Renderer::render`],
//! [`Renderer::time_frame`]) or overlapped, each in a frame slot of its own
//! ([`Renderer::submit_frame`], [`Renderer::finish_frame`],
//! [`Renderer::read_frame`]), so that one frame's recording runs while the
//! one before it is still on the GPU and its image is read and encoded
//! (`mirage capture` on a GPU, and `mirage bench --in-flight`).

use std::time::{Duration, Instant};

use ash::vk;
use image::RgbImage;

use super::targets::FrameTargets;
use super::{FrameStats, FrameTime, Renderer};
use crate::error::{Error, Result};
use crate::gpu::commands::{submit, Pending};

impl Drop for Renderer {
    /// Waits for every frame still in flight before anything it uses (the
    /// scene's buffers, the pipelines, the targets) is freed: fields drop
    /// in declaration order, and the slots come after the resources.
    fn drop(&mut self) {
        for slot in &mut self.slots {
            drop(slot.pending.take());
        }
    }
}

/// A frame on the GPU: its submission, and what finishing it reports.
pub(super) struct InFlight {
    submission: Pending,
    start: Instant,
    record: Duration,
    stats: FrameStats,
}

impl Renderer {
    /// Plans and records the next frame into frame slot `slot`, with the
    /// copy back to the slot's host buffer, and submits it without waiting.
    /// [`Renderer::finish_frame`] waits for it, and must have finished the
    /// slot's previous frame (refused otherwise: its image would be lost);
    /// slots are made by [`Renderer::set_frames_in_flight`].
    pub fn submit_frame(&mut self, slot: usize) -> Result<()> {
        if self.slots.get(slot).is_some_and(|s| s.pending.is_some()) {
            return Err(Error::Usage(format!(
                "frame slot {slot} still has a frame in flight: finish it first"
            )));
        }
        let start = Instant::now();
        let (tree, targets) = self.prepare(slot)?;
        let mut record = Duration::ZERO;
        let submitted = submit(&self.ctx, "rendering a frame", |cmd| {
            let recording = Instant::now();
            let stats = self.record_frame(cmd, &targets, &tree, true);
            record = recording.elapsed();
            Ok(stats)
        });
        self.slots[slot].targets = Some(targets);
        let (stats, submission) = match submitted {
            Ok(s) => s,
            Err(e) => {
                // Recorded but never run: what it marked kept (cube maps) is not drawn.
                self.remake_targets();
                return Err(e);
            }
        };
        self.slots[slot].pending = Some(InFlight {
            submission,
            start,
            record,
            stats,
        });
        Ok(())
    }

    /// Waits for the frame submitted into `slot` and returns how long it
    /// took, from its planning to the GPU's fence (or to this call, where
    /// it comes after the fence: with frames in flight, it includes what
    /// the host did meanwhile); its statistics become
    /// [`Renderer::last_frame_stats`].
    pub fn finish_frame(&mut self, slot: usize) -> Result<FrameTime> {
        let Some(f) = self.slots.get_mut(slot).and_then(|s| s.pending.take()) else {
            return Err(Error::Usage(format!("no frame in flight in slot {slot}")));
        };
        if let Err(e) = f.submission.wait() {
            self.remake_targets(); // what it kept (cube maps) may be half drawn
            return Err(e);
        }
        let wall = f.start.elapsed();
        self.stats = f.stats;
        Ok(FrameTime {
            wall,
            record: f.record,
            passes: self.pass_times(slot),
            counts: self.pass_counts(slot),
        })
    }

    /// The 8-bit sRGB image of the frame last finished in `slot`.
    pub fn read_frame(&self, slot: usize) -> Result<RgbImage> {
        let targets = self
            .slots
            .get(slot)
            .filter(|s| s.pending.is_none())
            .and_then(|s| s.targets.as_ref())
            .ok_or_else(|| Error::Usage(format!("no finished frame in slot {slot}")))?;
        read_rgb(targets)
    }

    /// Renders one frame, with the copy back to the host buffer but without
    /// reading it, and returns how long it took (for `mirage bench`).
    pub fn time_frame(&mut self) -> Result<FrameTime> {
        self.submit_frame(0)?;
        self.finish_frame(0)
    }

    /// Renders one frame and reads it back as 8-bit sRGB.
    pub fn render(&mut self) -> Result<RgbImage> {
        self.submit_frame(0)?;
        self.finish_frame(0)?;
        log::info!(
            "frame: mirror paths per depth {:?}, {} draw calls",
            self.stats.paths,
            self.stats.draws
        );
        self.read_frame(0)
    }
}

/// The frame just rendered into `targets`, without its alpha channel.
fn read_rgb(targets: &FrameTargets) -> Result<RgbImage> {
    let vk::Extent2D { width, height } = targets.extent();
    let rgba = targets.readback.read()?;
    let rgb: Vec<u8> = rgba
        .chunks_exact(4)
        .flat_map(|p| [p[0], p[1], p[2]])
        .collect();
    RgbImage::from_raw(width, height, rgb).ok_or(Error::Vulkan {
        context: "reading back a frame of the wrong size",
        result: vk::Result::ERROR_UNKNOWN,
    })
}
