//! The capture set that `docs/capture.md` shows is one a user can copy: it
//! parses, and it asks for the images the page says its matrix makes.

use std::path::Path;

use mirage::capture::set::CaptureSet;
use mirage::Scene;

#[test]
fn the_documented_capture_set_parses_and_makes_its_matrix() {
    let docs = Path::new(env!("CARGO_MANIFEST_DIR")).join("docs");
    let page = std::fs::read_to_string(docs.join("capture.md")).unwrap();
    let start = page.find("```toml\n").expect("docs/capture.md shows a set") + 8;
    let block = &page[start..start + page[start..].find("```").unwrap()];
    // The page's set lives beside it, as far as its relative paths go.
    let set = CaptureSet::parse(block, &docs.join("capture.md"), &docs)
        .unwrap_or_else(|e| panic!("docs/capture.md's capture set: {e}"));
    let counts: Vec<usize> = set
        .scenes
        .iter()
        .enumerate()
        .map(|(i, spec)| spec.captures(i, &Scene::load(&spec.file).unwrap()).len())
        .collect();
    // floor_mirror: 3 techniques × 2 bounces; pool_30: 2 refraction
    // techniques; chrome_sphere: 2 techniques × (1 + 8 orbit + 5 keyframe
    // frames).
    assert_eq!(counts, [6, 2, 28]);
}
