//! Without reflectors or refractors, the rasterizer and the reference ray
//! tracer implement the same equation for the same rays, so they must agree
//! except at silhouettes and in texture-filter rounding.

mod common;

use common::{render_validated, test_scene};
use mirage::compare::{compare, Metrics};

/// Bounds from the issue: FLIP mean at most 0.01, under 1% of pixels over 8/255.
const MAX_FLIP: f32 = 0.01;
const MAX_OVER_8: f64 = 0.01;

fn agree(name: &str) -> Option<Metrics> {
    let scene = test_scene(name);
    assert!(
        scene.optical_objects().next().is_none(),
        "{name} must have no reflectors or refractors"
    );
    let raster = render_validated(&scene)?;
    let reference = mirage::reference::render(&scene, false);
    let m = compare(&reference, &raster).unwrap();
    eprintln!("{name}: {m}");
    assert!(
        m.flip_mean <= MAX_FLIP && m.over[1] < MAX_OVER_8,
        "{name}: rasterizer and reference disagree: {m}"
    );
    Some(m)
}

#[test]
fn primitives_agree() {
    for name in [
        "prim_plane",
        "prim_cube",
        "prim_sphere",
        "prim_cylinder",
        "prim_torus",
    ] {
        agree(name);
    }
}

#[test]
fn obj_meshes_agree() {
    agree("obj_knot");
    agree("obj_gem_mtl");
}

#[test]
fn textured_material_agrees() {
    agree("textured");
}

#[test]
fn both_light_types_agree() {
    agree("light_point");
    agree("light_directional");
}

/// The shaders' light loop has the scene's light count built into the
/// pipelines: every one of nine lights must count, and none at all must work.
#[test]
fn any_number_of_lights_agrees() {
    agree("many_lights");
    agree("no_lights");
}
