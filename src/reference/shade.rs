//! The shading equation of docs/scene-format.md on the CPU, and texture lookups that
//! match the GPU sampler (sRGB decode, then bilinear, repeat, no mipmaps).

use glam::{Vec2, Vec3};

use super::color::srgb_to_linear;
use crate::scene::{LightKind, Material, Scene, Texture};

/// A texture decoded to linear floats once, for fast bilinear lookups.
pub struct LinearTexture {
    width: u32,
    height: u32,
    texels: Vec<Vec3>,
}

impl LinearTexture {
    /// Decodes `t` from sRGB.
    pub fn new(t: &Texture) -> LinearTexture {
        let texels = t
            .rgba
            .chunks_exact(4)
            .map(|p| {
                Vec3::new(
                    srgb_to_linear(p[0]),
                    srgb_to_linear(p[1]),
                    srgb_to_linear(p[2]),
                )
            })
            .collect();
        LinearTexture {
            width: t.width,
            height: t.height,
            texels,
        }
    }

    /// Bilinear lookup at scene uv (v = 0 is the bottom row), repeat addressing,
    /// texel centres at half-integers, as Vulkan's LINEAR filter does.
    fn sample(&self, uv: Vec2) -> Vec3 {
        let (w, h) = (self.width as i64, self.height as i64);
        let x = uv.x * w as f32 - 0.5;
        let y = (1.0 - uv.y) * h as f32 - 0.5;
        let (x0, y0) = (x.floor(), y.floor());
        let (fx, fy) = (x - x0, y - y0);
        let at = |i: i64, j: i64| self.texels[(j.rem_euclid(h) * w + i.rem_euclid(w)) as usize];
        let (i, j) = (x0 as i64, y0 as i64);
        let top = at(i, j).lerp(at(i + 1, j), fx);
        let bottom = at(i, j + 1).lerp(at(i + 1, j + 1), fx);
        top.lerp(bottom, fy)
    }
}

/// `local` of docs/scene-format.md at point `p` with unit normal `n`, seen along
/// unit direction `view` (pointing from the surface towards the viewer).
pub fn local(
    scene: &Scene,
    textures: &[LinearTexture],
    m: &Material,
    p: Vec3,
    n: Vec3,
    uv: Vec2,
    view: Vec3,
) -> Vec3 {
    let kd = match m.texture {
        Some(t) => m.diffuse * textures[t].sample(uv),
        None => m.diffuse,
    };
    let mut c = m.emissive + scene.render.ambient * kd;
    for light in &scene.lights {
        let l = match light.kind {
            LightKind::Point(pos) => (pos - p).normalize(),
            LightKind::Directional(d) => -d,
        };
        let ndl = n.dot(l);
        if ndl > 0.0 {
            let h = (l + view).normalize();
            let spec = n.dot(h).max(0.0).powf(m.shininess);
            c += light.intensity * light.color * (kd * ndl + m.specular * spec);
        }
    }
    c
}
