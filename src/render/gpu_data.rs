//! The byte layouts the shaders read (`shaders/include/scene_data.glsl`):
//! std430 storage buffers and the push-constant block, written field by field
//! so no `unsafe` casting is needed.

use glam::{Mat4, Vec3, Vec4};

use crate::scene::{LightKind, Scene};

/// Appends little-endian 32-bit values to a byte buffer.
#[derive(Default)]
pub struct Std430(pub Vec<u8>);

impl Std430 {
    /// Appends floats.
    pub fn f32s(&mut self, values: &[f32]) -> &mut Self {
        for v in values {
            self.0.extend_from_slice(&v.to_le_bytes());
        }
        self
    }

    /// Appends unsigned integers.
    pub fn u32s(&mut self, values: &[u32]) -> &mut Self {
        for v in values {
            self.0.extend_from_slice(&v.to_le_bytes());
        }
        self
    }

    /// Appends a vec4.
    pub fn vec4(&mut self, v: Vec4) -> &mut Self {
        self.f32s(&v.to_array())
    }
}

/// The `Frame` buffer: ambient, light count, lights.
pub fn frame_bytes(scene: &Scene) -> Vec<u8> {
    let mut w = Std430::default();
    w.vec4(scene.render.ambient.extend(0.0))
        .u32s(&[scene.lights.len() as u32, 0, 0, 0]);
    for light in &scene.lights {
        let position = match light.kind {
            LightKind::Point(p) => p.extend(1.0),
            LightKind::Directional(d) => d.extend(0.0),
        };
        w.vec4(position)
            .vec4((light.color * light.intensity).extend(0.0));
    }
    w.0
}

/// The `Materials` buffer.
pub fn material_bytes(scene: &Scene) -> Vec<u8> {
    let mut w = Std430::default();
    for m in &scene.materials {
        let tex = m.texture.map_or(-1.0, |t| t as f32);
        w.vec4(m.diffuse.extend(tex))
            .vec4(m.specular.extend(m.shininess))
            .vec4(m.emissive.extend(0.0))
            .vec4(m.reflectance.extend(0.0));
    }
    w.0
}

/// The push-constant block of every scene draw.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Push {
    /// Projection · view (· reflection, for a virtual scene).
    pub clip_from_world: Mat4,
    /// World-space clip plane (a, b, c, d): kept where a·x + b·y + c·z + d ≥ 0.
    pub clip_plane: Vec4,
    /// The eye position the shading uses.
    pub eye: Vec3,
    /// Material index.
    pub material: u32,
}

/// Size of the push-constant block in bytes (within the 128 every device has).
pub const PUSH_SIZE: u32 = 112;

/// A clip plane that keeps everything.
pub const NO_CLIP: Vec4 = Vec4::new(0.0, 0.0, 0.0, 1.0);

impl Push {
    /// The block's bytes.
    pub fn bytes(&self) -> Vec<u8> {
        let mut w = Std430::default();
        w.f32s(&self.clip_from_world.to_cols_array())
            .vec4(self.clip_plane)
            .vec4(self.eye.extend(0.0))
            .u32s(&[self.material, 0, 0, 0]);
        debug_assert_eq!(w.0.len(), PUSH_SIZE as usize);
        w.0
    }
}
