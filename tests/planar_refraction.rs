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
    let scene = scene(name);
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
    // close to exact, and far better than no bending.
    assert!(
        virtual_eye.flip_mean <= exact.flip_mean + 0.005,
        "virtual-eye {virtual_eye}"
    );
    assert!(
        virtual_eye.flip_mean * 2.0 < none.flip_mean,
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
