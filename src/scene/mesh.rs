//! Triangle meshes: the one geometry type both renderers consume.

use glam::{Mat3, Mat4, Vec2, Vec3};

/// An indexed triangle mesh. Front faces wind counter-clockwise seen from the
/// side the normal points to.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Mesh {
    /// Vertex positions.
    pub positions: Vec<Vec3>,
    /// Unit vertex normals, one per position.
    pub normals: Vec<Vec3>,
    /// Texture coordinates, one per position.
    pub uvs: Vec<Vec2>,
    /// Three indices per triangle.
    pub indices: Vec<u32>,
}

/// The grid size n that splits a triangle with corners `p` so that its
/// longest edge becomes at most `max_edge` (at most 256).
fn grid_size(p: [Vec3; 3], max_edge: f32) -> usize {
    let longest = (p[1] - p[0])
        .length()
        .max((p[2] - p[1]).length())
        .max((p[0] - p[2]).length());
    ((longest / max_edge).ceil() as usize).clamp(1, 256)
}

impl Mesh {
    /// Number of triangles.
    pub fn triangle_count(&self) -> usize {
        self.indices.len() / 3
    }

    /// The corner positions of triangle `t`.
    pub fn triangle(&self, t: usize) -> [Vec3; 3] {
        let i = &self.indices[3 * t..3 * t + 3];
        [
            self.positions[i[0] as usize],
            self.positions[i[1] as usize],
            self.positions[i[2] as usize],
        ]
    }

    /// How many vertices [`Mesh::subdivided`] makes before shared ones are
    /// welded: an upper bound, counted without making them.
    pub fn subdivided_vertex_bound(&self, max_edge: f32) -> u64 {
        (0..self.triangle_count())
            .map(|t| {
                let n = grid_size(self.triangle(t), max_edge) as u64;
                (n + 1) * (n + 2) / 2
            })
            .sum()
    }

    /// Every triangle split into an n × n grid of triangles, n the smallest
    /// count that brings its longest edge to at most `max_edge`; positions,
    /// normals (renormalised) and uvs interpolated. Straight edges stay
    /// straight here; the point is that passes which move each vertex on
    /// its own (exact refraction) then bend them.
    pub fn subdivided(&self, max_edge: f32) -> Mesh {
        self.subdivided_with_starts(max_edge).0
    }

    /// [`Mesh::subdivided`], and where each triangle's grid starts in its
    /// indices (one more entry at the end: their count), so that a run of
    /// triangles maps to a run of the subdivided mesh.
    pub fn subdivided_with_starts(&self, max_edge: f32) -> (Mesh, Vec<u32>) {
        let mut out = Mesh::default();
        let mut starts = Vec::with_capacity(self.triangle_count() + 1);
        for t in 0..self.triangle_count() {
            starts.push(out.indices.len() as u32);
            let i: Vec<usize> = self.indices[3 * t..3 * t + 3]
                .iter()
                .map(|&i| i as usize)
                .collect();
            let p = [
                self.positions[i[0]],
                self.positions[i[1]],
                self.positions[i[2]],
            ];
            let n = grid_size(p, max_edge);
            let base = out.positions.len() as u32;
            // Grid vertex (a, b): weights (n - a - b, a, b) / n, stored row by
            // row (row a has n + 1 - a vertices).
            let index = |a: usize, b: usize| base + (a * (2 * n + 3 - a) / 2 + b) as u32;
            let normal = |j: usize| self.normals.get(i[j]).copied().unwrap_or(Vec3::ZERO);
            let uv = |j: usize| self.uvs.get(i[j]).copied().unwrap_or(Vec2::ZERO);
            for a in 0..=n {
                for b in 0..=n - a {
                    let w = Vec3::new((n - a - b) as f32, a as f32, b as f32) / n as f32;
                    out.positions.push(p[0] * w.x + p[1] * w.y + p[2] * w.z);
                    let n = normal(0) * w.x + normal(1) * w.y + normal(2) * w.z;
                    out.normals.push(n.normalize_or_zero());
                    out.uvs.push(uv(0) * w.x + uv(1) * w.y + uv(2) * w.z);
                }
            }
            for a in 0..n {
                for b in 0..n - a {
                    out.indices
                        .extend([index(a, b), index(a + 1, b), index(a, b + 1)]);
                    if b + 1 < n - a {
                        out.indices
                            .extend([index(a + 1, b), index(a + 1, b + 1), index(a, b + 1)]);
                    }
                }
            }
        }
        starts.push(out.indices.len() as u32);
        (out.welded(), starts)
    }

    /// The same triangles with bit-identical vertices (position, normal and
    /// uv) stored once. Subdividing makes a grid per triangle, so every
    /// corner its neighbours share (all of a triangle left whole) would
    /// otherwise be a vertex of its own in each: 6 per vertex of a smooth
    /// mesh, each moved again by a vertex program that is costly per vertex
    /// (curved reflectors). Identical inputs give identical outputs, so the
    /// image is the same.
    fn welded(self) -> Mesh {
        let mut first = std::collections::HashMap::with_capacity(self.positions.len());
        let mut out = Mesh {
            indices: Vec::with_capacity(self.indices.len()),
            ..Mesh::default()
        };
        let mut remap = Vec::with_capacity(self.positions.len());
        for v in 0..self.positions.len() {
            let (p, n, uv) = (self.positions[v], self.normals[v], self.uvs[v]);
            let bits: [u32; 8] = [p.x, p.y, p.z, n.x, n.y, n.z, uv.x, uv.y].map(f32::to_bits);
            let next = out.positions.len() as u32;
            let j = *first.entry(bits).or_insert_with(|| {
                out.positions.push(p);
                out.normals.push(n);
                out.uvs.push(uv);
                next
            });
            remap.push(j);
        }
        out.indices = self.indices.iter().map(|&i| remap[i as usize]).collect();
        out
    }

    /// Triangles `range` alone, with only the vertices they use.
    pub fn triangle_range(&self, range: std::ops::Range<usize>) -> Mesh {
        let mut remap = std::collections::HashMap::new();
        let mut out = Mesh::default();
        for &i in &self.indices[3 * range.start..3 * range.end] {
            let next = remap.len() as u32;
            let j = *remap.entry(i).or_insert_with(|| {
                let v = i as usize;
                out.positions.push(self.positions[v]);
                if let Some(n) = self.normals.get(v) {
                    out.normals.push(*n);
                }
                if let Some(uv) = self.uvs.get(v) {
                    out.uvs.push(*uv);
                }
                next
            });
            out.indices.push(j);
        }
        out
    }

    /// Applies `model` to positions and its inverse transpose to normals. A
    /// mirroring transform (negative determinant) would turn front faces into
    /// back faces, so the winding is reversed to keep them facing their normals.
    pub(super) fn transformed(&self, model: Mat4) -> Mesh {
        let normal_matrix = Mat3::from_mat4(model).inverse().transpose();
        let mut out = Mesh {
            positions: self
                .positions
                .iter()
                .map(|&p| model.transform_point3(p))
                .collect(),
            normals: self
                .normals
                .iter()
                .map(|&n| (normal_matrix * n).normalize_or_zero())
                .collect(),
            uvs: self.uvs.clone(),
            indices: self.indices.clone(),
        };
        if Mat3::from_mat4(model).determinant() < 0.0 {
            for tri in out.indices.chunks_exact_mut(3) {
                tri.swap(1, 2);
            }
        }
        out
    }

    /// Smooth, area-weighted vertex normals from the triangles (for the
    /// primitives, and OBJ files that have none). Vertices that share a
    /// position but not an index are not merged (an OBJ's vertices split
    /// for their texture coordinates are, by [`Mesh::compute_normals_shared`]).
    pub(super) fn compute_normals(&mut self) {
        let mut normals = vec![Vec3::ZERO; self.positions.len()];
        for t in 0..self.triangle_count() {
            let [a, b, c] = self.triangle(t);
            // The cross product's length is twice the area: area weighting for free.
            let n = (b - a).cross(c - a);
            for &i in &self.indices[3 * t..3 * t + 3] {
                normals[i as usize] += n;
            }
        }
        self.normals = normals.into_iter().map(|n| n.normalize_or_zero()).collect();
    }

    /// [`Mesh::compute_normals`], with vertices of one `source` (the OBJ
    /// position each came from) smoothed together: a vertex split only for
    /// its texture coordinates gets the same normal on both sides.
    pub(super) fn compute_normals_shared(&mut self, source: &[u32]) {
        let shared = source.iter().filter(|&&s| s != u32::MAX).max();
        let mut sums = vec![Vec3::ZERO; shared.map_or(0, |&s| s as usize + 1)];
        for t in 0..self.triangle_count() {
            let [a, b, c] = self.triangle(t);
            let n = (b - a).cross(c - a);
            for &i in &self.indices[3 * t..3 * t + 3] {
                if let Some(sum) = source
                    .get(i as usize)
                    .and_then(|&s| sums.get_mut(s as usize))
                {
                    *sum += n;
                }
            }
        }
        self.compute_normals();
        for (normal, &s) in self.normals.iter_mut().zip(source) {
            if let Some(sum) = sums.get(s as usize) {
                *normal = sum.normalize_or_zero();
            }
        }
    }

    /// Axis-aligned bounds `(min, max)`.
    pub fn bounds(&self) -> (Vec3, Vec3) {
        self.positions.iter().fold(
            (Vec3::splat(f32::MAX), Vec3::splat(f32::MIN)),
            |(lo, hi), &p| (lo.min(p), hi.max(p)),
        )
    }

    /// If every vertex lies on one plane (within a tolerance relative to the
    /// mesh size), that plane as `(point, unit normal)`, the normal agreeing with
    /// the vertex normals.
    pub fn plane(&self) -> Option<(Vec3, Vec3)> {
        let (lo, hi) = self.bounds();
        let size = (hi - lo).length().max(1e-6);
        let (t, normal) = (0..self.triangle_count())
            .map(|t| {
                let [a, b, c] = self.triangle(t);
                (t, (b - a).cross(c - a))
            })
            .max_by(|x, y| x.1.length_squared().total_cmp(&y.1.length_squared()))?;
        let normal = normal.normalize_or_zero();
        if normal == Vec3::ZERO {
            return None;
        }
        let point = self.triangle(t)[0];
        let flat = self
            .positions
            .iter()
            .all(|&p| (p - point).dot(normal).abs() <= 1e-4 * size);
        flat.then_some((point, normal))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn quad() -> Mesh {
        // Two triangles folded along the x axis: one in y = 0, one tilted up.
        Mesh {
            positions: vec![
                Vec3::ZERO,
                Vec3::X,
                Vec3::new(0.0, 0.0, -1.0),
                Vec3::new(0.0, 1.0, 1.0),
            ],
            normals: vec![],
            uvs: vec![Vec2::ZERO; 4],
            indices: vec![0, 1, 2, 0, 3, 1],
        }
    }

    #[test]
    fn computed_normals_are_area_weighted_averages() {
        let mut m = quad();
        m.compute_normals();
        // Vertex 2 only touches the flat triangle: +Y.
        assert!((m.normals[2] - Vec3::Y).length() < 1e-6);
        // Vertex 0 touches both: the sum of the area-weighted face normals.
        let big = (Vec3::new(0.0, 1.0, 1.0)).cross(Vec3::X); // twice the tilted triangle's area
        let expected = (Vec3::Y + big).normalize();
        assert!(
            (m.normals[0] - expected).length() < 1e-6,
            "{:?} vs {expected:?}",
            m.normals[0]
        );
    }

    #[test]
    fn a_mirroring_transform_keeps_front_faces_in_front() {
        let mut m = quad();
        m.compute_normals();
        let flipped = m.transformed(Mat4::from_scale(Vec3::new(-1.0, 1.0, 1.0)));
        let [a, b, c] = flipped.triangle(0);
        let face = (b - a).cross(c - a);
        assert!(face.dot(flipped.normals[2]) > 0.0);
    }

    #[test]
    fn subdivision_starts_map_each_triangle_to_its_grid() {
        // Two triangles of different sizes, so their grids differ.
        let mut m = quad();
        m.positions[2] *= 2.0;
        let (fine, starts) = m.subdivided_with_starts(0.75);
        assert_eq!(starts.len(), m.triangle_count() + 1);
        assert_eq!(starts[0], 0);
        assert_eq!(*starts.last().unwrap() as usize, fine.indices.len());
        for t in 0..m.triangle_count() {
            let own = m.triangle_range(t..t + 1).subdivided(0.75);
            assert_eq!((starts[t + 1] - starts[t]) as usize, own.indices.len());
        }
    }

    #[test]
    fn subdivision_stores_shared_corners_once_and_keeps_every_triangle() {
        let mut m = quad();
        m.compute_normals();
        // Left whole, the two triangles share the edge from 0 to 1.
        let whole = m.subdivided(10.0);
        assert_eq!(whole.positions.len(), 4);
        assert_eq!(whole.triangle(0), m.triangle(0));
        assert_eq!(whole.triangle(1), m.triangle(1));
        // Split, each triangle is its own grid, corner for corner as before.
        let fine = m.subdivided(0.75);
        let mut expected = Vec::new();
        for t in 0..m.triangle_count() {
            let own = m.triangle_range(t..t + 1).subdivided(0.75);
            expected.extend((0..own.triangle_count()).map(|k| own.triangle(k)));
        }
        let got: Vec<_> = (0..fine.triangle_count())
            .map(|k| fine.triangle(k))
            .collect();
        assert_eq!(got, expected);
        let grids: usize = (0..m.triangle_count())
            .map(|t| m.triangle_range(t..t + 1).subdivided(0.75).positions.len())
            .sum();
        assert!(fine.positions.len() < grids, "the shared corners once");
        // The bound counts the grids without making them.
        assert_eq!(m.subdivided_vertex_bound(0.75), grids as u64);
        assert_eq!(m.subdivided_vertex_bound(10.0), 6);
    }

    #[test]
    fn subdivision_bounds_edges_and_keeps_area_and_winding() {
        let m = super::super::primitives::plane().transformed(Mat4::from_scale(Vec3::splat(4.0)));
        let fine = m.subdivided(0.5);
        let area = |m: &Mesh| -> f32 {
            (0..m.triangle_count())
                .map(|t| {
                    let [a, b, c] = m.triangle(t);
                    (b - a).cross(c - a).dot(Vec3::Y) * 0.5
                })
                .sum()
        };
        assert!(
            (area(&fine) - area(&m)).abs() < 1e-3,
            "same area, same (upward) winding"
        );
        for t in 0..fine.triangle_count() {
            let [a, b, c] = fine.triangle(t);
            for e in [b - a, c - b, a - c] {
                assert!(e.length() <= 0.5 + 1e-5);
            }
        }
        assert!(fine.triangle_count() > 100);
    }

    #[test]
    fn plane_detection() {
        let flat = super::super::primitives::plane().transformed(Mat4::from_rotation_x(0.7));
        let (_, n) = flat.plane().expect("a plane is planar");
        assert!((n - Mat4::from_rotation_x(0.7).transform_vector3(Vec3::Y)).length() < 1e-5);
        assert!(super::super::primitives::cube().plane().is_none());
    }
}
