//! The built-in primitives of docs/scene-format.md, in object space.

use std::f32::consts::{PI, TAU};

use glam::{Vec2, Vec3};

use super::mesh::Mesh;

/// Default tessellation of the round primitives.
pub const DEFAULT_SEGMENTS: u32 = 48;

/// Unit square in y = 0, x and z in [-0.5, 0.5], normal +Y, uv = (x + 0.5, z + 0.5).
pub fn plane() -> Mesh {
    let corners = [(-0.5, -0.5), (0.5, -0.5), (0.5, 0.5), (-0.5, 0.5)];
    Mesh {
        positions: corners.iter().map(|&(x, z)| Vec3::new(x, 0.0, z)).collect(),
        normals: vec![Vec3::Y; 4],
        uvs: corners
            .iter()
            .map(|&(x, z)| Vec2::new(x + 0.5, z + 0.5))
            .collect(),
        // Counter-clockwise seen from +Y: (-,-) -> (-,+) -> (+,+).
        indices: vec![0, 3, 2, 0, 2, 1],
    }
}

/// [-0.5, 0.5]³ with flat normals; each face has the full [0, 1]² uv square.
pub fn cube() -> Mesh {
    let mut mesh = Mesh::default();
    for axis in 0..3 {
        for sign in [1.0f32, -1.0] {
            let mut n = Vec3::ZERO;
            n[axis] = sign;
            // Two tangents with u × v = n, so (u, v) corners run counter-clockwise about n.
            let u = if axis == 1 {
                Vec3::X * sign
            } else {
                Vec3::Y.cross(n)
            };
            let v = n.cross(u);
            let base = mesh.positions.len() as u32;
            for (a, b) in [(-0.5, -0.5), (0.5, -0.5), (0.5, 0.5), (-0.5, 0.5)] {
                mesh.positions.push(n * 0.5 + u * a + v * b);
                mesh.normals.push(n);
                mesh.uvs.push(Vec2::new(a + 0.5, b + 0.5));
            }
            mesh.indices
                .extend([base, base + 1, base + 2, base, base + 2, base + 3]);
        }
    }
    mesh
}

/// Radius 0.5 at the origin, smooth normals; u around +Y, v from the south pole.
pub fn sphere(segments: u32) -> Mesh {
    let (cols, rows) = (segments.max(3), (segments / 2).max(2));
    let mut mesh = Mesh::default();
    for r in 0..=rows {
        let v = r as f32 / rows as f32;
        let theta = PI * (1.0 - v); // polar angle from +Y: v = 0 is the bottom
        for c in 0..=cols {
            let u = c as f32 / cols as f32;
            let phi = TAU * u;
            let n = Vec3::new(
                theta.sin() * phi.cos(),
                theta.cos(),
                -theta.sin() * phi.sin(),
            );
            mesh.positions.push(n * 0.5);
            mesh.normals.push(n);
            mesh.uvs.push(Vec2::new(u, v));
        }
    }
    grid_indices(&mut mesh, 0, cols, rows);
    remove_degenerate(&mut mesh);
    mesh
}

/// Radius 0.5, y in [-0.5, 0.5], with flat caps.
pub fn cylinder(segments: u32) -> Mesh {
    let cols = segments.max(3);
    let mut mesh = Mesh::default();
    for r in 0..=1 {
        let y = r as f32 - 0.5;
        for c in 0..=cols {
            let u = c as f32 / cols as f32;
            let phi = TAU * u;
            let n = Vec3::new(phi.cos(), 0.0, -phi.sin());
            mesh.positions.push(n * 0.5 + Vec3::Y * y);
            mesh.normals.push(n);
            mesh.uvs.push(Vec2::new(u, r as f32));
        }
    }
    grid_indices(&mut mesh, 0, cols, 1);
    for (y, n) in [(0.5f32, Vec3::Y), (-0.5, Vec3::NEG_Y)] {
        let center = mesh.positions.len() as u32;
        mesh.positions.push(Vec3::new(0.0, y, 0.0));
        mesh.normals.push(n);
        mesh.uvs.push(Vec2::splat(0.5));
        for c in 0..cols {
            let phi = TAU * c as f32 / cols as f32;
            let (x, z) = (phi.cos() * 0.5, -phi.sin() * 0.5);
            mesh.positions.push(Vec3::new(x, y, z));
            mesh.normals.push(n);
            mesh.uvs.push(Vec2::new(x + 0.5, z + 0.5));
        }
        for c in 0..cols {
            let (a, b) = (center + 1 + c, center + 1 + (c + 1) % cols);
            // Ring order runs counter-clockwise seen from +Y.
            if n.y > 0.0 {
                mesh.indices.extend([center, a, b]);
            } else {
                mesh.indices.extend([center, b, a]);
            }
        }
    }
    mesh
}

/// In the XZ plane: major radius 0.35, minor radius 0.15.
pub fn torus(segments: u32) -> Mesh {
    let (cols, rows) = (segments.max(3), (segments / 2).max(3));
    let (major, minor) = (0.35f32, 0.15f32);
    let mut mesh = Mesh::default();
    for r in 0..=rows {
        let v = r as f32 / rows as f32;
        let psi = TAU * v; // around the tube, starting outward
        for c in 0..=cols {
            let u = c as f32 / cols as f32;
            let phi = TAU * u;
            let radial = Vec3::new(phi.cos(), 0.0, -phi.sin());
            let n = radial * psi.cos() + Vec3::Y * psi.sin();
            mesh.positions.push(radial * major + n * minor);
            mesh.normals.push(n);
            mesh.uvs.push(Vec2::new(u, v));
        }
    }
    grid_indices(&mut mesh, 0, cols, rows);
    mesh
}

/// Two triangles per grid cell of a (cols+1)×(rows+1) vertex grid whose u runs
/// counter-clockwise about +Y and whose v rises, which makes them face outward.
fn grid_indices(mesh: &mut Mesh, base: u32, cols: u32, rows: u32) {
    let stride = cols + 1;
    for r in 0..rows {
        for c in 0..cols {
            let a = base + r * stride + c;
            let (b, d) = (a + 1, a + stride);
            let e = d + 1;
            mesh.indices.extend([a, b, e, a, e, d]);
        }
    }
}

/// Drops the zero-area triangles a UV sphere has at its poles.
fn remove_degenerate(mesh: &mut Mesh) {
    let keep: Vec<u32> = mesh
        .indices
        .chunks_exact(3)
        .filter(|t| {
            let [a, b, c] = [0, 1, 2].map(|k| mesh.positions[t[k] as usize]);
            (b - a).cross(c - a).length_squared() > 1e-12
        })
        .flatten()
        .copied()
        .collect();
    mesh.indices = keep;
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Every triangle must wind counter-clockwise about its vertex normals
    /// (its geometric normal points the same way), or culling would hide it.
    fn assert_front_faces_out(name: &str, mesh: &Mesh) {
        assert!(mesh.triangle_count() > 0);
        for t in 0..mesh.triangle_count() {
            let [a, b, c] = mesh.triangle(t);
            let face = (b - a).cross(c - a);
            let i = &mesh.indices[3 * t..3 * t + 3];
            let n = mesh.normals[i[0] as usize]
                + mesh.normals[i[1] as usize]
                + mesh.normals[i[2] as usize];
            assert!(face.dot(n) > 0.0, "{name}: triangle {t} faces inward");
        }
    }

    #[test]
    fn every_primitive_faces_outward() {
        assert_front_faces_out("plane", &plane());
        assert_front_faces_out("cube", &cube());
        assert_front_faces_out("sphere", &sphere(16));
        assert_front_faces_out("cylinder", &cylinder(16));
        assert_front_faces_out("torus", &torus(16));
    }

    #[test]
    fn primitives_have_the_documented_extents() {
        let (lo, hi) = cube().bounds();
        assert_eq!((lo, hi), (Vec3::splat(-0.5), Vec3::splat(0.5)));
        for p in sphere(24).positions {
            assert!((p.length() - 0.5).abs() < 1e-5);
        }
        let (lo, hi) = cylinder(24).bounds();
        assert!(
            (lo.y + 0.5).abs() < 1e-6 && (hi.y - 0.5).abs() < 1e-6 && (hi.x - 0.5).abs() < 1e-6
        );
        let (lo, hi) = torus(24).bounds();
        assert!(
            (hi.x - 0.5).abs() < 1e-5 && (hi.y - 0.15).abs() < 1e-3 && (lo.y + 0.15).abs() < 1e-3
        );
    }

    #[test]
    fn plane_uvs_follow_x_and_z() {
        let p = plane();
        for (pos, uv) in p.positions.iter().zip(&p.uvs) {
            assert_eq!(*uv, Vec2::new(pos.x + 0.5, pos.z + 0.5));
        }
        assert_eq!(p.normals, vec![Vec3::Y; 4]);
    }

    #[test]
    fn cube_normals_are_flat_per_face() {
        let c = cube();
        for t in 0..c.triangle_count() {
            let i = &c.indices[3 * t..3 * t + 3];
            let [a, b, d] = [0, 1, 2].map(|k| c.normals[i[k] as usize]);
            assert!(a == b && b == d);
        }
    }
}
