//! Golden-image regression tests on lavapipe with validation on. Accuracy
//! against the reference ray tracer is a separate matter (tests/agreement.rs,
//! when the reference exists); these only catch unintended changes.

mod common;

use common::{check_golden, judge, render_validated, test_scene, GOLDEN};

fn golden(name: &str) {
    let scene = test_scene(name);
    if let Some(image) = render_validated(&scene) {
        check_golden(name, &image);
    }
}

#[test]
fn primitive_plane() {
    golden("prim_plane");
}

#[test]
fn primitive_cube() {
    golden("prim_cube");
}

#[test]
fn primitive_sphere() {
    golden("prim_sphere");
}

#[test]
fn primitive_cylinder() {
    golden("prim_cylinder");
}

#[test]
fn primitive_torus() {
    golden("prim_torus");
}

#[test]
fn obj_mesh_with_normals() {
    golden("obj_knot");
}

#[test]
fn obj_mesh_with_mtl_and_computed_normals() {
    golden("obj_gem_mtl");
}

#[test]
fn textured_material() {
    golden("textured");
}

#[test]
fn point_light() {
    golden("light_point");
}

#[test]
fn directional_light() {
    golden("light_directional");
}

#[test]
fn showcase() {
    let mut scene = mirage::Scene::showcase().unwrap();
    scene.set_size(480, 270).unwrap();
    if let Some(image) = render_validated(&scene) {
        check_golden("showcase", &image);
    }
}

/// The harness must notice when one object changes: move the sphere of the
/// point-light scene by 5 cm and the golden check has to fail.
#[test]
fn a_one_object_change_is_caught() {
    let scene = test_scene("light_point");
    let mut moved = scene.clone();
    let sphere = moved
        .objects
        .iter_mut()
        .find(|o| o.mesh.positions.len() > 100)
        .expect("the scene has a sphere");
    for p in &mut sphere.mesh.positions {
        p.x += 0.05;
    }
    let (Some(before), Some(after)) = (render_validated(&scene), render_validated(&moved)) else {
        return;
    };
    assert!(
        judge(&before, &before, GOLDEN).is_ok(),
        "an image must match itself"
    );
    let verdict = judge(&before, &after, GOLDEN);
    assert!(
        verdict.is_err(),
        "moving one object by 5 cm went unnoticed: {verdict:?}"
    );
}
