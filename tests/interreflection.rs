//! Interreflection between planar mirrors (the stencil recursion), against
//! the reference ray tracer at the same bounce counts.

mod common;

use std::path::Path;

use common::{check_golden, gpu};
use image::RgbImage;
use mirage::compare::compare;
use mirage::reference::Reference;
use mirage::render::FrameStats;
use mirage::scene::Files;
use mirage::{Renderer, Scene};

const SCENES: [&str; 3] = ["facing_mirrors", "angled_mirrors", "corner_mirrors"];

fn scene(name: &str, bounces: u32) -> Scene {
    let path = Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("scenes")
        .join(format!("{name}.toml"));
    let mut scene = Scene::load(&path).unwrap_or_else(|e| panic!("{e}"));
    scene.set_size(320, 180).unwrap();
    scene.render.bounces = bounces;
    scene
}

/// The showcase with its two mirrors and its water, the glass ball made an
/// ordinary object (its technique does not exist yet) so that the mirrors
/// are what is measured.
fn showcase(bounces: u32) -> Scene {
    let mut scene = Scene::showcase().unwrap();
    scene.set_size(320, 180).unwrap();
    scene.render.bounces = bounces;
    for o in &mut scene.objects {
        o.refract = o.refract.filter(|r| r.technique.is_planar());
    }
    scene
}

/// Renders validated; returns the image and what the frame drew.
fn render(scene: &Scene) -> Option<(RgbImage, FrameStats)> {
    let ctx = gpu()?;
    let counts = ctx.validation();
    let result = {
        let mut renderer = Renderer::with_context(ctx, scene).unwrap();
        let image = renderer.render().unwrap_or_else(|e| panic!("{e}"));
        (image, renderer.last_frame_stats().clone())
    };
    assert_eq!(counts.total(), 0, "validation messages");
    Some(result)
}

fn accuracy(name: &str, make: impl Fn(u32) -> Scene) {
    let mut failures = Vec::new();
    for bounces in [1, 2, 3, 5] {
        let scene = make(bounces);
        let Some((image, stats)) = render(&scene) else {
            return;
        };
        let m = compare(&mirage::reference::render(&scene, false), &image).unwrap();
        eprintln!("{name} bounces {bounces}: paths {:?}; {m}", stats.paths);
        if !(m.flip_mean <= 0.03 && m.over[2] < 0.01) {
            failures.push(format!("bounces {bounces}: {m}"));
        }
        check_golden(&format!("{name}-bounces{bounces}"), &image);
    }
    assert!(failures.is_empty(), "{name}: {}", failures.join("; "));
}

#[test]
fn facing_mirrors_match_the_reference() {
    accuracy("facing_mirrors", |b| scene("facing_mirrors", b));
}

#[test]
fn mirrors_at_60_degrees_match_the_reference() {
    accuracy("angled_mirrors", |b| scene("angled_mirrors", b));
}

#[test]
fn a_three_mirror_corner_matches_the_reference() {
    accuracy("corner_mirrors", |b| scene("corner_mirrors", b));
}

#[test]
fn the_showcase_mirrors_see_each_other() {
    accuracy("showcase_mirrors", showcase);
}

/// From N to N + 1 bounces only pixels whose eye path makes more than N mirror
/// reflections in a row (by the reference's own ray) may change.
#[test]
fn one_more_bounce_changes_only_the_next_regions() {
    for name in SCENES {
        for n in 1..=3 {
            let (lower, higher) = (scene(name, n), scene(name, n + 1));
            let (Some((a, _)), Some((b, _))) = (render(&lower), render(&higher)) else {
                return;
            };
            let reference = Reference::new(&lower);
            let (mut outside_changed, mut inside_changed, mut outside, mut inside) =
                (0u32, 0u32, 0u32, 0u32);
            for (x, y, pa) in a.enumerate_pixels() {
                let changed = (0..3).any(|c| pa[c].abs_diff(b.get_pixel(x, y)[c]) > 1);
                if reference.mirror_depth(x, y, n + 1) > n {
                    inside += 1;
                    inside_changed += u32::from(changed);
                } else {
                    outside += 1;
                    outside_changed += u32::from(changed);
                }
            }
            eprintln!("{name} {n} -> {}: {inside_changed} changed inside, {outside_changed} of {outside} outside", n + 1);
            // Mirror outlines are sampled the same way by both renderers, but a
            // handful of edge pixels may round differently.
            assert!(
                outside_changed as f64 <= 0.0005 * outside as f64,
                "{name} {n} -> {}: {outside_changed} pixels changed outside",
                n + 1
            );
            // Where some path makes more than N reflections, the extra bounce must
            // show (a corner or a 60° wedge allows only three).
            if inside > 100 {
                assert!(
                    inside_changed > inside / 2,
                    "{name} {n} -> {}: the extra bounce changed too little",
                    n + 1
                );
            }
        }
    }
}

/// The recorded path tree is the one the mirrors in view imply: between two
/// facing mirrors, with only the front one in the camera's view, one path per
/// depth; in a corner reflector each path meets each mirror at most once
/// (3, then 3 × 2, then 3 × 2 × 1); in a 60° wedge at most three reflections.
/// Draw calls follow: each region draws its objects once, less the mirrors it
/// excludes, and each mirror in it costs three more (mark, reset, surface).
/// Objects outside a region's view volume cost no draw.
#[test]
fn the_recorded_paths_match_the_mirrors_in_view() {
    for bounces in 1..=5u32 {
        let Some((_, stats)) = render(&scene("facing_mirrors", bounces)) else {
            return;
        };
        assert_eq!(
            stats.paths,
            vec![1; bounces as usize],
            "facing mirrors at bounces {bounces}"
        );
        // 5 objects. The top region hides the front mirror (its child) and
        // draws no object outside the camera's view (the back mirror behind
        // it, the ring below it): floor and ball. The ones between draw the
        // floor, ball and ring (both mirrors are their portals); the last
        // region hides only the mirror it looks through.
        let expected = (2 + 3) + (bounces - 1) * (3 + 3) + 4;
        assert_eq!(stats.draws, expected, "draw calls at bounces {bounces}");
    }
    let (_, corner) = render(&scene("corner_mirrors", 5)).unwrap();
    assert_eq!(corner.paths, vec![3, 6, 6]);
    let (_, wedge) = render(&scene("angled_mirrors", 5)).unwrap();
    assert_eq!(wedge.paths, vec![2, 2, 2]);
}

#[test]
fn too_many_paths_are_refused_with_a_clear_error() {
    // Six mirrors facing into a box see each other endlessly: up to
    // 6 × 5^(k-1) paths at depth k, more than the limit well within the 15
    // portals a path may have (16 segments, as in the reference).
    let mut text = String::from(
        "[render]\nwidth = 64\nheight = 36\nbounces = 40\n[camera]\neye = [0.0, 0.5, 0.0]\ntarget = [0.0, 0.5, -1.0]\nfov_y = 90.0\n",
    );
    for angle in [0.0f32, 90.0, 180.0, 270.0] {
        let (s, c) = angle.to_radians().sin_cos();
        text += &format!(
            "[[object]]\nprimitive = \"plane\"\ntranslate = [{:.4}, 0.5, {:.4}]\nrotate = [90.0, {angle}, 0.0]\nscale = [2.0, 1.0, 1.0]\n[object.reflect]\n",
            -s * 0.6,
            -c * 0.6
        );
    }
    // A mirrored floor and ceiling make it a box: in the square alone the
    // paths whose images miss the mirrors they would be seen in are left
    // out (paths.rs), and it stays under the limit.
    for (y, tilt) in [(0.0f32, 0.0f32), (1.0, 180.0)] {
        text += &format!(
            "[[object]]\nprimitive = \"plane\"\ntranslate = [0.0, {y}, 0.0]\nrotate = [{tilt}, 0.0, 0.0]\nscale = [1.2, 1.0, 1.2]\n[object.reflect]\n"
        );
    }
    let scene = Scene::from_toml(&text, Path::new("square.toml"), Files::disk(".")).unwrap();
    let Some(ctx) = gpu() else { return };
    let mut renderer = Renderer::with_context(ctx, &scene).unwrap();
    let err = renderer.render().unwrap_err().to_string();
    assert!(
        err.contains("mirror paths")
            && err.contains("lower the bounces")
            && err.contains("square.toml")
            && err.contains("render.bounces"),
        "names the file and the key: {err}"
    );
    assert!(
        renderer.set_bounces(200).is_err(),
        "beyond the stencil's 7 bits"
    );
    renderer.set_bounces(3).unwrap();
    renderer.render().unwrap();
    let paths = &renderer.last_frame_stats().paths;
    assert_eq!(
        (paths.len(), paths[0]),
        (3, 5),
        "all five mirrors ahead in view, three levels: {paths:?}"
    );
}
