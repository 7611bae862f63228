//! Ray queries over every triangle of a scene, accelerated by obvhs's
//! compressed wide BVH.

use std::time::Duration;

use glam::{Vec3, Vec3A};
use obvhs::cwbvh::builder::build_cwbvh_from_tris;
use obvhs::cwbvh::CwBvh;
use obvhs::ray::{Ray, RayHit};
use obvhs::triangle::Triangle;
use obvhs::BvhBuildParams;

use crate::optics::ray_triangle;
use crate::scene::Scene;

/// What a ray hit.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Hit {
    /// Distance along the ray.
    pub t: f32,
    /// Index into `Scene::objects`.
    pub object: usize,
    /// Triangle index within the object's mesh.
    pub triangle: usize,
    /// Barycentric weight of the triangle's second corner.
    pub u: f32,
    /// Barycentric weight of the third corner.
    pub v: f32,
    /// Whether the front (counter-clockwise) face was hit.
    pub front: bool,
}

/// A BVH over the scene's world-space triangles.
pub struct Accel {
    bvh: CwBvh,
    triangles: Vec<[Vec3; 3]>,
    /// (object, triangle-in-object) per BVH primitive.
    owners: Vec<(usize, usize)>,
    /// Per object: whether its back faces can be hit. Triangles are
    /// one-sided, except a refractor's: they are interfaces, met from
    /// either side.
    two_sided: Vec<bool>,
}

impl Accel {
    /// Builds the BVH for `scene`.
    pub fn new(scene: &Scene) -> Accel {
        let mut triangles = Vec::new();
        let mut owners = Vec::new();
        for (o, object) in scene.objects.iter().enumerate() {
            for t in 0..object.mesh.triangle_count() {
                triangles.push(object.mesh.triangle(t));
                owners.push((o, t));
            }
        }
        let tris: Vec<Triangle> = triangles
            .iter()
            .map(|&[a, b, c]| Triangle {
                v0: a.into(),
                v1: b.into(),
                v2: c.into(),
            })
            .collect();
        let bvh = build_cwbvh_from_tris(
            &tris,
            BvhBuildParams::medium_build(),
            &mut Duration::default(),
        );
        Accel {
            bvh,
            triangles,
            owners,
            two_sided: scene.objects.iter().map(|o| o.refract.is_some()).collect(),
        }
    }

    /// The nearest hit along `origin + t·dir` with `t` in (t_min, t_max).
    pub fn intersect(&self, origin: Vec3, dir: Vec3, t_min: f32, t_max: f32) -> Option<Hit> {
        if self.triangles.is_empty() {
            return None;
        }
        let ray = Ray::new(Vec3A::from(origin), Vec3A::from(dir), t_min, t_max);
        let mut hit = RayHit::none();
        let mut best: Option<Hit> = None;
        self.bvh.ray_traverse(ray, &mut hit, |r, id| {
            let prim = self.bvh.primitive_indices[id] as usize;
            let (object, triangle) = self.owners[prim];
            let Some(h) = ray_triangle(origin, dir, self.triangles[prim], t_min, r.tmax) else {
                return f32::INFINITY;
            };
            if !h.front && !self.two_sided[object] {
                return f32::INFINITY; // one-sided: back faces are invisible
            }
            best = Some(Hit {
                t: h.t,
                object,
                triangle,
                u: h.u,
                v: h.v,
                front: h.front,
            });
            h.t
        });
        best
    }
}
