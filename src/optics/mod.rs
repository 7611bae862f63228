//! Pure optics, on the CPU, unit-tested against the formulas they implement.
//! Shared by the reference ray tracer and the techniques.

mod cube;
pub mod curved;
#[cfg(test)]
mod curved_accuracy;
pub mod explosion;
mod refraction;

pub use cube::{cube_face_clip, cube_lookup, CUBE_FACES};

pub use refraction::{
    exact_virtual_point, refract_exact, refract_simplified, simplified_error_deg, snell_crossing,
    virtual_eye_map,
};

use glam::{Mat4, Vec3, Vec4};

/// The reflection about the plane through `p` with unit normal `v`:
/// R = I − 2vvᵀ in the upper 3×3 and 2(p·v)v in the translation column. The
/// whole scene drawn through R is the virtual scene a planar mirror shows.
pub fn reflection_matrix(p: Vec3, v: Vec3) -> Mat4 {
    let d = 2.0 * p.dot(v);
    Mat4::from_cols(
        Vec4::new(
            1.0 - 2.0 * v.x * v.x,
            -2.0 * v.x * v.y,
            -2.0 * v.x * v.z,
            0.0,
        ),
        Vec4::new(
            -2.0 * v.y * v.x,
            1.0 - 2.0 * v.y * v.y,
            -2.0 * v.y * v.z,
            0.0,
        ),
        Vec4::new(
            -2.0 * v.z * v.x,
            -2.0 * v.z * v.y,
            1.0 - 2.0 * v.z * v.z,
            0.0,
        ),
        Vec4::new(d * v.x, d * v.y, d * v.z, 1.0),
    )
}

/// The plane through `p` with unit normal `v` as (a, b, c, d): a point x is on
/// the side `v` points to when a·x + b·y + c·z + d > 0.
pub fn plane_equation(p: Vec3, v: Vec3) -> Vec4 {
    v.extend(-p.dot(v))
}

/// Mirror reflection of direction `d` about unit normal `n`: d − 2(d·n)n.
pub fn reflect(d: Vec3, n: Vec3) -> Vec3 {
    d - 2.0 * d.dot(n) * n
}

/// Refraction of unit direction `d` through a surface with unit normal `n`
/// facing against `d` (d·n < 0), from index `n1` into index `n2` (Snell's law:
/// n1 sin θ1 = n2 sin θ2). `None` means total internal reflection.
pub fn refract(d: Vec3, n: Vec3, n1: f32, n2: f32) -> Option<Vec3> {
    let eta = n1 / n2;
    let cos_i = -d.dot(n);
    let sin2_t = eta * eta * (1.0 - cos_i * cos_i);
    if sin2_t > 1.0 {
        return None;
    }
    let cos_t = (1.0 - sin2_t).sqrt();
    Some((eta * d + (eta * cos_i - cos_t) * n).normalize())
}

/// Exact unpolarised Fresnel reflectance of a dielectric interface for light
/// arriving at `cos_i` (cosine to the normal, 0..=1) from index `n1` into `n2`:
/// the mean of the s- and p-polarised reflectances; 1 under total internal reflection.
pub fn fresnel(cos_i: f32, n1: f32, n2: f32) -> f32 {
    let cos_i = cos_i.clamp(0.0, 1.0);
    let sin2_t = (n1 / n2).powi(2) * (1.0 - cos_i * cos_i);
    if sin2_t >= 1.0 {
        return 1.0;
    }
    let cos_t = (1.0 - sin2_t).sqrt();
    let rs = (n1 * cos_i - n2 * cos_t) / (n1 * cos_i + n2 * cos_t);
    let rp = (n1 * cos_t - n2 * cos_i) / (n1 * cos_t + n2 * cos_i);
    0.5 * (rs * rs + rp * rp)
}

/// Where a ray meets a triangle: distance and barycentrics of `b` and `c`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TriangleHit {
    /// Distance along the (unit) ray direction.
    pub t: f32,
    /// Weight of the second corner.
    pub u: f32,
    /// Weight of the third corner.
    pub v: f32,
    /// True when the ray meets the front face (counter-clockwise side).
    pub front: bool,
}

/// Möller–Trumbore ray/triangle intersection, both faces, for `t` in (t_min, t_max).
pub fn ray_triangle(
    origin: Vec3,
    dir: Vec3,
    [a, b, c]: [Vec3; 3],
    t_min: f32,
    t_max: f32,
) -> Option<TriangleHit> {
    let e1 = b - a;
    let e2 = c - a;
    let p = dir.cross(e2);
    let det = e1.dot(p);
    if det.abs() < 1e-12 {
        return None;
    }
    let inv = 1.0 / det;
    let s = origin - a;
    // A ray through a shared edge must not slip between its two triangles
    // (rounding can put it just outside both): the barycentric bounds get a
    // margin of a few ulps, and the nearer hit wins where both accept it.
    const EDGE: f32 = 1e-6;
    let u = s.dot(p) * inv;
    if !(-EDGE..=1.0 + EDGE).contains(&u) {
        return None;
    }
    let q = s.cross(e1);
    let v = dir.dot(q) * inv;
    if v < -EDGE || u + v > 1.0 + EDGE {
        return None;
    }
    let t = e2.dot(q) * inv;
    // det > 0: the ray sees the corners counter-clockwise, i.e. the front face.
    (t > t_min && t < t_max).then_some(TriangleHit {
        t,
        u,
        v,
        front: det > 0.0,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    fn close(a: f32, b: f32) -> bool {
        (a - b).abs() < 1e-5
    }

    #[test]
    fn reflection_matrix_is_an_involution_with_determinant_minus_one() {
        let (p, v) = (
            Vec3::new(0.3, -1.0, 2.0),
            Vec3::new(1.0, 2.0, -0.5).normalize(),
        );
        let r = reflection_matrix(p, v);
        assert!((r * r).abs_diff_eq(Mat4::IDENTITY, 1e-5), "R·R = I");
        assert!((r.determinant() + 1.0).abs() < 1e-5, "det R = −1");
        // Points on the plane stay put; the normal direction is negated.
        let on_plane = p + v.any_orthonormal_vector() * 1.7;
        assert!((r.transform_point3(on_plane) - on_plane).length() < 1e-5);
        assert!((r.transform_vector3(v) + v).length() < 1e-6);
        // By hand: a point at height h above the plane lands at −h below it.
        let q = p + v * 0.8 + v.any_orthonormal_vector() * 0.3;
        let expected = q - v * 1.6;
        assert!((r.transform_point3(q) - expected).length() < 1e-5);
        // The floor y = 0: (x, y, z) -> (x, −y, z); the wall z = −4 facing +Z: z -> −8 − z.
        let floor = reflection_matrix(Vec3::ZERO, Vec3::Y);
        assert!(
            (floor.transform_point3(Vec3::new(1.0, 2.0, 3.0)) - Vec3::new(1.0, -2.0, 3.0)).length()
                < 1e-6
        );
        let wall = reflection_matrix(Vec3::new(0.0, 0.0, -4.0), Vec3::Z);
        assert!(
            (wall.transform_point3(Vec3::new(1.0, 2.0, 3.0)) - Vec3::new(1.0, 2.0, -11.0)).length()
                < 1e-5
        );
    }

    #[test]
    fn plane_equation_is_positive_in_front() {
        let e = plane_equation(Vec3::new(0.0, 1.0, 0.0), Vec3::Y);
        assert!(e.dot(Vec3::new(5.0, 2.0, 1.0).extend(1.0)) > 0.0);
        assert!(e.dot(Vec3::new(5.0, 0.5, 1.0).extend(1.0)) < 0.0);
    }

    #[test]
    fn reflection_keeps_the_angle_and_flips_the_normal_part() {
        let d = Vec3::new(1.0, -1.0, 0.0).normalize();
        let r = reflect(d, Vec3::Y);
        assert!((r - Vec3::new(1.0, 1.0, 0.0).normalize()).length() < 1e-6);
        assert!(close(reflect(Vec3::NEG_Y, Vec3::Y).y, 1.0));
    }

    #[test]
    fn refraction_obeys_snells_law_at_several_angles() {
        for (n1, n2) in [(1.0, 1.5), (1.5, 1.0), (1.0, 1.33), (1.33, 2.4)] {
            for deg in [0.0f32, 10.0, 30.0, 45.0, 60.0, 80.0] {
                let theta = deg.to_radians();
                let d = Vec3::new(theta.sin(), -theta.cos(), 0.0);
                match refract(d, Vec3::Y, n1, n2) {
                    Some(t) => {
                        let sin_t = t.x; // the normal is +Y, so sin θ2 is the x part
                        assert!(close(n1 * theta.sin(), n2 * sin_t), "{n1}->{n2} at {deg}°");
                        assert!(t.y < 0.0 && close(t.length(), 1.0));
                    }
                    None => assert!(n1 * theta.sin() > n2, "TIR only past the critical angle"),
                }
            }
        }
    }

    #[test]
    fn total_internal_reflection_starts_at_the_critical_angle() {
        let (n1, n2) = (1.5f32, 1.0f32);
        let critical = (n2 / n1).asin();
        let at = |theta: f32| Vec3::new(theta.sin(), -theta.cos(), 0.0);
        assert!(refract(at(critical - 1e-3), Vec3::Y, n1, n2).is_some());
        assert!(refract(at(critical + 1e-3), Vec3::Y, n1, n2).is_none());
        assert!(close(fresnel((critical + 1e-3).cos(), n1, n2), 1.0));
    }

    #[test]
    fn fresnel_at_normal_and_grazing_incidence() {
        for n in [1.33f32, 1.5, 2.4] {
            let r0 = ((n - 1.0) / (n + 1.0)).powi(2);
            assert!(
                close(fresnel(1.0, 1.0, n), r0),
                "normal incidence for ior {n}"
            );
            assert!(
                close(fresnel(1.0, n, 1.0), r0),
                "normal incidence is symmetric"
            );
            assert!(
                fresnel(0.0, 1.0, n) > 0.9999,
                "grazing incidence reflects everything"
            );
        }
        // Between the two, reflectance rises monotonically past Brewster's angle.
        assert!(fresnel(0.5, 1.0, 1.5) < fresnel(0.2, 1.0, 1.5));
    }

    #[test]
    fn a_ray_through_a_shared_edge_hits_one_of_its_triangles() {
        // Two triangles sharing the edge from (0, -1) to (0, 1) (x = 0 up to
        // rounding, as on a sphere's meridian): rays along that edge, which
        // rounding can put just outside both, must hit one.
        let x = (3.0 * std::f32::consts::FRAC_PI_2).cos() * 0.5; // ≈ -2e-8
        let (top, bottom) = (Vec3::new(x, 1.0, 0.0), Vec3::new(x, -1.0, 0.0));
        let left = [Vec3::new(-1.0, 0.0, 0.0), bottom, top];
        let right = [bottom, Vec3::new(1.0, 0.0, 0.0), top];
        for k in 0..200 {
            let y = -0.99 + 0.01 * k as f32;
            let origin = Vec3::new(0.0, y * 0.5, 3.0);
            let dir = (Vec3::new(0.0, y, 0.0) - origin).normalize();
            let hit = [left, right]
                .iter()
                .any(|&t| ray_triangle(origin, dir, t, 0.0, f32::INFINITY).is_some());
            assert!(hit, "the ray towards (0, {y}) slipped through the edge");
        }
    }

    #[test]
    fn ray_triangle_hits_inside_misses_outside_and_knows_its_side() {
        let tri = [Vec3::ZERO, Vec3::X, Vec3::Y]; // counter-clockwise seen from +Z
        let hit =
            ray_triangle(Vec3::new(0.25, 0.25, 2.0), Vec3::NEG_Z, tri, 0.0, f32::MAX).unwrap();
        assert!(close(hit.t, 2.0) && close(hit.u, 0.25) && close(hit.v, 0.25) && hit.front);
        let back = ray_triangle(Vec3::new(0.25, 0.25, -2.0), Vec3::Z, tri, 0.0, f32::MAX).unwrap();
        assert!(!back.front);
        assert!(
            ray_triangle(Vec3::new(0.75, 0.75, 2.0), Vec3::NEG_Z, tri, 0.0, f32::MAX).is_none()
        );
        assert!(
            ray_triangle(Vec3::new(0.25, 0.25, 2.0), Vec3::NEG_Z, tri, 0.0, 1.0).is_none(),
            "beyond t_max"
        );
        assert!(
            ray_triangle(Vec3::new(0.25, 0.25, 2.0), Vec3::X, tri, 0.0, f32::MAX).is_none(),
            "parallel"
        );
    }
}
