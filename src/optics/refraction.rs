//! Refraction at a plane: the two refraction vectors of the classic course,
//! the exact point where a path from an eye to a point behind a plane
//! crosses it (what `exact` planar refraction computes per vertex), and the
//! `virtual-eye` construction (one affine map for the whole refracted scene).

use glam::{Mat3, Mat4, Vec3};

/// The exact refraction vector, with η = n1 / n2 and unit `u` (incident) and
/// `n` (normal facing the incident side, so n·u < 0):
/// R = ηU − N(η(N·U) + √(1 − η²(1 − (N·U)²))). `None`: total internal
/// reflection (the root's argument is negative).
pub fn refract_exact(u: Vec3, n: Vec3, eta: f32) -> Option<Vec3> {
    let c = n.dot(u);
    let k = 1.0 - eta * eta * (1.0 - c * c);
    (k >= 0.0).then(|| eta * u - n * (eta * c + k.sqrt()))
}

/// The simplified refraction vector, normalised: the normal component of U
/// scaled by 1/η, R = U − (1 − 1/η)N(N·U), so tan θ2 = η tan θ1 — Snell's
/// law to first order, exact at normal incidence, increasingly off with the
/// incidence, and never total internal reflection. (The course writes it
/// R = U − (1 − n)N(N·U); with n = η = n1/n2 that form turns the ray away
/// from the normal on entering a denser medium, so n here is n2/n1.)
pub fn refract_simplified(u: Vec3, n: Vec3, eta: f32) -> Vec3 {
    (u - (1.0 - 1.0 / eta) * n * n.dot(u)).normalize()
}

/// Angle in degrees between the simplified and the exact refraction vector
/// for incidence `theta_deg` and η (`None` past the critical angle).
pub fn simplified_error_deg(theta_deg: f32, eta: f32) -> Option<f32> {
    let t = theta_deg.to_radians();
    let u = Vec3::new(t.sin(), -t.cos(), 0.0);
    let exact = refract_exact(u, Vec3::Y, eta)?;
    let simple = refract_simplified(u, Vec3::Y, eta);
    Some(exact.dot(simple).clamp(-1.0, 1.0).acos().to_degrees())
}

/// Where the path from an eye at height `h` above a plane (index `n_eye` on
/// its side) to a point at depth `d` below it (index `n_far`), `dist` apart
/// along the plane, crosses the plane: the distance `x` from the eye's foot,
/// in [0, dist], at which n_eye·sin θ1 = n_far·sin θ2. The residual is
/// monotonic in x, so Newton's method safeguarded by bisection converges
/// from the bracket [0, dist]; `iterations` = 12 reaches f32 precision for
/// any geometry a scene has (see the unit tests).
pub fn snell_crossing(h: f32, d: f32, dist: f32, n_eye: f32, n_far: f32, iterations: u32) -> f32 {
    if dist <= 0.0 {
        return 0.0;
    }
    let residual = |x: f32| {
        let a = (x * x + h * h).sqrt();
        let b = ((dist - x) * (dist - x) + d * d).sqrt();
        let f = n_eye * x / a - n_far * (dist - x) / b;
        // d/dx of x/√(x²+h²) is h²/(x²+h²)^{3/2}; likewise for the far side.
        let df = n_eye * h * h / (a * a * a) + n_far * d * d / (b * b * b);
        (f, df)
    };
    let (mut lo, mut hi) = (0.0, dist);
    // The straight line is a good start: exact when n_eye = n_far.
    let mut x = dist * h / (h + d).max(f32::MIN_POSITIVE);
    for _ in 0..iterations {
        let (f, df) = residual(x);
        if f > 0.0 {
            hi = x;
        } else {
            lo = x;
        }
        let newton = x - f / df;
        // The Newton step may land on the bound just set to x (converged).
        x = if df > 0.0 && newton >= lo && newton <= hi {
            newton
        } else {
            0.5 * (lo + hi)
        };
    }
    x
}

/// The crossing point of the path from `eye` to `p` through the plane
/// (`point`, unit `normal` facing the eye), and the point's virtual
/// position: on the eye ray through the crossing, as far from the eye as the
/// path is long, which keeps occlusion among refracted points right (two
/// points on one eye ray are ordered as along the refracted ray).
pub fn exact_virtual_point(
    eye: Vec3,
    p: Vec3,
    point: Vec3,
    normal: Vec3,
    eta: f32,
) -> (Vec3, Vec3) {
    let h = (eye - point).dot(normal);
    let d = (point - p).dot(normal);
    if d <= 0.0 {
        return (p, p); // on the eye's side: not refracted (and clipped)
    }
    let eye_foot = eye - h * normal;
    let p_foot = p + d * normal;
    let along = p_foot - eye_foot;
    let dist = along.length();
    let dir = if dist > 0.0 { along / dist } else { Vec3::ZERO };
    let x = snell_crossing(h, d, dist, eta, 1.0, 12);
    let s = eye_foot + dir * x;
    let ray = (s - eye).normalize();
    (s, eye + ray * ((s - eye).length() + (p - s).length()))
}

/// The `virtual-eye` map: the refracted scene is the real scene seen through
/// one affine map A, set by the eye ray through `s` (on the plane through
/// `s` with unit `normal` facing the eye, η = n_eye / n_far).
///
/// That ray meets the plane at incidence θ1 and refracts to θ2. A point at
/// depth d on the refracted ray lies d·tan θ2 from `s` along the plane; the
/// eye sees it on its ray, which at depth f·d is f·d·tan θ1 from `s`. So
/// compressing everything behind the plane along the normal by
/// f = tan θ2 / tan θ1 puts every point of the refracted ray on the eye ray
/// — and, since the argument only involves the incidence angle, every point
/// whose own eye ray meets the plane at θ1 (a cone of rays around the
/// plane's perpendicular through the eye) lands exactly where it is seen.
/// The error grows with the difference between a point's incidence and θ1.
///
/// Drawing A·P from the real eye is drawing P from the virtual eye A⁻¹·eye:
/// the eye moved away from the plane along its perpendicular to where the
/// refracted ray through `s`, extended back, meets it, and looking along
/// the refracted ray — the construction the technique is named after. At
/// normal incidence f → η·cos θ1 / cos θ2 = η, the familiar apparent depth.
/// `None` when the ray through `s` is totally internally reflected.
pub fn virtual_eye_map(eye: Vec3, s: Vec3, normal: Vec3, eta: f32) -> Option<Mat4> {
    let u = (s - eye).normalize();
    let t = refract_exact(u, normal, eta)?.normalize();
    let (cos1, cos2) = (-u.dot(normal), -t.dot(normal));
    let (sin1, sin2) = (
        (1.0 - cos1 * cos1).max(0.0).sqrt(),
        (1.0 - cos2 * cos2).max(0.0).sqrt(),
    );
    // tan θ2 / tan θ1, continued to η·cos θ1 / cos θ2 = η at normal incidence.
    let f = if sin1 > 1e-4 {
        (sin2 * cos1) / (cos2 * sin1).max(1e-9)
    } else {
        eta
    };
    let squash = Mat3::IDENTITY - (1.0 - f) * outer(normal, normal);
    Some(Mat4::from_translation(s) * Mat4::from_mat3(squash) * Mat4::from_translation(-s))
}

fn outer(a: Vec3, b: Vec3) -> Mat3 {
    Mat3::from_cols(a * b.x, a * b.y, a * b.z)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::optics::refract;

    #[test]
    fn exact_vector_obeys_snell_and_matches_refract() {
        for eta in [1.0 / 1.33, 1.0 / 1.5, 1.33, 1.5, 1.0 / 2.4, 0.9] {
            for deg in [0.0f32, 5.0, 15.0, 30.0, 45.0, 60.0, 75.0, 85.0, 89.0] {
                let t = deg.to_radians();
                let u = Vec3::new(t.sin(), -t.cos(), 0.0);
                let sin_t = eta * t.sin();
                match refract_exact(u, Vec3::Y, eta) {
                    Some(r) => {
                        assert!(sin_t <= 1.0 + 1e-6, "η {eta} {deg}°: should be TIR");
                        assert!((r.length() - 1.0).abs() < 1e-5, "unit length");
                        assert!((r.x - sin_t).abs() < 1e-5, "η {eta} {deg}°: sin θ2");
                        let old = refract(u, Vec3::Y, eta, 1.0).unwrap();
                        assert!((old - r).length() < 1e-5);
                    }
                    None => assert!(sin_t > 1.0, "η {eta} {deg}°: not TIR"),
                }
            }
        }
    }

    #[test]
    fn simplified_vector_is_exact_only_at_normal_incidence() {
        for eta in [1.0 / 1.33, 1.0 / 1.5] {
            assert!(simplified_error_deg(0.0, eta).unwrap() < 1e-3);
            // First order: a fraction of a degree at 5° incidence.
            assert!(simplified_error_deg(5.0, eta).unwrap() < 0.05);
            let mut last = 0.0;
            for deg in [10.0, 20.0, 30.0, 45.0, 60.0, 75.0, 89.0] {
                let e = simplified_error_deg(deg, eta).unwrap();
                assert!(e > last, "η {eta}: the error grows with incidence");
                last = e;
            }
            assert!(last > 5.0, "at grazing incidence it is degrees off: {last}");
        }
    }

    #[test]
    fn snell_crossing_converges_and_obeys_snell() {
        for (h, d, dist) in [
            (1.0, 1.0, 2.0),
            (5.0, 0.1, 3.0),
            (0.2, 4.0, 10.0),
            (2.0, 2.0, 0.01),
        ] {
            for (n1, n2) in [(1.0, 1.33), (1.33, 1.0), (1.0, 1.5)] {
                let x = snell_crossing(h, d, dist, n1, n2, 12);
                let sin1 = x / (x * x + h * h).sqrt();
                let sin2 = (dist - x) / ((dist - x).powi(2) + d * d).sqrt();
                assert!(
                    (n1 * sin1 - n2 * sin2).abs() < 1e-5,
                    "h {h} d {d} dist {dist} n {n1}/{n2}: residual {}",
                    n1 * sin1 - n2 * sin2
                );
            }
        }
    }

    #[test]
    fn exact_virtual_point_lies_on_the_eye_ray_it_is_seen_along() {
        let eye = Vec3::new(0.0, 2.0, 0.0);
        let p = Vec3::new(1.5, -1.0, 0.5);
        let (s, v) = exact_virtual_point(eye, p, Vec3::ZERO, Vec3::Y, 1.0 / 1.33);
        assert!(s.y.abs() < 1e-6, "the crossing is on the plane");
        // The eye ray through s, refracted, passes through p.
        let u = (s - eye).normalize();
        let t = refract_exact(u, Vec3::Y, 1.0 / 1.33).unwrap();
        let to_p = (p - s).normalize();
        assert!((t - to_p).length() < 1e-4);
        // The virtual point is on the eye ray, beyond the plane.
        assert!(((v - eye).normalize() - u).length() < 1e-5);
        assert!(v.y < 0.0);
    }

    #[test]
    fn virtual_eye_is_apparent_depth_straight_above_and_exact_on_its_ray() {
        let eta = 1.0 / 1.33;
        let eye = Vec3::new(0.0, 3.0, 0.0);
        let a = virtual_eye_map(eye, Vec3::ZERO, Vec3::Y, eta).unwrap();
        let p = a.transform_point3(Vec3::new(0.0, -1.33, 0.0));
        assert!((p - Vec3::new(0.0, -1.0, 0.0)).length() < 1e-5, "{p}");
        // Oblique: every point on the refracted central ray maps onto the eye
        // ray, and so does any point whose eye ray has the same incidence.
        let s = Vec3::new(2.0, 0.0, 1.0);
        let a = virtual_eye_map(eye, s, Vec3::Y, eta).unwrap();
        let u = (s - eye).normalize();
        let t = refract_exact(u, Vec3::Y, eta).unwrap();
        for depth in [0.3, 1.7, 5.0] {
            let q = a.transform_point3(s + depth * t);
            assert!(((q - eye).normalize() - u).length() < 1e-5);
        }
        // The same incidence, around the perpendicular through the eye.
        let turn = Mat3::from_rotation_y(1.1);
        let s2 = turn * s;
        let u2 = (s2 - eye).normalize();
        let t2 = refract_exact(u2, Vec3::Y, eta).unwrap();
        let q = a.transform_point3(s2 + 2.0 * t2);
        assert!(((q - eye).normalize() - u2).length() < 1e-4);
        assert!(a.determinant() > 0.0, "the front face is unchanged");
        // The virtual eye is on the perpendicular, on the refracted ray's line.
        let virtual_eye = a.inverse().transform_point3(eye);
        assert!(virtual_eye.x.abs() < 1e-4 && virtual_eye.z.abs() < 1e-4);
        assert!(((s - virtual_eye).normalize() - t).length() < 1e-4);
    }
}

#[cfg(test)]
mod docs_table {
    use super::simplified_error_deg;

    /// Incidence angles of the table in docs/refraction.md.
    const ANGLES: [f32; 10] = [0.0, 10.0, 20.0, 30.0, 40.0, 50.0, 60.0, 70.0, 80.0, 89.0];

    /// The table's rows as the docs print them.
    fn rows() -> Vec<String> {
        ANGLES
            .iter()
            .map(|&a| {
                let e = |eta: f32| {
                    simplified_error_deg(a, eta).map_or("TIR".into(), |e| format!("{e:.2}°"))
                };
                format!("| {a:.0}° | {} | {} |", e(1.0 / 1.33), e(1.0 / 1.5))
            })
            .collect()
    }

    #[test]
    fn the_docs_table_of_the_simplified_vector_is_current() {
        let docs =
            std::fs::read_to_string(concat!(env!("CARGO_MANIFEST_DIR"), "/docs/refraction.md"))
                .expect("docs/refraction.md");
        for row in rows() {
            assert!(
                docs.contains(&row),
                "docs/refraction.md lacks the row\n{row}\n(all rows:\n{})",
                rows().join("\n")
            );
        }
    }
}
