//! What a renderer's user changes between frames — camera, size, bounces,
//! techniques and their parameters — and what it can ask about the scene's
//! portals and cube-map objects. Every change applies from the next frame.

use super::portal::{self, Kind, PortalTransform};
use super::probe::Probe;
use super::{FrameStats, MirrorCorrections, Renderer, Slot};
use crate::error::{Error, Result};
use crate::scene::{self, Camera, ReflectTechnique, RefractTechnique, Scene};

impl Renderer {
    /// Marks what is drawn as changed, so that no image kept from an earlier
    /// frame (a cube map) is reused. Every setter here calls it, except those
    /// of the camera and the size, which no kept image depends on.
    fn changed(&mut self) {
        self.generation += 1;
    }

    /// Replaces the camera for later frames.
    pub fn set_camera(&mut self, camera: Camera) {
        self.camera = camera;
    }

    /// Changes the output size for later frames.
    pub fn set_size(&mut self, width: u32, height: u32) {
        self.size = (width, height);
    }

    /// Changes the most mirror reflections per path for later frames.
    pub fn set_bounces(&mut self, bounces: u32) -> Result<()> {
        self.changed();
        scene::check_bounces(bounces, self.mirror_count())
            .map_err(|m| Error::Usage(format!("bounces = {m}")))?;
        self.bounces = bounces;
        Ok(())
    }

    /// Turns every virtual scene (mirrors and refractors) on or off for later
    /// frames; off, reflectors and refractors show their local colour only.
    pub fn set_virtual_scenes(&mut self, on: bool) {
        self.changed();
        self.portals_on = on;
    }

    /// Switches the virtual-scene corrections (see [`MirrorCorrections`]).
    pub fn set_mirror_corrections(&mut self, corrections: MirrorCorrections) {
        self.changed();
        self.corrections = corrections;
    }

    /// GPU milliseconds of each pass of [`super::timing::PASSES`] in the last frame
    /// recorded in `slot` (call only once that frame's work has finished).
    pub fn pass_times(&self, slot: usize) -> Option<Vec<f64>> {
        let targets = self.slots.get(slot)?.targets.as_ref()?;
        targets
            .timer
            .as_ref()
            .filter(|_| targets.timed.get())
            .and_then(|t| t.read())
    }

    /// The main pass's (triangles, fragments) of the frame last finished
    /// in `slot`, where the device counts them.
    pub fn pass_counts(&self, slot: usize) -> Option<[u64; 2]> {
        let targets = self.slots.get(slot)?.targets.as_ref()?;
        targets
            .timer
            .as_ref()
            .filter(|_| targets.timed.get())
            .and_then(|t| t.read_counts())
    }

    /// How many frames may be in flight at once (each gets its own targets).
    /// Call only while no frame is in flight.
    pub fn set_frames_in_flight(&mut self, frames: usize) {
        self.slots.resize_with(frames.max(1), Slot::default);
    }

    /// The planar mirrors: (object index, technique, `reflect.resolution`).
    pub fn mirrors(&self) -> Vec<(usize, ReflectTechnique, Option<u32>)> {
        self.portals
            .iter()
            .filter_map(|m| match m.technique {
                Kind::Reflect(t) if t.is_planar() => Some((m.object, t, m.resolution)),
                _ => None,
            })
            .collect()
    }

    /// The planar refractors: (object index, technique, `ior`).
    pub fn refractors(&self) -> Vec<(usize, RefractTechnique, f32)> {
        self.portals
            .iter()
            .filter_map(|p| match (p.technique, p.transform) {
                (Kind::Refract(t), PortalTransform::Refract { ior, .. }) => {
                    Some((p.object, t, ior))
                }
                _ => None,
            })
            .collect()
    }

    /// Changes one planar refractor's technique and index of refraction for
    /// later frames (the reference tracer keeps the scene's `ior`).
    pub fn set_refractor(&mut self, object: usize, technique: RefractTechnique, ior: f32) {
        self.changed();
        let mut changed = false;
        for p in self.portals.iter_mut().filter(|p| p.object == object) {
            if let Kind::Refract(old) = p.technique {
                changed |= old != technique;
                p.technique = Kind::Refract(technique);
            }
            if let PortalTransform::Refract { ior: old, .. } = &mut p.transform {
                *old = ior;
            }
        }
        if changed {
            self.remake_targets(); // another technique may need other targets
        }
    }

    /// The objects drawn through a cube map: (object index, technique, cube
    /// face size, `ior`).
    pub fn probes(&self) -> Vec<(usize, Kind, u32, f32)> {
        self.probes
            .iter()
            .map(|p| (p.object, p.technique, p.resolution, p.ior))
            .collect()
    }

    /// Changes a cube-map object's technique (within its kind: a refractor
    /// stays a refractor), face size and `ior` for later frames.
    pub fn set_probe(&mut self, object: usize, technique: Kind, resolution: u32, ior: f32) {
        self.changed();
        let mut remake = false;
        for p in self.probes.iter_mut().filter(|p| p.object == object) {
            let same_kind = matches!(
                (p.technique, technique),
                (Kind::Reflect(_), Kind::Reflect(_)) | (Kind::Refract(_), Kind::Refract(_))
            );
            if same_kind {
                // The cube's size, or the back-face images envmap-pixel needs.
                remake |= p.resolution != resolution.max(1) || p.technique != technique;
                p.technique = technique;
            }
            p.resolution = resolution.max(1);
            p.ior = ior;
        }
        if remake {
            self.remake_targets(); // its cube map or back-face images change
        }
    }

    /// Draws every planar refractor with `technique` in later frames.
    pub fn set_planar_refraction(&mut self, technique: RefractTechnique) {
        self.changed();
        for p in &mut self.portals {
            if let Kind::Refract(_) = p.technique {
                p.technique = Kind::Refract(technique);
            }
        }
        self.remake_targets();
    }

    /// Whether the scene has planar refractors.
    pub fn has_planar_refractors(&self) -> bool {
        self.portals
            .iter()
            .any(|p| matches!(p.technique, Kind::Refract(_)))
    }

    /// Changes one planar mirror's technique and texture resolution for later frames.
    pub fn set_mirror(
        &mut self,
        object: usize,
        technique: ReflectTechnique,
        resolution: Option<u32>,
    ) {
        self.changed();
        let mut changed = false;
        let kind = Kind::Reflect(technique);
        for m in self.portals.iter_mut().filter(|m| m.object == object) {
            if m.is_planar_mirror() {
                changed |= (m.technique, m.resolution) != (kind, resolution);
                (m.technique, m.resolution) = (kind, resolution);
            }
        }
        if changed {
            self.remake_targets(); // texture mirrors need (or no longer need) their images
        }
    }

    /// The most mirror reflections per path of later frames.
    pub fn bounces(&self) -> u32 {
        self.bounces
    }

    /// `render.max_edge` of the geometry that exact refraction and the
    /// curved techniques bend; None when the scene has none to bend.
    pub fn max_edge(&self) -> Option<f32> {
        self.resources.fine.as_ref().map(|f| f.max_edge)
    }

    /// The size of later frames.
    pub fn size(&self) -> (u32, u32) {
        self.size
    }

    /// What the last frame drew (mirror paths per depth, draw calls).
    pub fn last_frame_stats(&self) -> &FrameStats {
        &self.stats
    }

    /// How many planar mirrors there are (the count the bounce limit is for).
    fn mirror_count(&self) -> usize {
        self.portals.iter().filter(|p| p.is_planar_mirror()).count()
    }

    /// Whether the scene has planar mirrors.
    pub fn has_planar_mirrors(&self) -> bool {
        self.portals.iter().any(|p| p.is_planar_mirror())
    }

    /// Makes triangles `triangles` of object `object` a planar mirror of
    /// their own, drawn with `technique` and weighted by the object's
    /// material `reflectance`; the rest of the object stays ordinary
    /// geometry. The triangles must lie in one plane.
    pub fn add_triangle_mirror(
        &mut self,
        scene: &Scene,
        object: usize,
        triangles: std::ops::Range<usize>,
        technique: ReflectTechnique,
    ) -> Result<()> {
        self.changed();
        let mut mirror = portal::triangle_mirror(scene, object, triangles.clone(), technique)?;
        scene::check_bounces(self.bounces, self.mirror_count() + 1)
            .map_err(|m| Error::Usage(format!("bounces = {m}")))?;
        let whole = self.resources.objects[object];
        let taken: Vec<usize> = self.portals.iter().map(|p| p.piece).collect();
        mirror.piece = portal::split_piece(&mut self.pieces, whole, triangles.clone(), &taken)
            .ok_or_else(|| {
                Error::Usage(format!(
                    "object {object}: triangles {triangles:?} already belong to another portal"
                ))
            })?;
        self.portals.push(mirror);
        self.remake_targets();
        Ok(())
    }

    /// Draws every planar mirror with `technique` in later frames.
    pub fn set_planar_technique(&mut self, technique: ReflectTechnique) {
        self.changed();
        for mirror in self.portals.iter_mut().filter(|m| m.is_planar_mirror()) {
            mirror.technique = Kind::Reflect(technique);
        }
        self.remake_targets(); // texture mirrors need (or no longer need) their images
    }

    /// The curved reflectors: (object index, technique, map or cube size).
    pub fn curved_reflectors(&self) -> Vec<(usize, ReflectTechnique, u32)> {
        self.curved
            .iter()
            .enumerate()
            // One entry per object, not per sheet: its sheets agree.
            .filter(|(i, p)| *i == 0 || self.curved[i - 1].object != p.object)
            .filter_map(|(_, p)| match (p.technique, p.transform) {
                (Kind::Reflect(t), PortalTransform::Curved(c)) => Some((p.object, t, c.map_size)),
                _ => None,
            })
            .collect()
    }

    /// Draws curved reflector `object` with `technique` (any of the four;
    /// a planar technique is ignored) and a map (explosion) or cube
    /// (envmap) of side `size` in later frames.
    pub fn set_curved(&mut self, object: usize, technique: ReflectTechnique, size: u32) {
        self.changed();
        if technique.is_planar() {
            return;
        }
        let mut sheets = Vec::new();
        for sheet in self.curved.iter_mut().filter(|p| p.object == object) {
            if let PortalTransform::Curved(c) = &mut sheet.transform {
                c.map_size = size.clamp(1, 4096);
                sheet.technique = Kind::Reflect(technique);
                sheets.push(*sheet);
            }
        }
        if sheets.is_empty() {
            return;
        }
        // It is drawn either as portals or through a cube map (a probe).
        self.portals
            .retain(|p| !(p.object == object && matches!(p.transform, PortalTransform::Curved(_))));
        self.probes
            .retain(|p| !(p.object == object && p.reflects()));
        if technique == ReflectTechnique::Envmap {
            self.probes.push(Probe::of_curved(&sheets));
        } else {
            self.portals.extend(sheets);
        }
        self.remake_targets();
    }
}
