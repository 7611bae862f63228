//! Planar refraction: `virtual-eye` and `exact` on the pool (from above, 30°,
//! 10° and under water) and the aquarium, measured against the reference ray
//! tracer and against no bending at all; Snell's window; goldens.

mod common;

use std::path::Path;

use common::{check_golden, gpu};
use image::RgbImage;
use mirage::compare::{compare, Metrics};
use mirage::render::MirrorCorrections;
use mirage::scene::RefractTechnique;
use mirage::{Renderer, Scene};

fn scene(name: &str) -> Scene {
    let path = Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("scenes")
        .join(format!("{name}.toml"));
    let mut scene = Scene::load(&path).unwrap_or_else(|e| panic!("{e}"));
    scene.set_size(320, 180).unwrap();
    // Closed refractors (the showcase's glass ball) have no technique yet:
    // ordinary objects in both renderers, so the water is what is measured.
    for o in &mut scene.objects {
        o.refract = o.refract.filter(|r| r.technique.is_planar());
    }
    scene
}

/// Renders `scene` with every planar refractor drawn by `technique`,
/// bending (or not), validated.
fn render(scene: &Scene, technique: RefractTechnique, bending: bool) -> Option<RgbImage> {
    let ctx = gpu()?;
    let counts = ctx.validation();
    let image = {
        let mut renderer = Renderer::with_context(ctx, scene).unwrap();
        renderer.set_planar_refraction(technique);
        renderer.set_mirror_corrections(MirrorCorrections {
            refraction_bending: bending,
            ..Default::default()
        });
        renderer.render().unwrap()
    };
    assert_eq!(counts.total(), 0, "validation messages with {technique}");
    Some(image)
}

/// The three images of one scene against its reference: (none, virtual-eye, exact).
fn measure(name: &str) -> Option<[Metrics; 3]> {
    let mut scene = scene(name);
    // Refraction alone is measured here: curved reflectors (the showcase's
    // chrome knot, whose error tests/curved_reflectors.rs measures) are
    // drawn as ordinary geometry, in the reference too.
    for o in &mut scene.objects {
        if o.reflect.is_some_and(|r| r.plane.is_none()) {
            o.reflect = None;
        }
    }
    let reference = mirage::reference::render(&scene, false);
    let none = render(&scene, RefractTechnique::VirtualEye, false)?;
    let virtual_eye = render(&scene, RefractTechnique::VirtualEye, true)?;
    let exact = render(&scene, RefractTechnique::Exact, true)?;
    check_golden(&format!("{name}-virtual-eye"), &virtual_eye);
    check_golden(&format!("{name}-exact"), &exact);
    let m = [&none, &virtual_eye, &exact].map(|i| compare(&reference, i).unwrap());
    eprintln!(
        "{name}: none {}\n{name}: virtual-eye {}\n{name}: exact {}",
        m[0], m[1], m[2]
    );
    Some(m)
}

/// The bounds of the issue: `exact` ≤ 0.01 FLIP from above and from below;
/// `virtual-eye`, an approximation, at least as good as no bending.
fn check(name: &str) {
    let Some([none, virtual_eye, exact]) = measure(name) else {
        return;
    };
    assert!(exact.flip_mean <= 0.01, "{name}: exact {exact}");
    assert!(
        virtual_eye.flip_mean <= none.flip_mean,
        "{name}: virtual-eye {virtual_eye} is worse than no bending {none}"
    );
}

#[test]
fn pool_from_straight_above() {
    let Some([none, virtual_eye, exact]) = measure("pool_above") else {
        return;
    };
    assert!(exact.flip_mean <= 0.01, "exact {exact}");
    // Straight above, the virtual eye is the apparent-depth construction:
    // within the bound exact meets, and a tenth of no bending's error.
    assert!(virtual_eye.flip_mean <= 0.01, "virtual-eye {virtual_eye}");
    assert!(
        virtual_eye.flip_mean * 10.0 < none.flip_mean,
        "no bending {none}"
    );
}

#[test]
fn pool_from_30_degrees() {
    check("pool_30");
}

#[test]
fn pool_from_10_degrees() {
    check("pool_10");
}

#[test]
fn pool_from_under_water() {
    check("pool_under");
}

#[test]
fn aquarium() {
    check("aquarium");
}

#[test]
fn showcase_water_basin() {
    check("showcase");
}

/// An eye under a wide water surface looking straight up: the sky shows
/// inside Snell's window, total internal reflection of a dark floor beyond.
const SNELL: &str = r#"
[render]
width = 161
height = 161
background = [0.9, 0.9, 0.9]
ambient = [0.2, 0.2, 0.2]
bounces = 1

[camera]
eye = [0.0, -1.0, 0.0]
target = [0.0, 0.0, 0.0]
up = [0.0, 0.0, -1.0]
fov_y = 120.0

[[light]]
type = "directional"
direction = [0.0, -1.0, 0.0]
intensity = 0.1

[materials.water]
diffuse = [0.0, 0.0, 0.0]
transmittance = [1.0, 1.0, 1.0]
ior = 1.33

[materials.floor]
diffuse = [0.1, 0.1, 0.1]

[[object]]
name = "water"
primitive = "plane"
material = "water"
scale = 60.0
[object.refract]

[[object]]
name = "floor"
primitive = "plane"
material = "floor"
translate = [0.0, -4.0, 0.0]
scale = 60.0
"#;

/// Columns of the middle row where brightness crosses 0.5 (left and right edge).
fn window_edges(image: &RgbImage) -> (u32, u32) {
    let y = image.height() / 2;
    let bright: Vec<bool> = (0..image.width())
        .map(|x| image.get_pixel(x, y)[0] > 128)
        .collect();
    let first = bright.iter().position(|&b| b).unwrap_or(0) as u32;
    let last = bright.iter().rposition(|&b| b).unwrap_or(0) as u32;
    (first, last)
}

#[test]
fn snells_window_has_the_critical_angle() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("snell.toml");
    std::fs::write(&path, SNELL).unwrap();
    let scene = Scene::load(&path).unwrap();
    // Where asin(1/n) puts the window's edge: the pixels whose eye ray meets
    // the surface at less than the critical angle.
    let critical = (1.0f32 / 1.33).asin();
    let (w, h) = (scene.render.width, scene.render.height);
    let inside: Vec<u32> = (0..w)
        .filter(|&x| {
            let d = scene
                .camera
                .ray_direction(x as f32 + 0.5, h as f32 / 2.0, w, h);
            d.y.clamp(-1.0, 1.0).acos() < critical
        })
        .collect();
    let analytic = (inside[0], *inside.last().unwrap());
    let reference = window_edges(&mirage::reference::render(&scene, false));
    eprintln!("window edges: analytic {analytic:?}, reference {reference:?}");
    assert!(reference.0.abs_diff(analytic.0) <= 1 && reference.1.abs_diff(analytic.1) <= 1);
    for technique in [RefractTechnique::VirtualEye, RefractTechnique::Exact] {
        let Some(image) = render(&scene, technique, true) else {
            return;
        };
        let edges = window_edges(&image);
        eprintln!("window edges: {technique} {edges:?}");
        assert!(
            edges.0.abs_diff(reference.0) <= 1 && edges.1.abs_diff(reference.1) <= 1,
            "{technique}: window edges {edges:?}, reference {reference:?}"
        );
    }
}

/// `exact` moves vertices, not edges: without subdivision the pool's floor
/// (two triangles) and walls stay flat where the truth bends. The default
/// `render.max_edge` must measurably beat no subdivision.
#[test]
fn exact_needs_subdivided_geometry() {
    let fine = scene("pool_30");
    let mut coarse = fine.clone();
    coarse.render.max_edge = Some(1000.0);
    let reference = mirage::reference::render(&fine, false);
    let Some(fine_image) = render(&fine, RefractTechnique::Exact, true) else {
        return;
    };
    let coarse_image = render(&coarse, RefractTechnique::Exact, true).unwrap();
    let (f, c) = (
        compare(&reference, &fine_image).unwrap(),
        compare(&reference, &coarse_image).unwrap(),
    );
    eprintln!("pool_30 exact: subdivided {f}\npool_30 exact: not subdivided {c}");
    assert!(
        c.flip_mean > 4.0 * f.flip_mean,
        "subdivision should matter: {f} vs {c}"
    );
}

/// `virtual-eye` is exact for the central ray's incidence only; its error
/// grows as the view gets more oblique, because the incidence across the
/// water spreads and f = tan θ2 / tan θ1 varies faster with it. The table
/// in docs/refraction.md comes from this test's output.
#[test]
fn virtual_eye_error_by_viewing_angle() {
    let base = scene("pool_30");
    let mut rows = Vec::new();
    for elevation in [90.0f32, 75.0, 60.0, 45.0, 30.0, 20.0, 10.0] {
        let mut scene = base.clone();
        let e = elevation.to_radians();
        // 4.2 from the pool's centre; straight above, "up" is -z.
        scene.camera.eye = glam::Vec3::new(0.0, 4.2 * e.sin(), 4.2 * e.cos());
        scene.camera.target = glam::Vec3::ZERO;
        scene.camera.up = if elevation > 89.0 {
            -glam::Vec3::Z
        } else {
            glam::Vec3::Y
        };
        let reference = mirage::reference::render(&scene, false);
        let Some(none) = render(&scene, RefractTechnique::VirtualEye, false) else {
            return;
        };
        let flip = |i: &RgbImage| compare(&reference, i).unwrap().flip_mean;
        let ve = flip(&render(&scene, RefractTechnique::VirtualEye, true).unwrap());
        let exact = flip(&render(&scene, RefractTechnique::Exact, true).unwrap());
        let none = flip(&none);
        rows.push(format!(
            "| {elevation:.0}° | {none:.4} | {ve:.4} | {exact:.4} |"
        ));
        assert!(exact <= 0.01, "{elevation}°: exact {exact}");
        assert!(
            ve <= none,
            "{elevation}°: virtual-eye {ve} worse than no bending {none}"
        );
    }
    eprintln!(
        "| elevation | no bending | virtual-eye | exact |\n|---|---|---|---|\n{}",
        rows.join("\n")
    );
}

/// What the viewer's panel does: change a refractor's technique and ior
/// between frames. The next frame shows it; changing back restores the image.
#[test]
fn refractor_technique_and_ior_change_between_frames() {
    let scene = scene("pool_30");
    let Some(ctx) = gpu() else {
        return;
    };
    let counts = ctx.validation();
    {
        let mut renderer = Renderer::with_context(ctx, &scene).unwrap();
        let [(water, technique, ior)] = renderer.refractors()[..] else {
            panic!(
                "pool_30 has one planar refractor: {:?}",
                renderer.refractors()
            );
        };
        assert_eq!((technique, ior), (RefractTechnique::Exact, 1.33));
        let first = renderer.render().unwrap();
        renderer.set_refractor(water, RefractTechnique::Exact, 2.0);
        let denser = renderer.render().unwrap();
        renderer.set_refractor(water, RefractTechnique::VirtualEye, 1.33);
        let virtual_eye = renderer.render().unwrap();
        renderer.set_refractor(water, RefractTechnique::Exact, 1.33);
        let again = renderer.render().unwrap();
        assert_eq!(first, again, "changing back restores the frame");
        for (what, other) in [("ior 2.0", &denser), ("virtual-eye", &virtual_eye)] {
            let changed = Metrics::fraction_over(&first, other, 8);
            assert!(
                changed > 0.01,
                "{what} changed only {:.3}% of pixels",
                changed * 100.0
            );
        }
    }
    assert_eq!(counts.total(), 0, "validation messages");
}

/// Total internal reflection counts no bounce (the scene format): an eye
/// under a water plane without Fresnel sees, beyond Snell's window, the
/// mirrored ray with the `transmittance` weight, at every `bounces` — at 0
/// too. The rasterizer drew that term as the reflection, which uses a bounce:
/// nothing there at bounces = 0 (FLIP 0.40 exact, 0.43 virtual-eye, 61 % of
/// the pixels off) and the mirror in it one level short at 1 (0.28, 0.30).
/// The bottom 20 rows are left out: they see the mirror wall directly, and
/// in it the water from below, which a refractor seen through another
/// portal draws with a constant weight and no total internal reflection
/// (docs/refraction.md).
#[test]
fn total_internal_reflection_uses_no_bounce() {
    let path =
        Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/scenes/pool_under_no_fresnel.toml");
    let mut scene = Scene::load(&path).unwrap_or_else(|e| panic!("{e}"));
    let top = |image: &RgbImage| image::imageops::crop_imm(image, 0, 0, 320, 160).to_image();
    for bounces in [0, 1, 2] {
        scene.set_bounces(bounces).unwrap();
        let reference = top(&mirage::reference::render(&scene, false));
        for (technique, bound) in [
            (RefractTechnique::Exact, 0.01),
            (RefractTechnique::VirtualEye, 0.03),
        ] {
            let Some(image) = render(&scene, technique, true) else {
                return;
            };
            let m = compare(&reference, &top(&image)).unwrap();
            eprintln!("pool_under_no_fresnel bounces {bounces} {technique}: {m}");
            assert!(m.flip_mean <= bound, "bounces {bounces}, {technique}: {m}");
        }
    }
}
