//! `mirage::render_compare`: the figures it returns are those of its own two
//! images, and it leaves the validation layer silent.

mod common;

use mirage::compare;
use mirage::render_compare::render_and_compare;

#[test]
fn the_returned_metrics_are_those_of_the_returned_images() {
    let Some(ctx) = common::gpu() else {
        return;
    };
    let counts = ctx.validation();
    let mut scene = mirage::Scene::load(std::path::Path::new(concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/scenes/floor_mirror.toml"
    )))
    .unwrap();
    scene.set_size(96, 54).unwrap();
    let c = render_and_compare(ctx, &scene, false).unwrap();
    for image in [&c.image, &c.reference, &c.heatmap] {
        assert_eq!(image.dimensions(), (96, 54));
    }
    assert_eq!(c.metrics, compare::compare(&c.reference, &c.image).unwrap());
    assert_eq!(
        c.heatmap.as_raw(),
        compare::heatmap(&c.reference, &c.image).unwrap().as_raw()
    );
    // The two images differ (a rasterizer is not a ray tracer), so equal
    // metrics above are not two copies of one image compared with itself.
    assert!(
        c.metrics.flip_mean > 0.0 && c.metrics.flip_mean < 0.01,
        "{}",
        c.metrics
    );
    assert_eq!((counts.errors(), counts.warnings()), (0, 0));
}
