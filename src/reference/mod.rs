//! The reference ray tracer: the physical answer every technique is measured
//! against. It reads the same [`Scene`] as the rasterizer and implements
//! docs/scene-format.md exactly — one ray through each pixel centre, one-sided
//! triangles, interpolated normals and uvs, the same local shading — plus
//! perfect mirror reflection and Snell refraction with total internal
//! reflection and optional Fresnel weights. A path has at most
//! [`MAX_SEGMENTS`] segments.

mod accel;
pub(crate) mod color;
mod shade;

use glam::{Vec2, Vec3};
use image::RgbImage;
use indicatif::{ProgressBar, ProgressStyle};
use rayon::prelude::*;

use crate::optics::{fresnel, reflect, refract};
use crate::scene::{Object, Scene};
use accel::{Accel, Hit};
use color::linear_to_srgb;
use shade::{local, LinearTexture};

/// Most ray segments one eye path may have (eye ray plus reflections and
/// refractions); past it the path sees the surface's local colour only.
pub const MAX_SEGMENTS: u32 = 16;

/// How far secondary rays start off their surface, so that they do not hit
/// the surface they leave: relative to the size of the object left and to
/// the magnitude of the point (the float error of a hit grows with both).
/// It was relative to the whole scene's size, so one huge object (a plane
/// of 1e5, far below everything) moved every ray's start by over a unit.
const EPSILON_SCALE: f32 = 1e-5;

/// The state of one path: how many segments and mirror reflections it has used.
#[derive(Debug, Clone, Copy)]
struct Path {
    segments: u32,
    reflections: u32,
}

/// A scene prepared for ray tracing.
pub struct Reference<'a> {
    scene: &'a Scene,
    accel: Accel,
    textures: Vec<LinearTexture>,
    /// Each object's own start offset for rays leaving it, before the
    /// point's magnitude is taken into account ([`EPSILON_SCALE`]).
    epsilon: Vec<f32>,
}

impl<'a> Reference<'a> {
    /// Builds the acceleration structure and decodes the textures of `scene`.
    pub fn new(scene: &'a Scene) -> Reference<'a> {
        let epsilon = scene
            .objects
            .iter()
            .map(|o| {
                let (lo, hi) = o.mesh.bounds();
                (hi - lo).length().max(1.0) * EPSILON_SCALE
            })
            .collect();
        Reference {
            scene,
            accel: Accel::new(scene),
            textures: scene.textures.iter().map(LinearTexture::new).collect(),
            epsilon,
        }
    }

    /// The linear colour of pixel (`x`, `y`), row 0 at the top.
    pub fn pixel(&self, x: u32, y: u32) -> Vec3 {
        let (w, h) = (self.scene.render.width, self.scene.render.height);
        let cam = &self.scene.camera;
        let dir = cam.ray_direction(x as f32 + 0.5, y as f32 + 0.5, w, h);
        // The rasterizer only draws what lies between the near and far planes,
        // measured along the view axis; the eye ray does the same.
        let axis_cos = dir.dot((cam.target - cam.eye).normalize());
        let (t_min, t_max) = (cam.near / axis_cos, cam.far / axis_cos);
        self.trace(
            cam.eye,
            dir,
            t_min,
            t_max,
            Path {
                segments: 1,
                reflections: 0,
            },
        )
    }

    /// The object the eye sees first through pixel (`x`, `y`) (row 0 at the
    /// top), between the near and far planes; None for the background.
    pub fn object_at(&self, x: u32, y: u32) -> Option<usize> {
        let (w, h) = (self.scene.render.width, self.scene.render.height);
        let cam = &self.scene.camera;
        let dir = cam.ray_direction(x as f32 + 0.5, y as f32 + 0.5, w, h);
        let axis_cos = dir.dot((cam.target - cam.eye).normalize());
        self.accel
            .intersect(cam.eye, dir, cam.near / axis_cos, cam.far / axis_cos)
            .map(|hit| hit.object)
    }

    /// How many mirror reflections in a row the eye path through pixel (`x`, `y`)
    /// makes before it meets something that is not a mirror (or nothing),
    /// counting at most `limit`. Raising `render.bounces` from N to N + 1 can
    /// only change pixels where this is more than N.
    pub fn mirror_depth(&self, x: u32, y: u32, limit: u32) -> u32 {
        let (w, h) = (self.scene.render.width, self.scene.render.height);
        let cam = &self.scene.camera;
        let mut dir = cam.ray_direction(x as f32 + 0.5, y as f32 + 0.5, w, h);
        let axis_cos = dir.dot((cam.target - cam.eye).normalize());
        let (mut origin, mut t_min, mut t_max) = (cam.eye, cam.near / axis_cos, cam.far / axis_cos);
        let mut depth = 0;
        while depth < limit {
            let Some(hit) = self.accel.intersect(origin, dir, t_min, t_max) else {
                break;
            };
            let object = &self.scene.objects[hit.object];
            if object.reflect.is_none() {
                break;
            }
            let (p, n, _) = surface(object, &hit);
            depth += 1;
            let t_min_next = self.epsilon_at(hit.object, p);
            (origin, dir, t_min, t_max) = (p, reflect(dir, n), t_min_next, f32::INFINITY);
        }
        depth
    }

    /// The whole image as 8-bit sRGB, in parallel rows; `progress` shows a bar.
    fn render(&self, progress: bool) -> RgbImage {
        let (w, h) = (self.scene.render.width, self.scene.render.height);
        let bar = if progress {
            ProgressBar::new(u64::from(h))
        } else {
            ProgressBar::hidden()
        };
        bar.set_style(
            ProgressStyle::with_template("reference {bar:40} {pos}/{len} rows {elapsed}")
                .unwrap_or_else(|_| ProgressStyle::default_bar()),
        );
        // One buffer, written row by row in place: the image is all the
        // memory a trace needs beyond the scene (3 bytes a pixel).
        let mut image = RgbImage::new(w, h);
        image
            .par_chunks_mut((w as usize * 3).max(1))
            .enumerate()
            .for_each(|(y, row)| {
                self.fill_row(y as u32, row);
                bar.inc(1);
            });
        bar.finish_and_clear();
        image
    }

    /// Row `y` of the 8-bit sRGB image into `row` (3 bytes a pixel).
    fn fill_row(&self, y: u32, row: &mut [u8]) {
        for (x, texel) in row.chunks_exact_mut(3).enumerate() {
            let c = self.pixel(x as u32, y).to_array().map(linear_to_srgb);
            texel.copy_from_slice(&c);
        }
    }

    fn trace(&self, origin: Vec3, dir: Vec3, t_min: f32, t_max: f32, path: Path) -> Vec3 {
        let Some(hit) = self.accel.intersect(origin, dir, t_min, t_max) else {
            return self.scene.render.background;
        };
        let object = &self.scene.objects[hit.object];
        let material = &self.scene.materials[object.material];
        let (p, shading_normal, uv) = surface(object, &hit);
        // At a refractor's back face (inside its medium) the surface faces
        // away from the ray; seen from there it adds no local colour (its
        // local colour is its front side's, lit as the scene format says).
        let n = if hit.front {
            shading_normal
        } else {
            -shading_normal
        };
        let view = -dir;
        let own = if hit.front {
            local(self.scene, &self.textures, material, p, n, uv, view)
        } else {
            Vec3::ZERO
        };
        let can_continue = path.segments < MAX_SEGMENTS;
        if object.reflect.is_some() {
            if !can_continue || path.reflections >= self.scene.render.bounces {
                return own;
            }
            let next = Path {
                segments: path.segments + 1,
                reflections: path.reflections + 1,
            };
            let leaving = hit.object;
            return own + material.reflectance * self.secondary(leaving, p, reflect(dir, n), next);
        }
        if object.refract.is_some() && can_continue {
            return own + self.refraction(hit.object, p, dir, n, hit.front, path);
        }
        own
    }

    /// The transmitted (and reflected) light at a refractor's surface, met
    /// on its `front` (from air into the medium) or its back (from the
    /// medium into air); `n` faces the ray.
    fn refraction(
        &self,
        object: usize,
        p: Vec3,
        dir: Vec3,
        n: Vec3,
        front: bool,
        path: Path,
    ) -> Vec3 {
        let material = &self.scene.materials[self.scene.objects[object].material];
        let (n1, n2) = if front {
            (1.0, material.ior)
        } else {
            (material.ior, 1.0)
        };
        let mirrored = reflect(dir, n);
        let cos_i = -dir.dot(n);
        let weight = if material.fresnel {
            fresnel(cos_i, n1, n2)
        } else {
            0.0
        };
        let (reflected_w, refracted_w) = if material.fresnel {
            (weight, 1.0 - weight)
        } else {
            (1.0, 1.0)
        };
        let step = Path {
            segments: path.segments + 1,
            ..path
        };
        // Under total internal reflection the transmitted light is what the
        // internally reflected ray sees.
        let refracted = match refract(dir, n, n1, n2) {
            Some(t) => self.secondary(object, p, t, step),
            None => self.secondary(object, p, mirrored, step),
        };
        let mut c = material.transmittance * refracted_w * refracted;
        let reflects = material.reflectance != Vec3::ZERO && reflected_w > 0.0;
        if reflects && path.reflections < self.scene.render.bounces {
            let next = Path {
                reflections: path.reflections + 1,
                ..step
            };
            c += material.reflectance * reflected_w * self.secondary(object, p, mirrored, next);
        }
        c
    }

    /// What a ray from `p` on object `from` along `dir` sees.
    fn secondary(&self, from: usize, p: Vec3, dir: Vec3, path: Path) -> Vec3 {
        self.trace(p, dir, self.epsilon_at(from, p), f32::INFINITY, path)
    }

    /// Where a ray leaving object `object` at `p` starts ([`EPSILON_SCALE`]).
    fn epsilon_at(&self, object: usize, p: Vec3) -> f32 {
        self.epsilon[object].max(p.abs().max_element() * EPSILON_SCALE)
    }
}

/// Hit point, interpolated unit normal and uv.
/// The hit point, its interpolated normal and uv. The point is interpolated
/// from the triangle's corners, as the rasterizer's is, rather than taken as
/// `origin + t · dir`: that lies up to a rounding off the triangle's plane,
/// so where N·L is exactly 0 (a light in the surface's plane) its sign, and
/// with it the highlight, flickered from pixel to pixel.
fn surface(object: &Object, hit: &Hit) -> (Vec3, Vec3, Vec2) {
    let m = &object.mesh;
    let i = &m.indices[3 * hit.triangle..3 * hit.triangle + 3];
    let w = 1.0 - hit.u - hit.v;
    let [a, b, c] = [i[0] as usize, i[1] as usize, i[2] as usize];
    let p = m.positions[a] * w + m.positions[b] * hit.u + m.positions[c] * hit.v;
    let n = (m.normals[a] * w + m.normals[b] * hit.u + m.normals[c] * hit.v).normalize_or_zero();
    let uv = m.uvs[a] * w + m.uvs[b] * hit.u + m.uvs[c] * hit.v;
    (p, n, uv)
}

/// Ray traces `scene` to an 8-bit sRGB image.
pub fn render(scene: &Scene, progress: bool) -> RgbImage {
    Reference::new(scene).render(progress)
}

/// [`render`], given up (`None`) as soon as `cancelled` says so: it is asked
/// before each row, so a trace stops within a row's time of being
/// cancelled. The viewer traces in the background this way.
pub fn render_unless(scene: &Scene, cancelled: &(dyn Fn() -> bool + Sync)) -> Option<RgbImage> {
    let reference = Reference::new(scene);
    let (w, h) = (scene.render.width, scene.render.height);
    let mut image = RgbImage::new(w, h);
    image
        .par_chunks_mut((w as usize * 3).max(1))
        .enumerate()
        .for_each(|(y, row)| {
            if !cancelled() {
                reference.fill_row(y as u32, row);
            }
        });
    (!cancelled()).then_some(image)
}
