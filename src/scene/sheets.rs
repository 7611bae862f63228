//! Sheets of a curved reflector: the parts of its surface on which the
//! Gaussian curvature keeps one sign. On one sheet every scene point has at
//! most one reflection point near where the eye looks, so one virtual image
//! per vertex (what `interpolated` and `explosion` compute) is right there;
//! where a convex part meets a saddle (the waist of a gourd, the inside of a
//! torus) the reflected rays cross and a point is seen twice. The renderer
//! draws each sheet as a portal of its own (docs/curved-reflectors.md).

use std::collections::HashMap;
use std::ops::Range;

use glam::Vec3;

use super::mesh::Mesh;

/// |K| · diagonal² under this is flat: a sphere has 12, the gourd's bulbs
/// about 10, its waist about −30; a cylinder or a facet 0.
const FLAT: f32 = 0.5;

/// A sheet of fewer triangles than this share of the mesh is noise along
/// the line where the curvature changes sign; it joins its neighbour.
const SMALL_SHARE: f32 = 0.05;

impl Mesh {
    /// Reorders the triangles so that each sheet (a connected part of one
    /// curvature sign, `sheets.rs`) is one run, and returns the runs in
    /// order. A surface that is nowhere a saddle (a sphere, a gem, a cube)
    /// is one sheet and keeps its order.
    pub fn sort_into_sheets(&mut self) -> Vec<Range<usize>> {
        let count = self.triangle_count();
        let sheet = self.sheet_of_each_triangle();
        let sheets = sheet.iter().copied().max().map_or(0, |m| m + 1);
        if sheets <= 1 {
            return std::iter::once(0..count).collect();
        }
        let mut order: Vec<usize> = (0..count).collect();
        order.sort_by_key(|&t| sheet[t]); // stable: triangle order within a sheet
        self.indices = order
            .iter()
            .flat_map(|&t| self.indices[3 * t..3 * t + 3].to_vec())
            .collect();
        let mut runs = Vec::with_capacity(sheets);
        let mut start = 0;
        for s in 0..sheets {
            let n = sheet.iter().filter(|&&x| x == s).count();
            runs.push(start..start + n);
            start += n;
        }
        runs
    }

    /// Each triangle's sheet, numbered by first triangle.
    fn sheet_of_each_triangle(&self) -> Vec<usize> {
        let count = self.triangle_count();
        let sign = self.curvature_signs();
        if !sign.contains(&-1) || !sign.contains(&1) {
            return vec![0; count];
        }
        let neighbours = self.edge_neighbours();
        // Connected parts of one sign; flat triangles join the part that
        // reaches them first (breadth first from every signed triangle).
        let mut part = vec![usize::MAX; count];
        let mut parts = 0;
        for seed in 0..count {
            if sign[seed] == 0 || part[seed] != usize::MAX {
                continue;
            }
            flood(&neighbours, &mut part, seed, parts, |t| {
                sign[t] == sign[seed]
            });
            parts += 1;
        }
        let mut queue: std::collections::VecDeque<usize> =
            (0..count).filter(|&t| part[t] != usize::MAX).collect();
        while let Some(t) = queue.pop_front() {
            for &u in &neighbours[t] {
                if part[u] == usize::MAX {
                    part[u] = part[t];
                    queue.push_back(u);
                }
            }
        }
        for seed in 0..count {
            if part[seed] == usize::MAX {
                flood(&neighbours, &mut part, seed, parts, |_| true);
                parts += 1;
            }
        }
        merge_small(&neighbours, &mut part, parts, count);
        renumber(&part)
    }

    /// Per triangle the sign of the Gaussian curvature its vertex normals
    /// describe (−1 saddle, 0 flat, 1 convex or concave): the shape operator
    /// maps edges to normal differences, so K = (n · (dn1 × dn2)) / (n · (e1 × e2)).
    fn curvature_signs(&self) -> Vec<i8> {
        let (lo, hi) = self.bounds();
        let scale = (hi - lo).length_squared();
        self.indices
            .chunks_exact(3)
            .map(|t| {
                let i = [t[0], t[1], t[2]].map(|i| i as usize);
                let p = i.map(|i| self.positions[i]);
                let n = i.map(|i| self.normals.get(i).copied().unwrap_or(Vec3::ZERO));
                let area = (p[1] - p[0]).cross(p[2] - p[0]);
                let face = area.normalize_or_zero();
                let denominator = face.dot(area);
                if denominator <= f32::EPSILON * scale {
                    return 0;
                }
                let k = face.dot((n[1] - n[0]).cross(n[2] - n[0])) / denominator * scale;
                if k > FLAT {
                    1
                } else if k < -FLAT {
                    -1
                } else {
                    0
                }
            })
            .collect()
    }

    /// Per triangle the triangles that share an edge with it (corners
    /// matched by position to a millionth of the diagonal, so seams with
    /// split normals or uvs, or rounding at a closing seam, still join).
    fn edge_neighbours(&self) -> Vec<Vec<usize>> {
        let (lo, hi) = self.bounds();
        let cell = ((hi - lo).length() * 1e-6).max(f32::MIN_POSITIVE);
        let mut corner: HashMap<[i64; 3], usize> = HashMap::new();
        let ids: Vec<usize> = self
            .positions
            .iter()
            .map(|p| {
                let next = corner.len();
                *corner
                    .entry(((*p - lo) / cell).round().to_array().map(|c| c as i64))
                    .or_insert(next)
            })
            .collect();
        let mut edges: HashMap<(usize, usize), Vec<usize>> = HashMap::new();
        for (t, tri) in self.indices.chunks_exact(3).enumerate() {
            for k in 0..3 {
                let (a, b) = (ids[tri[k] as usize], ids[tri[(k + 1) % 3] as usize]);
                if a != b {
                    edges.entry((a.min(b), a.max(b))).or_default().push(t);
                }
            }
        }
        let mut out = vec![Vec::new(); self.triangle_count()];
        let mut shared: Vec<&Vec<usize>> = edges.values().collect();
        shared.sort(); // HashMap order is random; the result must not be
        for tris in shared {
            for &a in tris {
                out[a].extend(tris.iter().copied().filter(|&b| b != a));
            }
        }
        for n in &mut out {
            n.sort_unstable();
            n.dedup();
        }
        out
    }
}

/// Gives `id` to every triangle reachable from `seed` through triangles
/// without a part for which `same` holds.
fn flood(
    neighbours: &[Vec<usize>],
    part: &mut [usize],
    seed: usize,
    id: usize,
    same: impl Fn(usize) -> bool,
) {
    part[seed] = id;
    let mut stack = vec![seed];
    while let Some(t) = stack.pop() {
        for &u in &neighbours[t] {
            if part[u] == usize::MAX && same(u) {
                part[u] = id;
                stack.push(u);
            }
        }
    }
}

/// Joins every part under [`SMALL_SHARE`] of `count` triangles to the
/// neighbouring part it shares most edges with, smallest first. A small
/// part with no neighbour (an island) stays a sheet of its own.
fn merge_small(neighbours: &[Vec<usize>], part: &mut [usize], parts: usize, count: usize) {
    let small = (count as f32 * SMALL_SHARE).ceil() as usize;
    let mut islands = vec![false; parts];
    loop {
        let mut size = vec![0usize; parts];
        for &p in part.iter() {
            size[p] += 1;
        }
        let Some(victim) = (0..parts)
            .filter(|&p| size[p] > 0 && size[p] < small && !islands[p])
            .min_by_key(|&p| (size[p], p))
        else {
            return;
        };
        let mut contact = vec![0usize; parts];
        for t in (0..part.len()).filter(|&t| part[t] == victim) {
            for &u in &neighbours[t] {
                if part[u] != victim {
                    contact[part[u]] += 1;
                }
            }
        }
        match (0..parts)
            .filter(|&p| contact[p] > 0)
            .max_by_key(|&p| (contact[p], std::cmp::Reverse(p)))
        {
            Some(into) => part
                .iter_mut()
                .filter(|p| **p == victim)
                .for_each(|p| *p = into),
            None => islands[victim] = true,
        }
    }
}

/// Parts renumbered 0, 1, … in the order of their first triangle.
fn renumber(part: &[usize]) -> Vec<usize> {
    let mut map = HashMap::new();
    part.iter()
        .map(|p| {
            let next = map.len();
            *map.entry(*p).or_insert(next)
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::super::primitives;
    use super::*;

    fn sheets(mut m: Mesh) -> Vec<Range<usize>> {
        let before = m.triangle_count();
        let runs = m.sort_into_sheets();
        assert_eq!(m.triangle_count(), before);
        assert_eq!(runs.last().map(|r| r.end), Some(before));
        runs
    }

    #[test]
    fn convex_and_flat_surfaces_are_one_sheet() {
        assert_eq!(sheets(primitives::sphere(32)).len(), 1);
        assert_eq!(sheets(primitives::cube()).len(), 1);
        assert_eq!(sheets(primitives::cylinder(32)).len(), 1);
    }

    #[test]
    fn a_torus_splits_into_its_outer_and_inner_halves() {
        let mut torus = primitives::torus(48);
        let before = torus.clone();
        let runs = torus.sort_into_sheets();
        assert_eq!(runs.len(), 2, "{runs:?}");
        // Outer half convex, inner half a saddle: every triangle of a run
        // is on one side of the tube's centre circle (radius 0.35).
        for run in runs {
            let outside: Vec<bool> = run
                .map(|t| {
                    let c: Vec3 = (0..3)
                        .map(|k| torus.positions[torus.indices[3 * t + k] as usize])
                        .sum::<Vec3>()
                        / 3.0;
                    Vec3::new(c.x, 0.0, c.z).length() > 0.35
                })
                .collect();
            let share = outside.iter().filter(|&&o| o).count() as f32 / outside.len() as f32;
            assert!(!(0.05..=0.95).contains(&share), "mixed run: {share}");
        }
        let mut a: Vec<[u32; 3]> = before
            .indices
            .chunks_exact(3)
            .map(|t| [t[0], t[1], t[2]])
            .collect();
        let mut b: Vec<[u32; 3]> = torus
            .indices
            .chunks_exact(3)
            .map(|t| [t[0], t[1], t[2]])
            .collect();
        a.sort_unstable();
        b.sort_unstable();
        assert_eq!(a, b, "the same triangles, reordered");
    }
}

#[cfg(test)]
mod scene_tests {
    use crate::scene::Scene;

    fn sheets_of(file: &str, object: &str) -> Vec<(usize, f32, f32)> {
        let path = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join(file);
        let scene = Scene::load(&path).unwrap();
        let o = scene
            .objects
            .iter()
            .find(|o| o.name.starts_with(object))
            .unwrap();
        o.sheets
            .iter()
            .map(|r| {
                let ys = r.clone().flat_map(|t| {
                    (0..3).map(move |k| o.mesh.positions[o.mesh.indices[3 * t + k] as usize].y)
                });
                let (lo, hi) = ys.fold((f32::MAX, f32::MIN), |(l, h), y| (l.min(y), h.max(y)));
                (r.len(), lo, hi)
            })
            .collect()
    }

    #[test]
    fn the_gourd_has_two_bulbs_and_a_waist() {
        // Lower bulb, waist, upper bulb, bottom to top.
        let s = sheets_of("scenes/chrome_gourd.toml", "chrome gourd");
        assert_eq!(s.len(), 3, "{s:?}");
        assert!(s[0].2 < s[1].2 && s[1].2 < s[2].2, "{s:?}");
    }

    #[test]
    fn other_reflectors() {
        assert_eq!(sheets_of("scenes/chrome_ring.toml", "chrome ring").len(), 2);
        assert_eq!(sheets_of("scenes/showcase.toml", "knot").len(), 2);
        assert_eq!(
            sheets_of("scenes/chrome_sphere.toml", "chrome sphere").len(),
            1
        );
        assert_eq!(sheets_of("scenes/gem_mirror.toml", "gem").len(), 1);
    }
}
