//! Virtual-vertex accuracy of `interpolated` and `explosion` (`facets`
//! shows a point in as many facets as reflect it, each a flat mirror, so
//! it has no one virtual vertex to measure; its error is in the image table)
//! against the exact reflection point on the smooth interpolated surface
//! (Newton), on a sphere of radius 0.5 as a function of its tessellation
//! and of the map size. `cargo test --release curved_accuracy -- --nocapture`
//! prints the table of docs/curved-reflectors.md.

use glam::Vec3;

use super::curved::tests::sphere;
use super::curved::{exact_point, interpolated_image, INSIDE_MARGIN};
use super::explosion::{explosion_image, ExplosionMap, MapFrame, EXPLOSION_MARGIN};

const EYE: Vec3 = Vec3::new(0.0, 0.3, 3.0);

/// Scene points around the sphere, from touching it to 6 m away, that the
/// eye sees in it.
fn points() -> Vec<Vec3> {
    let mut out = Vec::new();
    for r in [0.8f32, 1.5, 3.0, 6.0] {
        for i in 0..24 {
            let a = i as f32 / 24.0 * std::f32::consts::TAU;
            for y in [-0.6f32, 0.0, 0.6] {
                let d = Vec3::new(a.cos(), y, a.sin()).normalize();
                out.push(d * r);
            }
        }
    }
    out
}

/// Pixels between two points' images at 320×180, fov_y 40°, looking at the centre.
fn pixels(a: Vec3, b: Vec3) -> f32 {
    let forward = (Vec3::ZERO - EYE).normalize();
    let right = forward.cross(Vec3::Y).normalize();
    let up = right.cross(forward);
    let f = 90.0 / 20f32.to_radians().tan();
    let project = |p: Vec3| {
        let q = p - EYE;
        glam::Vec2::new(q.dot(right), q.dot(up)) * (f / q.dot(forward))
    };
    (project(a) - project(b)).length()
}

/// (median, max) world error and max pixel error over the points drawn.
fn errors(found: &[(Vec3, Vec3)]) -> (f32, f32, f32, usize) {
    let mut e: Vec<f32> = found.iter().map(|(a, b)| (*a - *b).length()).collect();
    e.sort_by(f32::total_cmp);
    let px = found
        .iter()
        .map(|(a, b)| pixels(*a, *b))
        .fold(0.0, f32::max);
    let median = e.get(e.len() / 2).copied().unwrap_or(f32::NAN);
    (
        median,
        e.last().copied().unwrap_or(f32::NAN),
        px,
        found.len(),
    )
}

#[test]
fn curved_accuracy() {
    let mut worst = std::collections::HashMap::new();
    crate::say!("| segments | technique | map | points | median error (m) | max error (m) | max error (px) |");
    crate::say!("|---|---|---|---|---|---|---|");
    for segments in [16usize, 32, 64] {
        let tris = sphere(segments, 0.5);
        let frame = MapFrame::new(Vec3::ZERO, EYE);
        let exact: Vec<(Vec3, Vec3)> = points()
            .into_iter()
            .filter_map(|p| exact_point(&tris, EYE, p).map(|c| (p, c.image)))
            .collect();
        let row = |name: &str, map: &str, found: Vec<(Vec3, Vec3)>| {
            let (m, x, px, n) = errors(&found);
            crate::say!(
                "| {segments} | {name} | {map} | {n}/{} | {m:.5} | {x:.4} | {px:.2} |",
                exact.len()
            );
            (x, px)
        };
        let interp = exact
            .iter()
            .filter_map(|(p, e)| {
                let c = interpolated_image(&tris, EYE, *p)?;
                c.reflects(INSIDE_MARGIN).then_some((c.image, *e))
            })
            .collect();
        let (_, ipx) = row("interpolated", "-", interp);
        worst.insert((segments, "interpolated", 0), ipx);
        for size in [64u32, 256, 1024] {
            let near = ExplosionMap::build(&tris, EYE, &frame, 0.5f32 * 3f32.sqrt(), size);
            let far = ExplosionMap::build(&tris, EYE, &frame, 8.0, size);
            let found = exact
                .iter()
                .filter_map(|(p, e)| {
                    let c = explosion_image(&tris, EYE, &frame, [&near, &far], *p)?;
                    c.reflects(EXPLOSION_MARGIN).then_some((c.image, *e))
                })
                .collect();
            let (_, px) = row("explosion", &format!("{size}²"), found);
            worst.insert((segments, "explosion", size), px);
        }
    }
    // The smooth techniques converge with the tessellation: at 64 segments
    // both place every vertex within a pixel of the exact image (0.74 px
    // measured), at 16 segments within 21 px.
    assert!(worst[&(64, "interpolated", 0)] < 1.0, "{worst:?}");
    assert!(worst[&(64, "explosion", 256)] < 1.0, "{worst:?}");
    assert!(worst[&(16, "explosion", 256)] > worst[&(64, "explosion", 256)]);
}
