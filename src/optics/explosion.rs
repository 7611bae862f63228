//! Explosion maps (Ofek & Rappoport, SIGGRAPH 98): which reflector triangle
//! reflects the eye's rays towards a direction. Every reflector vertex's eye
//! ray is reflected and meets a sphere around the reflector; the unit
//! vector (x, y, z) from the sphere's centre to that hit, in the map's
//! frame, goes to
//!
//! s = r/2 (1 + x/√(2(z+1))),  t = r/2 (1 + y/√(2(z+1)))
//!
//! with r the map's side (the inscribed circle, of radius r/2, holds the
//! whole sphere of directions). The frame's z axis points from the centre to
//! the eye: the one singular direction, z = −1, is straight away from the
//! eye, where only rays grazing the reflector's silhouette go; it maps to
//! the whole rim of the circle. A triangle whose corners straddle it would
//! wrap around the map, so it is left out. This file is the CPU copy of the
//! GPU's `include/curved.glsl` and `shaders/curved/map.*`, for the tests.

use glam::{Vec2, Vec3};

use super::curved::{choose, reflected_direction, solve_triangle, Candidate, Triangle};

/// How far outside its triangle an `explosion` candidate may lie and still
/// be drawn: the map's texel can hold a neighbour of the right triangle
/// (the map samples texel centres), and extrapolating a quarter of a
/// triangle into the neighbour is accurate on a smooth surface.
pub const EXPLOSION_MARGIN: f32 = 0.25;

/// The map's frame: an orthonormal basis with z towards the eye.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct MapFrame {
    /// The sphere's centre.
    pub centre: Vec3,
    /// Unit axes; `z` points at the eye.
    pub axes: [Vec3; 3],
}

impl MapFrame {
    /// The frame of a reflector centred on `centre` seen from `eye` (the
    /// x axis is horizontal unless the eye looks straight down or up).
    pub fn new(centre: Vec3, eye: Vec3) -> MapFrame {
        let z = (eye - centre).normalize_or(Vec3::Z);
        let hint = if z.y.abs() < 0.99 { Vec3::Y } else { Vec3::X };
        let x = hint.cross(z).normalize();
        let y = z.cross(x);
        MapFrame {
            centre,
            axes: [x, y, z],
        }
    }

    /// A world direction in the frame.
    pub fn local(&self, d: Vec3) -> Vec3 {
        Vec3::new(
            d.dot(self.axes[0]),
            d.dot(self.axes[1]),
            d.dot(self.axes[2]),
        )
    }
}

/// The mapping of a unit vector (in the frame) to map coordinates in
/// [0, 1]² (multiply by r for texels). The pole z = −1 goes to the rim.
pub fn map_coords(u: Vec3) -> Vec2 {
    let k = (2.0 * (u.z + 1.0)).max(1e-12).sqrt();
    Vec2::new(0.5 * (1.0 + u.x / k), 0.5 * (1.0 + u.y / k))
}

/// The inverse of [`map_coords`] inside the inscribed circle.
pub fn map_direction(st: Vec2) -> Vec3 {
    let (a, b) = (2.0 * st.x - 1.0, 2.0 * st.y - 1.0);
    let m2 = a * a + b * b;
    let k = 2.0 * (1.0 - m2).max(0.0).sqrt();
    Vec3::new(a * k, b * k, 1.0 - 2.0 * m2)
}

/// Where a ray from `origin` inside the sphere (`centre`, `radius`) along
/// unit `dir` leaves it.
pub fn sphere_exit(origin: Vec3, dir: Vec3, centre: Vec3, radius: f32) -> Vec3 {
    let o = origin - centre;
    let b = o.dot(dir);
    let c = o.length_squared() - radius * radius;
    let t = -b + (b * b - c).max(0.0).sqrt();
    origin + dir * t
}

/// A triangle's corners in map coordinates, or `None` when it is left out
/// of the map: turned away from the eye at every corner (invisible), or
/// straddling the pole (corners more than half the map apart).
pub fn triangle_in_map(
    t: &Triangle,
    eye: Vec3,
    frame: &MapFrame,
    radius: f32,
) -> Option<[Vec2; 3]> {
    if (0..3).all(|i| (t.p[i] - eye).dot(t.n[i]) >= 0.0) {
        return None;
    }
    let st: [Vec2; 3] = std::array::from_fn(|i| {
        let r = reflected_direction(eye, t.p[i], t.n[i]);
        let hit = sphere_exit(t.p[i], r, frame.centre, radius);
        map_coords(frame.local((hit - frame.centre).normalize_or_zero()))
    });
    let wraps = (0..3).any(|i| (st[i] - st[(i + 1) % 3]).length() > 0.5);
    (!wraps).then_some(st)
}

/// One explosion map on the CPU: `size`² texels of triangle index + 1
/// (0: no triangle), the nearest reflection point to the eye winning where
/// triangles overlap (a concave reflector folds its beam over itself).
#[derive(Debug, Clone)]
pub struct ExplosionMap {
    /// Side in texels.
    pub size: u32,
    /// Row-major, row 0 at t = 0.
    pub texels: Vec<u32>,
    /// The sphere's radius.
    pub radius: f32,
}

impl ExplosionMap {
    /// Rasterises `triangles` for `eye` into a map of `size`² for the
    /// sphere of `radius` around `frame.centre` (texel centres sampled).
    pub fn build(
        triangles: &[Triangle],
        eye: Vec3,
        frame: &MapFrame,
        radius: f32,
        size: u32,
    ) -> ExplosionMap {
        let n = size as usize;
        let mut texels = vec![0u32; n * n];
        let mut depth = vec![f32::INFINITY; n * n];
        for (id, t) in triangles.iter().enumerate() {
            let Some(st) = triangle_in_map(t, eye, frame, radius) else {
                continue;
            };
            let px = st.map(|c| c * size as f32);
            let d = t.p.map(|p| (p - eye).length());
            let area = edge(px[0], px[1], px[2]);
            if area.abs() < 1e-12 {
                continue;
            }
            let lo = px[0].min(px[1]).min(px[2]).floor().max(Vec2::ZERO);
            let hi = px[0]
                .max(px[1])
                .max(px[2])
                .ceil()
                .min(Vec2::splat(size as f32));
            for y in lo.y as usize..hi.y as usize {
                for x in lo.x as usize..hi.x as usize {
                    let c = Vec2::new(x as f32 + 0.5, y as f32 + 0.5);
                    let w = [
                        edge(px[1], px[2], c),
                        edge(px[2], px[0], c),
                        edge(px[0], px[1], c),
                    ]
                    .map(|e| e / area);
                    if w.iter().any(|&v| v < 0.0) {
                        continue;
                    }
                    let z = w[0] * d[0] + w[1] * d[1] + w[2] * d[2];
                    let i = y * n + x;
                    if z < depth[i] {
                        depth[i] = z;
                        texels[i] = id as u32 + 1;
                    }
                }
            }
        }
        ExplosionMap {
            size,
            texels,
            radius,
        }
    }

    /// The triangle (index) the map holds in direction `u` (unit, in the frame).
    pub fn lookup(&self, u: Vec3) -> Option<usize> {
        let st = map_coords(u) * self.size as f32;
        let x = (st.x.floor() as i64).clamp(0, self.size as i64 - 1) as usize;
        let y = (st.y.floor() as i64).clamp(0, self.size as i64 - 1) as usize;
        let id = self.texels[y * self.size as usize + x];
        (id > 0).then(|| id as usize - 1)
    }
}

/// Lookups per map (the GPU's `MAP_LOOKUPS`).
pub const MAP_LOOKUPS: u32 = 3;

/// Looks `map` up for P: first in P's direction from the centre, then
/// where the ray from the reflection point found towards P meets the map's
/// sphere — the direction the map is indexed by — [`MAP_LOOKUPS`] times in
/// all. The first lookup alone is off by the parallax between P and the
/// sphere; the second mostly lands on the right triangle. A lookup that
/// finds the triangle of the one before ends the search: the rest would
/// repeat it (the GPU copy skips those solves).
pub fn map_lookup(
    triangles: &[Triangle],
    eye: Vec3,
    frame: &MapFrame,
    map: &ExplosionMap,
    p: Vec3,
) -> Option<Candidate> {
    let mut u = (p - frame.centre).normalize_or_zero();
    let mut found = None;
    let mut last = None;
    for _ in 0..MAP_LOOKUPS {
        let t = map.lookup(frame.local(u));
        // The same triangle again would give the same candidate and the
        // same next lookup: the lookups left would all repeat this one.
        if t.is_none() || t == last {
            break;
        }
        last = t;
        let Some(c) = t.and_then(|t| solve_triangle(&triangles[t], eye, p)) else {
            break;
        };
        found = Some(c);
        let hit = sphere_exit(
            c.point,
            (p - c.point).normalize_or_zero(),
            frame.centre,
            map.radius,
        );
        u = (hit - frame.centre).normalize_or_zero();
    }
    found
}

fn edge(a: Vec2, b: Vec2, c: Vec2) -> f32 {
    (b - a).perp_dot(c - a)
}

/// `explosion`: where P is seen, from the near map (a sphere tight around
/// the reflector) and the far map (around the whole scene). Each map's
/// triangle is solved as `interpolated` solves one; where only one of the
/// two lies on its triangle it is taken, otherwise the two images are
/// blended by P's distance from the centre between the two radii.
pub fn explosion_image(
    triangles: &[Triangle],
    eye: Vec3,
    frame: &MapFrame,
    maps: [&ExplosionMap; 2],
    p: Vec3,
) -> Option<Candidate> {
    let found = maps.map(|m| map_lookup(triangles, eye, frame, m, p));
    match found {
        [Some(a), Some(b)] => {
            if a.good(p) != b.good(p) {
                return choose(p, [a, b]);
            }
            let rho = (p - frame.centre).length();
            let (r0, r1) = (maps[0].radius, maps[1].radius);
            let w = ((rho - r0) / (r1 - r0).max(1e-6)).clamp(0.0, 1.0);
            Some(Candidate {
                image: a.image.lerp(b.image, w),
                point: a.point.lerp(b.point, w),
                normal: a.normal.lerp(b.normal, w).normalize_or_zero(),
                ..a
            })
        }
        [a, b] => a.or(b),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_mapping_follows_the_formula() {
        // Towards the eye: the centre of the map.
        assert_eq!(map_coords(Vec3::Z), Vec2::splat(0.5));
        // Sideways (z = 0): k = √2, s = (1 + 1/√2)/2.
        let s = map_coords(Vec3::X);
        assert!((s.x - 0.5 * (1.0 + 1.0 / 2f32.sqrt())).abs() < 1e-6 && s.y == 0.5);
        let t = map_coords(-Vec3::Y);
        assert!((t.y - 0.5 * (1.0 - 1.0 / 2f32.sqrt())).abs() < 1e-6 && t.x == 0.5);
    }

    #[test]
    fn directions_round_trip() {
        for i in 0..200 {
            let a = i as f32 * 0.7;
            let z = -0.999 + 1.998 * (i as f32 / 199.0);
            let r = (1.0 - z * z).sqrt();
            let u = Vec3::new(r * a.cos(), r * a.sin(), z);
            let back = map_direction(map_coords(u));
            assert!((back - u).length() < 1e-3, "{u} -> {back}");
            // Every direction lands inside the inscribed circle.
            assert!((map_coords(u) - Vec2::splat(0.5)).length() <= 0.5 + 1e-6);
        }
    }

    #[test]
    fn the_pole_is_the_rim() {
        // Near z = −1 every direction goes to the circle of radius 1/2.
        for a in [0.0f32, 1.0, 2.0, 4.0] {
            let z: f32 = -0.99999;
            let r = (1.0 - z * z).sqrt();
            let st = map_coords(Vec3::new(r * a.cos(), r * a.sin(), z));
            assert!(
                ((st - Vec2::splat(0.5)).length() - 0.5).abs() < 1e-2,
                "{st}"
            );
        }
        // Exactly at the pole: finite (clamped), on the rim's centre line.
        assert!(map_coords(-Vec3::Z).is_finite());
    }

    #[test]
    fn the_frame_looks_at_the_eye() {
        let f = MapFrame::new(Vec3::ONE, Vec3::new(1.0, 1.0, 5.0));
        assert!((f.axes[2] - Vec3::Z).length() < 1e-6);
        assert!((f.local(Vec3::Z) - Vec3::Z).length() < 1e-6);
        let straight_down = MapFrame::new(Vec3::ZERO, Vec3::new(0.0, 4.0, 0.0));
        assert!(straight_down.axes.iter().all(|a| a.is_finite()));
    }

    #[test]
    fn a_sphere_exit_lies_on_the_sphere() {
        let hit = sphere_exit(Vec3::new(0.1, 0.2, 0.0), Vec3::X, Vec3::ZERO, 2.0);
        assert!((hit.length() - 2.0).abs() < 1e-5 && hit.x > 0.0);
    }
}
