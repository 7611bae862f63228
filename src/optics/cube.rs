//! Cube maps in Vulkan's convention (the spec's "Cube Map Face Selection"
//! table): faces +X, −X, +Y, −Y, +Z, −Z are layers 0–5, and a direction looks
//! up the texel it points at. Rendering a face means looking along its axis
//! with the image's right and up set by the same table; that basis is
//! left-handed, so a face's view has determinant −1 and turns the winding.

use glam::{Mat4, Vec3, Vec4};

/// (forward, image right, image up) of each face, from the selection table:
/// s grows along `right`, t (the row, downwards) against `up`.
pub const CUBE_FACES: [(Vec3, Vec3, Vec3); 6] = [
    (Vec3::X, Vec3::NEG_Z, Vec3::Y),
    (Vec3::NEG_X, Vec3::Z, Vec3::Y),
    (Vec3::Y, Vec3::X, Vec3::NEG_Z),
    (Vec3::NEG_Y, Vec3::X, Vec3::Z),
    (Vec3::Z, Vec3::X, Vec3::Y),
    (Vec3::NEG_Z, Vec3::NEG_X, Vec3::Y),
];

/// The face (layer) a direction selects and its texture coordinates (s, t)
/// in [0, 1], t = 0 being the face's top row.
pub fn cube_lookup(d: Vec3) -> (usize, f32, f32) {
    let a = d.abs();
    let (face, ma, sc, tc) = if a.x >= a.y && a.x >= a.z {
        if d.x > 0.0 {
            (0, a.x, -d.z, -d.y)
        } else {
            (1, a.x, d.z, -d.y)
        }
    } else if a.y >= a.z {
        if d.y > 0.0 {
            (2, a.y, d.x, d.z)
        } else {
            (3, a.y, d.x, -d.z)
        }
    } else if d.z > 0.0 {
        (4, a.z, d.x, -d.y)
    } else {
        (5, a.z, -d.x, -d.y)
    };
    (face, 0.5 * (sc / ma + 1.0), 0.5 * (tc / ma + 1.0))
}

/// World to clip space for face `face` of a cube map centred on `centre`:
/// a 90° square frustum from `near` to `far` (depth 0 to 1), image x along
/// the face's right and y along its up (mirage's viewports put y = +1 at
/// the top row).
pub fn cube_face_clip(centre: Vec3, face: usize, near: f32, far: f32) -> Mat4 {
    let (forward, right, up) = CUBE_FACES[face];
    let view = Mat4::from_cols(
        Vec4::new(right.x, up.x, -forward.x, 0.0),
        Vec4::new(right.y, up.y, -forward.y, 0.0),
        Vec4::new(right.z, up.z, -forward.z, 0.0),
        Vec4::new(
            -right.dot(centre),
            -up.dot(centre),
            forward.dot(centre),
            1.0,
        ),
    );
    let projection = Mat4::from_cols(
        Vec4::new(1.0, 0.0, 0.0, 0.0),
        Vec4::new(0.0, 1.0, 0.0, 0.0),
        Vec4::new(0.0, 0.0, far / (near - far), -1.0),
        Vec4::new(0.0, 0.0, near * far / (near - far), 0.0),
    );
    projection * view
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn each_axis_selects_its_face_at_the_centre() {
        for (face, (forward, _, _)) in CUBE_FACES.iter().enumerate() {
            let (f, s, t) = cube_lookup(*forward);
            assert_eq!(f, face);
            assert!((s - 0.5).abs() < 1e-6 && (t - 0.5).abs() < 1e-6);
        }
    }

    #[test]
    fn a_face_renders_each_direction_where_the_lookup_reads_it() {
        // For directions across every face: project with the face's clip
        // matrix; the pixel it lands on (NDC y = +1 at the top row) must be
        // the (s, t) the lookup computes.
        let c = Vec3::new(0.3, -1.0, 2.0);
        for (face, &(forward, right, up)) in CUBE_FACES.iter().enumerate() {
            let clip = cube_face_clip(c, face, 0.1, 100.0);
            for (a, b) in [(0.3, -0.7), (-0.9, 0.2), (0.0, 0.0), (0.6, 0.6)] {
                let d = (forward + a * right + b * up).normalize();
                let (f, s, t) = cube_lookup(d);
                assert_eq!(f, face);
                let ndc = clip.project_point3(c + 3.0 * d);
                let (px, py) = (0.5 * (ndc.x + 1.0), 0.5 * (1.0 - ndc.y));
                assert!(
                    (px - s).abs() < 1e-5 && (py - t).abs() < 1e-5,
                    "face {face}"
                );
                assert!(ndc.z > 0.0 && ndc.z < 1.0);
            }
            // A camera's (right, up) has right × up = −forward; a face's has
            // +forward: mirrored, so its front faces wind clockwise.
            assert!((right.cross(up) - forward).length() < 1e-6, "face {face}");
        }
    }
}
