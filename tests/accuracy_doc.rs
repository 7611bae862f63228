//! `docs/accuracy.md` is `mirage accuracy -o docs/accuracy.md` for the
//! scenes in `scenes/`. It is stale when a scene was added, removed or
//! changed (its digest), or when a row's figures moved: every row that
//! renders in under two seconds is measured again here (the slow ones, the
//! showcase's brute-force curved techniques, are covered by their digests
//! and by the goldens).

mod common;

use std::collections::BTreeMap;
use std::path::Path;

use mirage::accuracy::{cells, load, measure_choice, scene_files, Choice};

const REGENERATE: &str =
    "docs/accuracy.md is stale: run `mirage accuracy -o docs/accuracy.md` from the repository";
/// Rows recorded faster than this are measured again.
const CHEAP_MS: f64 = 2000.0;

fn repo() -> &'static Path {
    Path::new(env!("CARGO_MANIFEST_DIR"))
}

#[test]
fn the_accuracy_page_is_up_to_date() {
    let doc = std::fs::read_to_string(repo().join("docs/accuracy.md")).expect(REGENERATE);
    let recorded: BTreeMap<String, String> = doc
        .lines()
        .filter_map(|l| {
            let c: Vec<&str> = l.trim_matches('|').split('|').map(str::trim).collect();
            (c.len() == 2 && c[1].len() == 66).then(|| {
                (
                    c[0].trim_matches('`').to_string(),
                    c[1].trim_matches('`').to_string(),
                )
            })
        })
        .collect();
    let files = scene_files(&repo().join("scenes")).unwrap();
    let current: BTreeMap<String, String> = files
        .iter()
        .map(|p| {
            let name = p.file_stem().unwrap().to_string_lossy().into_owned();
            (name, mirage::Scene::load(p).unwrap().digest)
        })
        .collect();
    assert_eq!(recorded, current, "{REGENERATE}");
    let rows = cells(&doc);
    let Some(ctx) = common::gpu() else {
        return;
    };
    // The figures are this driver's: another one (a discrete GPU, another
    // Mesa) draws other pixels, and only the digests can be checked there.
    if !doc.contains(ctx.driver()) {
        eprintln!(
            "figures not re-measured: the page was made on another driver than {}",
            ctx.driver()
        );
        return;
    }
    let mut measured = 0;
    let mut references = BTreeMap::new();
    for [scene, technique, flip, share, ms] in &rows {
        let ms: f64 = ms.parse().unwrap();
        if ms > CHEAP_MS {
            continue;
        }
        let path = repo()
            .join("scenes")
            .join(format!("{}.toml", scene.trim_matches('`')));
        let s = load(&path, (320, 180)).unwrap();
        let choice = Choice::parse(technique).unwrap_or_else(|| panic!("{technique}"));
        let reference = references
            .entry(scene.clone())
            .or_insert_with(|| mirage::reference::render(&s, false));
        let row = measure_choice(&ctx, &path, &s, reference, choice).unwrap();
        let flip: f32 = flip.parse().unwrap();
        let share: f64 = share.trim_end_matches('%').parse().unwrap();
        // Equal to what was printed, but for the last digit or two of a
        // different CPU's rounding.
        assert!(
            (row.flip - flip).abs() <= 0.0002f32.max(0.02 * flip),
            "{scene} {technique}: FLIP {} now, {flip} in the page. {REGENERATE}",
            row.flip
        );
        assert!(
            (row.over32 * 100.0 - share).abs() <= 0.05,
            "{scene} {technique}: {}% over 32 now, {share}% in the page. {REGENERATE}",
            row.over32 * 100.0
        );
        measured += 1;
    }
    assert!(
        measured * 2 > rows.len(),
        "most rows are measured again ({measured} of {})",
        rows.len()
    );
    assert_eq!(ctx.validation().total(), 0, "validation messages");
}
