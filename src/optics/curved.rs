//! Reflection in a smooth triangle mesh (`interpolated`, `explosion`) and
//! in its flat facets (`facets`): where a scene point P is seen by an eye E,
//! found per reflector triangle. The GPU's `include/curved.glsl` does the
//! same arithmetic; the accuracy tests run this copy against [`exact_point`].
//!
//! The smooth surface is the one shading sees: position and normal both
//! interpolated barycentrically across each triangle. Its reflection point
//! for (E, P) is where the normal bisects the directions to E and to P.

use glam::{Vec2, Vec3};

use super::reflect;

/// Barycentrics this far below 0 still count as inside a triangle, so that
/// a point on a shared edge is found in one of its two triangles despite
/// rounding.
pub const INSIDE_MARGIN: f32 = 1e-3;

/// A candidate counts only where the eye ray reflected at its point heads
/// for P within this cosine (about 8°): the beam estimate is good near its
/// own triangle, and meaningless far from it, where it could otherwise
/// land "inside" by chance (a floor point below a ball, projected onto a
/// triangle underneath it).
pub const ALIGNED: f32 = 0.99;

/// Refinements of the reflected-ray beam after the first projection (see
/// [`solve_triangle`]); 2 brings the error down to the triangle's own
/// curvature error (`docs/curved-reflectors.md`), more changes nothing.
pub const BEAM_REFINEMENTS: u32 = 2;

/// One reflector triangle: world-space corners and unit vertex normals.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Triangle {
    /// Corners, counter-clockwise seen from the front.
    pub p: [Vec3; 3],
    /// Unit normals at the corners.
    pub n: [Vec3; 3],
}

impl Triangle {
    /// The flat facet's unit normal (from the winding).
    pub fn facet_normal(&self) -> Vec3 {
        (self.p[1] - self.p[0])
            .cross(self.p[2] - self.p[0])
            .normalize_or_zero()
    }

    /// The interpolated point and unit normal at barycentrics `b`.
    pub fn at(&self, b: Vec3) -> (Vec3, Vec3) {
        let x = self.p[0] * b.x + self.p[1] * b.y + self.p[2] * b.z;
        let n = (self.n[0] * b.x + self.n[1] * b.y + self.n[2] * b.z).normalize_or_zero();
        (x, n)
    }
}

/// A reflection point found on one triangle.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Candidate {
    /// Its barycentrics on the triangle (may lie outside it).
    pub bary: Vec3,
    /// The reflection point.
    pub point: Vec3,
    /// The unit normal there.
    pub normal: Vec3,
    /// Where the eye sees P: P mirrored in the tangent plane at `point`.
    pub image: Vec3,
    /// |E − point| + |point − P|: the length of the light's path.
    pub path: f32,
    /// Whether the tangent plane faces the eye (a point on the far side of
    /// the reflector lets the eye ray pass unbent, which reflects nothing).
    pub faces_eye: bool,
    /// Cosine between the eye ray reflected at `point` and the direction to P.
    pub alignment: f32,
}

impl Candidate {
    /// Whether the point lies on its triangle.
    pub fn inside(&self) -> bool {
        self.bary.min_element() >= -INSIDE_MARGIN
    }

    /// Whether P lies in front of the tangent plane (only then can it be
    /// reflected there; behind it, it is clipped away).
    pub fn in_front(&self, p: Vec3) -> bool {
        (p - self.point).dot(self.normal) > 0.0
    }

    /// Within `margin` of its triangle, facing the eye, its reflected ray
    /// heading for P: a reflection point.
    pub fn reflects(&self, margin: f32) -> bool {
        self.bary.min_element() >= -margin && self.faces_eye && self.alignment > ALIGNED
    }

    /// A real reflection point on its triangle, with P in front.
    pub fn good(&self, p: Vec3) -> bool {
        self.reflects(INSIDE_MARGIN) && self.in_front(p)
    }

    fn new(t: &Triangle, bary: Vec3, eye: Vec3, p: Vec3) -> Candidate {
        let (point, normal) = t.at(bary);
        Candidate {
            bary,
            point,
            normal,
            image: mirror(p, point, normal),
            path: (eye - point).length() + (p - point).length(),
            faces_eye: (eye - point).dot(normal) > 0.0,
            alignment: reflect((point - eye).normalize_or_zero(), normal)
                .dot((p - point).normalize_or_zero()),
        }
    }
}

/// `p` mirrored in the plane through `point` with unit `normal`.
pub fn mirror(p: Vec3, point: Vec3, normal: Vec3) -> Vec3 {
    p - 2.0 * (p - point).dot(normal) * normal
}

/// The eye ray's direction after the reflector vertex `v` (unit normal `n`):
/// mirrored where the vertex faces the eye; at a vertex turned away from
/// it (past the silhouette) the ray goes on unbent, the limit of a grazing
/// reflection, so the ray field stays continuous across the silhouette.
pub fn reflected_direction(eye: Vec3, v: Vec3, n: Vec3) -> Vec3 {
    let d = (v - eye).normalize_or_zero();
    if d.dot(n) > 0.0 {
        d
    } else {
        reflect(d, n)
    }
}

/// Barycentrics of `p` (projected onto the triangle's plane) in `q`.
pub fn barycentric(q: [Vec3; 3], p: Vec3) -> Option<Vec3> {
    let (e1, e2) = (q[1] - q[0], q[2] - q[0]);
    let nn = e1.cross(e2);
    let d = nn.length_squared();
    if d < 1e-20 {
        return None;
    }
    let w = p - q[0];
    let b1 = w.cross(e2).dot(nn) / d;
    let b2 = e1.cross(w).dot(nn) / d;
    Some(Vec3::new(1.0 - b1 - b2, b1, b2))
}

/// The reflection point of P on triangle `t` as the eye at `eye` sees it.
///
/// Each corner's eye ray, reflected there, is a ray V_i + s·r_i; together
/// the three bound the beam of rays the triangle reflects. P is projected
/// onto each ray (s_i = (P − V_i)·r_i), and its barycentrics in the
/// triangle of the three projections say where in the beam it lies; then
/// [`BEAM_REFINEMENTS`] times the beam is cut again at one common distance,
/// that from the interpolated point to P. The barycentrics give position
/// and normal on the smooth surface, whose tangent plane P is mirrored in.
/// Extending the vertex *normals* instead of the reflected rays would make
/// the answer independent of the eye, which a reflection is not.
pub fn solve_triangle(t: &Triangle, eye: Vec3, p: Vec3) -> Option<Candidate> {
    let r: [Vec3; 3] = std::array::from_fn(|i| reflected_direction(eye, t.p[i], t.n[i]));
    let beam = |s: [f32; 3]| -> [Vec3; 3] { std::array::from_fn(|i| t.p[i] + r[i] * s[i]) };
    let s: [f32; 3] = std::array::from_fn(|i| (p - t.p[i]).dot(r[i]).max(0.0));
    let mut b = barycentric(beam(s), p)?;
    for _ in 0..BEAM_REFINEMENTS {
        let (x, _) = t.at(b);
        let s = (p - x).length();
        b = barycentric(beam([s; 3]), p)?;
    }
    Some(Candidate::new(t, b, eye, p))
}

/// Of several candidates, the one a vertex is drawn with: among the real
/// reflection points ([`Candidate::good`]), the shortest light
/// path (on a convex reflector there is one; on a concave or saddle-shaped
/// one a point can have several images, and one vertex can be drawn at
/// only one of them); failing that, the one least outside its triangle
/// (extrapolating, so that triangles near the silhouette stay whole until
/// the stencil cuts them).
pub fn choose(p: Vec3, candidates: impl IntoIterator<Item = Candidate>) -> Option<Candidate> {
    let mut best_inside: Option<Candidate> = None;
    let mut best_outside: Option<Candidate> = None;
    for c in candidates {
        if c.good(p) {
            if best_inside.is_none_or(|b| c.path < b.path) {
                best_inside = Some(c);
            }
        } else if best_outside.is_none_or(|b| c.bary.min_element() > b.bary.min_element()) {
            best_outside = Some(c);
        }
    }
    best_inside.or(best_outside)
}

/// `interpolated`: every triangle tried (brute force), then [`choose`].
pub fn interpolated_image(triangles: &[Triangle], eye: Vec3, p: Vec3) -> Option<Candidate> {
    choose(
        p,
        triangles.iter().filter_map(|t| solve_triangle(t, eye, p)),
    )
}

/// `facets`: where triangle `t`, as a flat mirror, shows P: `None` unless P
/// is in front of the facet and its image lies inside the pyramid from the
/// eye through the triangle (the GPU clips exactly there).
pub fn facet_image(t: &Triangle, eye: Vec3, p: Vec3) -> Option<Vec3> {
    let n = t.facet_normal();
    if (p - t.p[0]).dot(n) <= 0.0 || (eye - t.p[0]).dot(n) <= 0.0 {
        return None;
    }
    let image = mirror(p, t.p[0], n);
    let inside = (0..3).all(|i| {
        let (a, b, c) = (t.p[i], t.p[(i + 1) % 3], t.p[(i + 2) % 3]);
        let m = (a - eye).cross(b - eye);
        let m = if m.dot(c - eye) < 0.0 { -m } else { m };
        m.dot(image - eye) >= 0.0
    });
    inside.then_some(image)
}

/// The exact reflection point of P on the smooth interpolated surface of
/// `triangles`: Newton's method on each triangle (from the beam estimate)
/// for the barycentrics where the normal bisects the directions to E and P,
/// kept where it converges inside the triangle; among several, the
/// shortest path (as [`choose`]). The ground truth the techniques'
/// virtual vertices are measured against.
pub fn exact_point(triangles: &[Triangle], eye: Vec3, p: Vec3) -> Option<Candidate> {
    let solutions = triangles.iter().filter_map(|t| {
        let start = solve_triangle(t, eye, p)?;
        // Far from the triangle the estimate is meaningless; skip early.
        if start.bary.min_element() < -1.0 {
            return None;
        }
        let b = newton(t, eye, p, Vec2::new(start.bary.y, start.bary.z))?;
        let c = Candidate::new(t, Vec3::new(1.0 - b.x - b.y, b.x, b.y), eye, p);
        (c.bary.min_element() >= -1e-5 && c.faces_eye && c.in_front(p)).then_some(c)
    });
    solutions.min_by(|a, b| a.path.total_cmp(&b.path))
}

/// Newton iterations for the two free barycentrics (b1, b2) of `t`.
fn newton(t: &Triangle, eye: Vec3, p: Vec3, mut b: Vec2) -> Option<Vec2> {
    let e1 = (t.p[1] - t.p[0]).normalize_or_zero();
    let e2 = t.facet_normal().cross(e1);
    // The part of the bisector across the normal, in the facet's plane basis.
    let residual = |b: Vec2| -> Vec2 {
        let (x, n) = t.at(Vec3::new(1.0 - b.x - b.y, b.x, b.y));
        let h = ((eye - x).normalize_or_zero() + (p - x).normalize_or_zero()).normalize_or_zero();
        let off = h - h.dot(n) * n;
        Vec2::new(off.dot(e1), off.dot(e2))
    };
    for _ in 0..30 {
        let f = residual(b);
        if f.length() < 1e-7 {
            return Some(b);
        }
        let h = 1e-4;
        let j1 = (residual(b + Vec2::X * h) - f) / h;
        let j2 = (residual(b + Vec2::Y * h) - f) / h;
        let det = j1.x * j2.y - j2.x * j1.y;
        if det.abs() < 1e-12 {
            return None;
        }
        let step = Vec2::new(f.x * j2.y - j2.x * f.y, j1.x * f.y - f.x * j1.y) / det;
        b -= step;
        if !b.is_finite() || b.length() > 10.0 {
            return None;
        }
    }
    (residual(b).length() < 1e-5).then_some(b)
}

#[cfg(test)]
pub(crate) mod tests {
    use super::*;

    /// A sphere of smooth triangles around the origin.
    pub(crate) fn sphere(segments: usize, radius: f32) -> Vec<Triangle> {
        let rings = segments / 2;
        let at = |i: usize, j: usize| {
            let theta = std::f32::consts::PI * j as f32 / rings as f32;
            let phi = std::f32::consts::TAU * i as f32 / segments as f32;
            Vec3::new(
                theta.sin() * phi.cos(),
                theta.cos(),
                -theta.sin() * phi.sin(),
            )
        };
        let mut out = Vec::new();
        for j in 0..rings {
            for i in 0..segments {
                let (a, b, c, d) = (at(i, j), at(i, j + 1), at(i + 1, j + 1), at(i + 1, j));
                for mut tri in [[a, b, c], [a, c, d]] {
                    let n = (tri[1] - tri[0]).cross(tri[2] - tri[0]);
                    // Counter-clockwise seen from outside.
                    if n.dot(tri[0] + tri[1] + tri[2]) < 0.0 {
                        tri.swap(1, 2);
                    }
                    if n.length() > 1e-9 {
                        out.push(Triangle {
                            p: tri.map(|v| v * radius),
                            n: tri,
                        });
                    }
                }
            }
        }
        out
    }

    #[test]
    fn barycentrics_reproduce_the_point() {
        let q = [Vec3::ZERO, Vec3::X, Vec3::Y];
        let b = barycentric(q, Vec3::new(0.25, 0.5, 3.0)).unwrap();
        assert!((b - Vec3::new(0.25, 0.25, 0.5)).length() < 1e-6, "{b}");
        assert!(barycentric([Vec3::ZERO, Vec3::X, Vec3::X * 2.0], Vec3::Y).is_none());
    }

    #[test]
    fn a_flat_triangle_reflects_like_a_plane_mirror() {
        // Normals all equal to the facet's: the smooth surface is the plane.
        let t = Triangle {
            p: [
                Vec3::new(-2.0, 0.0, 2.0),
                Vec3::new(2.0, 0.0, 2.0),
                Vec3::new(0.0, 0.0, -2.0),
            ],
            n: [Vec3::Y; 3],
        };
        assert_eq!(t.facet_normal(), Vec3::Y);
        let (eye, p) = (Vec3::new(0.3, 1.0, 1.0), Vec3::new(-0.2, 0.5, -0.5));
        let c = solve_triangle(&t, eye, p).unwrap();
        assert!(
            (c.image - Vec3::new(-0.2, -0.5, -0.5)).length() < 1e-5,
            "{:?}",
            c.image
        );
        // The reflection point lies on the plane (the beam estimate places
        // it only roughly on so large a triangle; the image does not depend on it).
        assert!(c.point.y.abs() < 1e-5 && c.inside() && c.in_front(p));
        assert_eq!(facet_image(&t, eye, p), Some(c.image));
        // Seen from below the facet, nothing.
        assert_eq!(facet_image(&t, Vec3::new(0.0, -1.0, 0.0), p), None);
    }

    #[test]
    fn on_a_sphere_the_exact_point_bisects_and_the_beam_is_close() {
        let tris = sphere(48, 0.5);
        let eye = Vec3::new(0.0, 0.3, 3.0);
        for p in [
            Vec3::new(1.0, 0.2, 0.5),
            Vec3::new(-0.8, -0.4, 1.5),
            Vec3::new(0.3, 1.2, 0.6),
        ] {
            let exact = exact_point(&tris, eye, p)
                .expect("a convex mirror shows every point in front of it");
            let h = ((eye - exact.point).normalize() + (p - exact.point).normalize()).normalize();
            assert!(h.cross(exact.normal).length() < 1e-4, "{p}: not a bisector");
            let found = interpolated_image(&tris, eye, p).unwrap();
            assert!(found.inside() && found.faces_eye, "{p}: {found:?}");
            let err = (found.image - exact.image).length();
            assert!(err < 2e-3, "{p}: beam image {err} from the exact one");
        }
    }

    #[test]
    fn the_reflected_ray_is_continuous_at_the_silhouette() {
        let n = Vec3::Y;
        let eye = Vec3::new(-5.0, 0.0, 0.0);
        let grazing = reflected_direction(eye, Vec3::ZERO, n);
        assert!((grazing - Vec3::X).length() < 1e-6);
        let below = reflected_direction(Vec3::new(-5.0, -0.01, 0.0), Vec3::ZERO, n);
        assert!((below - Vec3::X).length() < 0.01);
    }
}
