//! The bytes the shaders read (`shaders/include/scene_data.glsl`): the std430
//! storage buffers and the push-constant block, written field by field so no
//! `unsafe` casting is needed. Materials follow `layouts::MATERIAL`.

use glam::Vec4;

use super::layouts::{LayoutWriter, MATERIAL};

use crate::scene::{LightKind, Material, Scene};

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

/// The `Frame` buffer: the subdivided vertex count, and 0 where shaders
/// read `view` (scene_data.glsl says why).
pub fn frame_bytes(fine_vertices: u32) -> Vec<u8> {
    let mut w = Std430::default();
    w.u32s(&[0, fine_vertices, 0, 0]);
    w.0
}

/// Bytes of one light in the `Lights` uniform buffer (two vec4).
pub const LIGHT_BYTES: usize = 32;

/// The `Lights` uniform buffer (`shaders/include/shading.glsl`): the ambient
/// light, then each light, then one unused light, since the shaders declare
/// `LIGHT_COUNT + 1` of them (an array cannot be empty).
pub fn light_bytes(scene: &Scene) -> Vec<u8> {
    let mut w = Std430::default();
    w.vec4(scene.render.ambient.extend(0.0));
    for light in &scene.lights {
        let position = match light.kind {
            LightKind::Point(p) => p.extend(1.0),
            LightKind::Directional(d) => d.extend(0.0),
        };
        w.vec4(position)
            .vec4((light.color * light.intensity).extend(0.0));
    }
    w.vec4(Vec4::ZERO).vec4(Vec4::ZERO);
    w.0
}

/// The `Materials` buffer: one [`MATERIAL`] block per scene material.
pub fn material_bytes(scene: &Scene) -> Vec<u8> {
    let mut bytes = Vec::new();
    for m in &scene.materials {
        write_material(m, &mut bytes);
    }
    bytes
}

/// Appends one material's block; false if the writer does not follow
/// [`MATERIAL`] (a programming error the unit test below catches).
fn write_material(m: &Material, bytes: &mut Vec<u8>) -> bool {
    let tex = m.texture.map_or(-1.0, |t| t as f32);
    let mut w = LayoutWriter::new(MATERIAL, bytes);
    w.vec4("diffuse", m.diffuse.extend(tex).to_array())
        .vec4("specular", m.specular.extend(m.shininess).to_array())
        .vec4("emissive", m.emissive.extend(0.0).to_array())
        .vec4("reflectance", m.reflectance.extend(0.0).to_array())
        .vec4("transmittance", m.transmittance.extend(m.ior).to_array())
        .uvec4("flags", [u32::from(m.fresnel), 0, 0, 0]);
    w.complete()
}

/// The push-constant block of every scene draw: what differs per piece
/// (the view is in the frame's view buffer).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Push {
    /// Material index (`ids.x`).
    pub material: u32,
    /// Words a technique's own shader reads (`ids.yzw`); zero elsewhere.
    pub extra: [u32; 3],
}

/// Size of the push-constant block in bytes.
pub const PUSH_SIZE: u32 = 16;

impl Push {
    /// The block's bytes.
    pub fn bytes(&self) -> [u8; PUSH_SIZE as usize] {
        let mut out = [0; PUSH_SIZE as usize];
        for (i, word) in std::iter::once(self.material).chain(self.extra).enumerate() {
            out[4 * i..4 * i + 4].copy_from_slice(&word.to_le_bytes());
        }
        out
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::render::layouts::block_size;

    #[test]
    fn material_block_follows_the_layout_table() {
        let m = Material {
            ior: 1.33,
            fresnel: true,
            texture: Some(2),
            ..Material::default()
        };
        let mut bytes = Vec::new();
        assert!(write_material(&m, &mut bytes));
        assert_eq!(bytes.len(), block_size(MATERIAL));
        let word = |i: usize| f32::from_le_bytes(bytes[4 * i..4 * i + 4].try_into().unwrap());
        assert_eq!(word(3), 2.0, "texture index in diffuse.a");
        assert_eq!(word(19), 1.33, "ior in transmittance.a");
        assert_eq!(u32::from_le_bytes(bytes[80..84].try_into().unwrap()), 1);
    }
}
