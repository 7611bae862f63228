//! What a curved reflector can show through a planar mirror it reflects.
//!
//! A mirror seen in a curved reflector is a region of the reflector's image
//! whose virtual scene is everything the reflector sees through the mirror:
//! a view of the whole scene placed vertex by vertex (the placement pass) and
//! set up triangle by triangle, for a region that is often a few hundred
//! pixels. Every point shown there lies on a ray from a point of the
//! reflector through a point of the mirror, beyond the mirror (in the
//! unfolded space of the view's `pre`). So an object whose unfolded bounds lie
//! wholly outside the shaft between the reflector's bounds and the mirror's
//! cannot be seen there, and neither can a mirror beyond it (Haines and
//! Wallace's shaft culling, with separating planes of two boxes).

use glam::{Mat4, Vec3, Vec4};

use super::portal::corners;

/// Most planes one shaft between two boxes keeps.
const MAX_PLANES: usize = 16;

/// The planes bounding a shaft: every point it holds has `plane · (p, 1) ≥ 0`
/// for each of them.
#[derive(Debug, Clone, PartialEq)]
pub struct Shaft {
    planes: Vec<Vec4>,
}

impl Shaft {
    /// The shaft of rays from a point of `from` through a point of
    /// `through`, beyond it, each box grown by `margin` first (the
    /// rasterized image of a mirror in a curved reflector is made of chords,
    /// so it can reach a little past the mirror's true image). `None` when
    /// no plane separates the two grown boxes (they touch or overlap), or
    /// without a margin: the shaft then bounds nothing worth testing.
    ///
    /// A plane with `f ≤ 0` on all of `from` and `f ≥ 0` on all of
    /// `through` bounds the shaft: for P in `from`, Q in `through` and t ≥ 1,
    /// f(P + t (Q − P)) = (1 − t) f(P) + t f(Q) ≥ 0. The candidates are the
    /// planes through three corners of the two boxes, at least one of each.
    pub fn between(from: (Vec3, Vec3), through: (Vec3, Vec3), margin: f32) -> Option<Shaft> {
        if margin <= 0.0 {
            return None;
        }
        let grow = |(lo, hi): (Vec3, Vec3)| (lo - Vec3::splat(margin), hi + Vec3::splat(margin));
        let a = corners(grow(from));
        let b = corners(grow(through));
        let points: [Vec3; 16] = std::array::from_fn(|i| if i < 8 { a[i] } else { b[i - 8] });
        let (lo, hi) = box_of(&points);
        let size = (hi - lo).max_element().max(margin);
        // Rounding is relative to the coordinates' size. A plane is taken
        // with corners up to `tolerance` on its wrong side; the real boxes
        // lie `margin` inside the grown ones, so with a tolerance under a
        // quarter of it they lie strictly on their sides, and the argument
        // above holds for them exactly.
        let scale = lo.abs().max(hi.abs()).max_element().max(1.0);
        let tolerance = (scale * 1e-5).min(margin * 0.25);
        let mut shaft = Shaft { planes: Vec::new() };
        for i in 0..16 {
            for j in i + 1..16 {
                for k in j + 1..16 {
                    let from_box = [i, j, k].iter().filter(|&&n| n < 8).count();
                    if from_box == 0 || from_box == 3 {
                        continue;
                    }
                    let (p, q, r) = (points[i], points[j], points[k]);
                    let n = (q - p).cross(r - p);
                    let len = n.length();
                    if len <= size * size * 1e-6 {
                        continue;
                    }
                    let n = n / len;
                    let mut plane = n.extend(-n.dot(p));
                    let f = |x: &Vec3| plane.dot(x.extend(1.0));
                    if a.iter().all(|x| f(x) >= -tolerance) && b.iter().all(|x| f(x) <= tolerance) {
                        plane = -plane;
                    }
                    let f = |x: &Vec3| plane.dot(x.extend(1.0));
                    let bounds =
                        a.iter().all(|x| f(x) <= tolerance) && b.iter().all(|x| f(x) >= -tolerance);
                    if bounds && shaft.planes.len() < MAX_PLANES {
                        shaft.add(plane);
                    }
                }
            }
        }
        (!shaft.planes.is_empty()).then_some(shaft)
    }

    /// What lies in both shafts: a mirror seen beyond a mirror shows only
    /// points on rays through both.
    pub fn and(&self, other: &Shaft) -> Shaft {
        let mut both = self.clone();
        other.planes.iter().for_each(|p| both.add(*p));
        both
    }

    /// Adds `plane` unless the shaft has it already: the same plane often
    /// comes from several triples of corners, and two shafts from one
    /// reflector share some.
    fn add(&mut self, plane: Vec4) {
        if !self
            .planes
            .iter()
            .any(|o| (*o - plane).abs().max_element() < 1e-4)
        {
            self.planes.push(plane);
        }
    }

    /// Whether the box `bounds`, moved by `pre`, may hold a point of the
    /// shaft: false only when all its corners lie outside one plane.
    pub fn may_hold(&self, pre: Mat4, bounds: (Vec3, Vec3)) -> bool {
        let moved = corners(bounds).map(|c| pre.transform_point3(c).extend(1.0));
        !self
            .planes
            .iter()
            .any(|plane| moved.iter().all(|c| plane.dot(*c) < 0.0))
    }

    /// The box of `bounds` moved by `pre` (for a mirror seen in the view).
    pub fn moved(pre: Mat4, bounds: (Vec3, Vec3)) -> (Vec3, Vec3) {
        box_of(&corners(bounds).map(|c| pre.transform_point3(c)))
    }
}

/// The bounds of `points`.
fn box_of(points: &[Vec3]) -> (Vec3, Vec3) {
    let lo = points
        .iter()
        .fold(Vec3::splat(f32::INFINITY), |m, p| m.min(*p));
    let hi = points
        .iter()
        .fold(Vec3::splat(f32::NEG_INFINITY), |m, p| m.max(*p));
    (lo, hi)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn unit_box(centre: Vec3, half: Vec3) -> (Vec3, Vec3) {
        (centre - half, centre + half)
    }

    #[test]
    fn culls_what_no_ray_through_the_mirror_reaches() {
        // A reflector at the origin, a mirror 4 along −z, 2 wide and tall.
        let from = unit_box(Vec3::ZERO, Vec3::splat(0.5));
        let through = unit_box(Vec3::new(0.0, 0.0, -4.0), Vec3::new(1.0, 1.0, 0.0));
        let shaft = Shaft::between(from, through, 1e-3).unwrap();
        let id = Mat4::IDENTITY;
        // Straight beyond the mirror: seen.
        assert!(shaft.may_hold(id, unit_box(Vec3::new(0.0, 0.0, -8.0), Vec3::splat(0.1))));
        // Beyond it but far off to the side: no ray through the mirror.
        assert!(!shaft.may_hold(id, unit_box(Vec3::new(10.0, 0.0, -8.0), Vec3::splat(0.1))));
        // On the reflector's side, behind it: never beyond the mirror.
        assert!(!shaft.may_hold(id, unit_box(Vec3::new(0.0, 0.0, 3.0), Vec3::splat(0.1))));
        // The widest ray leftwards: from the reflector's corner (0.5, ·, -0.5)
        // through the mirror's left edge (x = -1, z = -4), 1.5 across for 3.5
        // along, reaches x = -1 - 1.5 * 12 / 3.5 at z = -16. A box just inside
        // is kept, one past it is not.
        let x_edge = -1.0 - 1.5 * 12.0 / 3.5;
        assert!(shaft.may_hold(
            id,
            unit_box(Vec3::new(x_edge + 0.2, 0.0, -16.0), Vec3::splat(0.1))
        ));
        assert!(!shaft.may_hold(
            id,
            unit_box(Vec3::new(x_edge - 0.5, 0.0, -16.0), Vec3::splat(0.1))
        ));
        // Moved by a reflection in z = 2 into the shaft: seen.
        let mirror_z2 = Mat4::from_cols_array(&[
            1.0, 0.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 0.0, -1.0, 0.0, 0.0, 0.0, 4.0, 1.0,
        ]);
        assert!(shaft.may_hold(
            mirror_z2,
            unit_box(Vec3::new(0.0, 0.0, 12.0), Vec3::splat(0.1))
        ));
    }

    #[test]
    fn random_rays_through_the_mirror_are_never_culled() {
        let from = unit_box(Vec3::new(0.3, 1.0, -0.2), Vec3::new(0.6, 0.4, 0.7));
        let through = unit_box(Vec3::new(1.3, 1.7, -3.97), Vec3::new(1.8, 2.4, 0.0));
        let shaft = Shaft::between(from, through, 1e-3).unwrap();
        let mut seed = 7u32;
        let mut next = || {
            seed = seed.wrapping_mul(1_664_525).wrapping_add(1_013_904_223);
            (seed >> 8) as f32 / (1u32 << 24) as f32
        };
        for _ in 0..10_000 {
            let pick = |lo: Vec3, hi: Vec3, r: [f32; 3]| lo + (hi - lo) * Vec3::from(r);
            let p = pick(from.0, from.1, [next(), next(), next()]);
            let q = pick(through.0, through.1, [next(), next(), next()]);
            let x = p + (q - p) * (1.0 + 5.0 * next());
            assert!(shaft.may_hold(Mat4::IDENTITY, (x, x)), "{p} → {q} → {x}");
        }
    }

    /// A plane both shafts have is kept once.
    #[test]
    fn both_shafts_keep_a_shared_plane_once() {
        let from = unit_box(Vec3::ZERO, Vec3::splat(0.5));
        let through = unit_box(Vec3::new(0.0, 0.0, -4.0), Vec3::new(1.0, 1.0, 0.0));
        let shaft = Shaft::between(from, through, 1e-3).unwrap();
        assert_eq!(shaft.and(&shaft), shaft);
        let other = unit_box(Vec3::new(3.0, 0.0, -4.0), Vec3::new(1.0, 1.0, 0.0));
        let second = Shaft::between(from, other, 1e-3).unwrap();
        let both = shaft.and(&second);
        assert!(both.planes.len() < shaft.planes.len() + second.planes.len());
        assert!(both.planes.len() > shaft.planes.len());
    }

    #[test]
    fn overlapping_boxes_give_no_shaft() {
        let a = unit_box(Vec3::ZERO, Vec3::ONE);
        assert!(Shaft::between(a, a, 1e-3).is_none());
        let b = unit_box(Vec3::new(0.0, 0.0, -4.0), Vec3::ONE);
        assert!(Shaft::between(a, b, 0.0).is_none());
        assert!(Shaft::between(a, b, 1e-3).is_some());
    }
}
