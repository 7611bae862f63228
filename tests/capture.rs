//! `mirage capture` and `mirage diff`: reproducible captures, reruns that
//! render only what changed, diffs that find exactly what changed, exit
//! codes, the JUnit file and bad capture sets.

mod common;

use std::path::{Path, PathBuf};
use std::process::Command;

use common::{gpu, pngs};

const SCENES: &str = concat!(env!("CARGO_MANIFEST_DIR"), "/scenes");

fn mirage(args: &[&str]) -> std::process::Output {
    Command::new(env!("CARGO_BIN_EXE_mirage"))
        .args(args)
        .env("MIRAGE_VALIDATION", "1")
        .output()
        .expect("mirage runs")
}

fn text(o: &std::process::Output) -> String {
    format!(
        "{}{}",
        String::from_utf8_lossy(&o.stdout),
        String::from_utf8_lossy(&o.stderr)
    )
}

/// A directory with copies of `floor_mirror` and `two_mirrors` (their own
/// files, so a test can edit them) and a capture set over them.
fn workspace() -> tempfile::TempDir {
    let dir = tempfile::tempdir().unwrap();
    for s in ["floor_mirror", "two_mirrors"] {
        let text = std::fs::read_to_string(Path::new(SCENES).join(format!("{s}.toml"))).unwrap();
        // Their textures and meshes stay where they are.
        let text = text.replace("\"textures/", &format!("\"{SCENES}/textures/"));
        std::fs::write(dir.path().join(format!("{s}.toml")), text).unwrap();
    }
    std::fs::write(
        dir.path().join("set.toml"),
        r#"
[defaults]
sizes = ["96x54"]
max_flip = 0.001

[[scene]]
file = "floor_mirror.toml"
reflect = ["stencil", "texture"]
bounces = [1, 2]

[[scene]]
file = "two_mirrors.toml"
cameras = ["scene", { orbit = 2 }]
"#,
    )
    .unwrap();
    dir
}

fn capture(ws: &Path, out: &str, extra: &[&str]) -> std::process::Output {
    let set = ws.join("set.toml");
    let out = ws.join(out);
    let mut args = vec![
        "capture",
        set.to_str().unwrap(),
        "-o",
        out.to_str().unwrap(),
    ];
    args.extend(extra);
    mirage(&args)
}

/// Capture set `set` (in the workspace, over its scenes) is refused with
/// exit 2 before anything is written, saying each of `says`.
fn set_is_refused(ws: &Path, set: &str, says: &[&str]) {
    std::fs::write(ws.join("set.toml"), set).unwrap();
    let out = capture(ws, "a", &[]);
    let t = text(&out);
    assert_eq!(out.status.code(), Some(2), "{set}: {t}");
    for needle in says {
        assert!(t.contains(needle), "{set}: says {needle:?}: {t}");
    }
    assert!(!ws.join("a/index.json").exists(), "{set}: nothing written");
}

fn mtimes(dir: &Path) -> Vec<(String, std::time::SystemTime)> {
    let mut v: Vec<_> = std::fs::read_dir(dir)
        .unwrap()
        .flatten()
        .filter(|e| e.file_name().to_string_lossy().ends_with(".png"))
        .map(|e| {
            (
                e.file_name().to_string_lossy().into_owned(),
                e.metadata().unwrap().modified().unwrap(),
            )
        })
        .collect();
    v.sort();
    v
}

/// A workspace with two runs of its set, `base` and `new`, between which
/// only the `texture` captures changed (a smaller texture-mirror image).
fn base_and_new_runs() -> tempfile::TempDir {
    let ws = workspace();
    let base = capture(ws.path(), "base", &[]);
    assert!(base.status.success(), "{}", text(&base));
    let scene = ws.path().join("floor_mirror.toml");
    let edited = std::fs::read_to_string(&scene).unwrap().replace(
        "technique = \"stencil\"",
        "technique = \"stencil\"\nresolution = 24",
    );
    std::fs::write(&scene, edited).unwrap();
    let new = capture(ws.path(), "new", &[]);
    assert!(new.status.success(), "{}", text(&new));
    ws
}

#[test]
fn captures_are_reproducible_and_reruns_render_only_what_changed() {
    if gpu().is_none() {
        return;
    }
    let ws = workspace();
    // One frame at a time, then two in flight (each capture recorded while
    // the one before is on the GPU): the same bytes.
    let first = capture(ws.path(), "a", &["--jobs", "2", "--frames-in-flight", "1"]);
    assert!(first.status.success(), "{}", text(&first));
    assert!(
        text(&first).contains("7 rendered, 0 up to date"),
        "{}",
        text(&first)
    );
    let second = capture(ws.path(), "b", &["--jobs", "1", "--frames-in-flight", "2"]);
    assert!(second.status.success(), "{}", text(&second));
    let (a, b) = (pngs(&ws.path().join("a")), pngs(&ws.path().join("b")));
    let names: Vec<&str> = a.iter().map(|(n, _)| n.as_str()).collect();
    assert_eq!(
        names,
        [
            "floor_mirror-stencil-b1-96x54.png",
            "floor_mirror-stencil-b2-96x54.png",
            "floor_mirror-texture-b1-96x54.png",
            "floor_mirror-texture-b2-96x54.png",
            "two_mirrors-96x54-orbit2-000.png",
            "two_mirrors-96x54-orbit2-001.png",
            "two_mirrors-96x54.png",
        ],
        "stable names"
    );
    assert_eq!(a, b, "the same set captures the same bytes");

    // A rerun with nothing changed renders nothing and touches no image.
    let before = mtimes(&ws.path().join("a"));
    let rerun = capture(ws.path(), "a", &[]);
    assert!(
        text(&rerun).contains("0 rendered, 7 up to date"),
        "{}",
        text(&rerun)
    );
    assert_eq!(mtimes(&ws.path().join("a")), before);

    // Changing one scene re-renders only its captures.
    let scene = ws.path().join("two_mirrors.toml");
    let edited =
        std::fs::read_to_string(&scene)
            .unwrap()
            .replacen("fov_y", "fov_y = 41.0\n# was", 1);
    std::fs::write(&scene, edited).unwrap();
    let after_edit = capture(ws.path(), "a", &[]);
    assert!(after_edit.status.success(), "{}", text(&after_edit));
    assert!(
        text(&after_edit).contains("3 rendered, 4 up to date"),
        "{}",
        text(&after_edit)
    );
}

#[test]
fn a_capture_matches_a_plain_render_and_carries_its_metadata() {
    if gpu().is_none() {
        return;
    }
    let ws = workspace();
    let sheet = ws.path().join("sheet.png");
    let out = capture(ws.path(), "a", &["--sheet", sheet.to_str().unwrap()]);
    assert!(out.status.success(), "{}", text(&out));
    // A contact sheet of the 7 captures: 4 columns, 2 rows of cells.
    let sheet = image::open(&sheet).unwrap();
    assert_eq!(sheet.width(), 4 * 252);
    assert!(sheet.height() > 2 * 135, "{}", sheet.height());
    // Renderer reuse (size, bounces, camera set on a kept renderer) gives
    // the pixels of a fresh `mirage render`.
    let plain = ws.path().join("plain.png");
    let scene = ws.path().join("floor_mirror.toml");
    let r = mirage(&[
        "render",
        scene.to_str().unwrap(),
        "--size",
        "96x54",
        "--reflect",
        "texture",
        "--bounces",
        "2",
        "-o",
        plain.to_str().unwrap(),
    ]);
    assert!(r.status.success(), "{}", text(&r));
    let captured = ws.path().join("a/floor_mirror-texture-b2-96x54.png");
    let (a, b) = (
        image::open(&plain).unwrap().to_rgb8(),
        image::open(&captured).unwrap().to_rgb8(),
    );
    assert!(a == b, "capture and plain render differ");
    // The same after a change of size on the kept renderer: a set whose
    // second size is captured by the renderer that drew the first.
    std::fs::write(
        ws.path().join("sizes.toml"),
        "[[scene]]\nfile = \"floor_mirror.toml\"\nreflect = [\"texture\"]\nbounces = [2]\nsizes = [\"96x54\", \"64x36\"]\n",
    )
    .unwrap();
    let (sizes, resized) = (ws.path().join("sizes.toml"), ws.path().join("resized"));
    let o = mirage(&[
        "capture",
        sizes.to_str().unwrap(),
        "-o",
        resized.to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", text(&o));
    let small = ws.path().join("small.png");
    let r = mirage(&[
        "render",
        scene.to_str().unwrap(),
        "--size",
        "64x36",
        "--reflect",
        "texture",
        "--bounces",
        "2",
        "-o",
        small.to_str().unwrap(),
    ]);
    assert!(r.status.success(), "{}", text(&r));
    let (a, b) = (
        image::open(&small).unwrap().to_rgb8(),
        image::open(resized.join("floor_mirror-texture-b2-64x36.png"))
            .unwrap()
            .to_rgb8(),
    );
    assert!(a == b, "a resized kept renderer and a plain render differ");
    let chunks = mirage::capture::png_text::read(&std::fs::read(&captured).unwrap()).unwrap();
    let get = |k: &str| {
        chunks
            .iter()
            .find(|(key, _)| key == k)
            .map(|(_, v)| v.clone())
    };
    assert_eq!(get("mirage:reflect").as_deref(), Some("texture"));
    assert_eq!(get("mirage:bounces").as_deref(), Some("2"));
    assert!(get("mirage:driver").is_some_and(|d| !d.is_empty()));
    assert!(get("mirage:scene-digest").is_some_and(|d| d.len() == 64));
    assert!(get("Software").is_some_and(|s| s.starts_with("mirage ")));
}

#[test]
fn shards_split_the_set_and_diff_takes_them_as_one() {
    if gpu().is_none() {
        return;
    }
    let ws = workspace();
    let whole = capture(ws.path(), "whole", &[]);
    assert!(whole.status.success(), "{}", text(&whole));
    let mut seen = Vec::new();
    for k in 1..=3 {
        let shard = format!("{k}/3");
        let out = capture(ws.path(), &format!("s{k}"), &["--shard", &shard]);
        assert!(out.status.success(), "{}", text(&out));
        seen.extend(pngs(&ws.path().join(format!("s{k}"))));
    }
    seen.sort();
    assert_eq!(
        seen,
        pngs(&ws.path().join("whole")),
        "shards are disjoint and cover the set"
    );
    let whole = ws.path().join("whole");
    let shards: Vec<PathBuf> = (1..=3)
        .map(|k| ws.path().join(format!("s{k}/index.json")))
        .collect();
    let mut args = vec!["diff", whole.to_str().unwrap()];
    args.extend(shards.iter().map(|p| p.to_str().unwrap()));
    let d = mirage(&args);
    assert!(d.status.success(), "{}", text(&d));
    assert!(text(&d).contains("7 compared, 0 changed"), "{}", text(&d));
}

#[test]
fn diff_finds_exactly_what_changed_worst_first() {
    if gpu().is_none() {
        return;
    }
    let ws = base_and_new_runs();
    let (base, newdir) = (ws.path().join("base"), ws.path().join("new"));
    let report = ws.path().join("report.html");
    let junit = ws.path().join("junit.xml");
    let d = mirage(&[
        "diff",
        base.to_str().unwrap(),
        newdir.to_str().unwrap(),
        "--report",
        report.to_str().unwrap(),
        "--junit",
        junit.to_str().unwrap(),
    ]);
    assert_eq!(
        d.status.code(),
        Some(1),
        "over the set's max_flip: {}",
        text(&d)
    );
    let out = text(&d);
    let failing: Vec<&str> = out.lines().filter(|l| l.starts_with("FAIL")).collect();
    assert_eq!(failing.len(), 2, "{out}");
    assert!(failing.iter().all(|l| l.contains("-texture-")), "{out}");
    // Worst first: the failing rows lead, in falling FLIP.
    let flips: Vec<f32> = out
        .lines()
        .filter_map(|l| l.split("FLIP ").nth(1))
        .filter_map(|l| l.split(' ').next()?.parse().ok())
        .collect();
    assert!(flips.windows(2).all(|w| w[0] >= w[1]), "{flips:?}");
    assert!(out.lines().next().unwrap().starts_with("FAIL"), "{out}");

    let xml = std::fs::read_to_string(&junit).unwrap();
    let doc = roxmltree::Document::parse(&xml).expect("the JUnit file parses");
    let suite = doc.root_element();
    assert_eq!(suite.attribute("tests"), Some("7"));
    assert_eq!(suite.attribute("failures"), Some("2"));
    let html = std::fs::read_to_string(&report).unwrap();
    assert_eq!(html.matches("<section class=\"fail\"").count(), 2);
    assert!(
        !html.contains("http://") && !html.contains("https://"),
        "no network needed"
    );

    // A looser threshold passes; --bless makes the base the new run.
    let loose = mirage(&[
        "diff",
        base.to_str().unwrap(),
        newdir.to_str().unwrap(),
        "--max-flip",
        "0.5",
    ]);
    assert_eq!(loose.status.code(), Some(0), "{}", text(&loose));
    let bless = mirage(&[
        "diff",
        base.to_str().unwrap(),
        newdir.to_str().unwrap(),
        "--bless",
    ]);
    assert!(bless.status.success(), "{}", text(&bless));
    assert!(
        text(&bless).contains("blessed 2 image(s)"),
        "{}",
        text(&bless)
    );
    let again = mirage(&["diff", base.to_str().unwrap(), newdir.to_str().unwrap()]);
    assert_eq!(again.status.code(), Some(0), "{}", text(&again));

    // Missing and extra images fail, and are named.
    std::fs::remove_file(newdir.join("two_mirrors-96x54.png")).unwrap();
    let idx = newdir.join("index.json");
    let mut index = mirage::capture::index::Index::load(&idx).unwrap();
    index.captures.retain(|e| e.name != "two_mirrors-96x54.png");
    let mut extra = index.captures[0].clone();
    extra.name = "extra.png".into();
    std::fs::copy(
        newdir.join(&index.captures[0].name),
        newdir.join("extra.png"),
    )
    .unwrap();
    index.captures.push(extra);
    index.save(&idx).unwrap();
    let d = mirage(&["diff", base.to_str().unwrap(), newdir.to_str().unwrap()]);
    assert_eq!(d.status.code(), Some(1), "{}", text(&d));
    assert!(
        text(&d).contains("MISSING two_mirrors-96x54.png"),
        "{}",
        text(&d)
    );
    assert!(text(&d).contains("EXTRA extra.png"), "{}", text(&d));
}

#[test]
fn bad_capture_sets_are_refused_with_their_key() {
    let dir = tempfile::tempdir().unwrap();
    let floor = format!("{SCENES}/floor_mirror.toml");
    let cases = [
        (
            "unknown scene",
            "[[scene]]\nfile = \"nope.toml\"\n".to_string(),
            "scene[0].file",
        ),
        (
            "unknown technique",
            format!("[[scene]]\nfile = \"{floor}\"\nreflect = [\"shiny\"]\n"),
            "scene[0].reflect",
        ),
        (
            "empty matrix",
            format!("[[scene]]\nfile = \"{floor}\"\nbounces = []\n"),
            "scene[0].bounces",
        ),
        (
            "no scene",
            "[defaults]\nsizes = [\"8x8\"]\n".to_string(),
            "scene",
        ),
        (
            "bad camera",
            format!("[[scene]]\nfile = \"{floor}\"\ncameras = [{{ orbit = 0 }}]\n"),
            "scene[0].cameras[0]",
        ),
        (
            "unknown key",
            format!("[[scene]]\nfile = \"{floor}\"\nsize = [\"8x8\"]\n"),
            "size",
        ),
        (
            "bad default",
            format!("[defaults]\nreflect = [\"shiny\"]\n[[scene]]\nfile = \"{floor}\"\n"),
            "set.toml: defaults.reflect:",
        ),
        (
            "a directory as the scene",
            format!("[[scene]]\nfile = \"{SCENES}\"\n"),
            "is not a regular file",
        ),
        (
            "one frame along two keyframes",
            format!(
                "[[scene]]\nfile = \"{floor}\"\ncameras = [{{ frames = 1, keyframes = [{{ eye = [0, 1, 5], target = [0, 0, 0] }}, {{ eye = [1, 1, 5], target = [0, 0, 0] }}] }}]\n"
            ),
            "shows only the first of its 2 keyframes",
        ),
    ];
    for (what, set, key) in cases {
        let path = dir.path().join("set.toml");
        std::fs::write(&path, set).unwrap();
        let out = dir.path().join("out");
        let o = mirage(&[
            "capture",
            path.to_str().unwrap(),
            "-o",
            out.to_str().unwrap(),
        ]);
        assert_eq!(o.status.code(), Some(2), "{what}: {}", text(&o));
        assert!(text(&o).contains(key), "{what}: {}", text(&o));
        assert!(text(&o).contains("set.toml"), "{what}: {}", text(&o));
        assert!(!out.join("index.json").exists(), "{what}: nothing written");
    }
    // An output directory that is a file.
    let path = dir.path().join("set.toml");
    std::fs::write(&path, format!("[[scene]]\nfile = \"{floor}\"\n")).unwrap();
    let file = dir.path().join("a-file");
    std::fs::write(&file, "x").unwrap();
    let o = mirage(&[
        "capture",
        path.to_str().unwrap(),
        "-o",
        file.to_str().unwrap(),
    ]);
    assert_eq!(o.status.code(), Some(2), "{}", text(&o));
    assert!(text(&o).contains("is not a directory"), "{}", text(&o));
    // An index.json that is not a file: refused before anything renders
    // (it was found only when the index was written, after every image).
    let out = dir.path().join("odd");
    std::fs::create_dir_all(out.join("index.json")).unwrap();
    let o = mirage(&[
        "capture",
        path.to_str().unwrap(),
        "-o",
        out.to_str().unwrap(),
    ]);
    assert_eq!(o.status.code(), Some(2), "{}", text(&o));
    assert!(
        text(&o).contains("index.json: is not a regular file"),
        "{}",
        text(&o)
    );
    assert_eq!(
        std::fs::read_dir(&out).unwrap().count(),
        1,
        "no image written"
    );
}

/// The browser to open the report in: Debian's `chromium` (`.ci/run`
/// installs it). Missing: skipped locally, a failure under `CI`.
fn browser() -> Option<&'static str> {
    for b in ["chromium", "chromium-browser"] {
        if Command::new(b)
            .arg("--version")
            .output()
            .is_ok_and(|o| o.status.success())
        {
            return Some(b);
        }
    }
    assert!(
        std::env::var_os("CI").is_none(),
        "no chromium to open the HTML report in"
    );
    eprintln!("SKIPPED: no chromium (under CI this fails)");
    None
}

/// The DOM of `page` after its scripts ran, as headless chromium sees it
/// (no network: the page must carry everything).
fn dom(browser: &str, page: &Path, hash: &str) -> String {
    let profile = tempfile::tempdir().unwrap();
    let url = format!("file://{}{hash}", page.display());
    let out = Command::new(browser)
        .args([
            "--headless",
            "--no-sandbox",
            "--disable-gpu",
            "--disable-dev-shm-usage",
            "--no-first-run",
            "--virtual-time-budget=5000",
        ])
        .arg(format!("--user-data-dir={}", profile.path().display()))
        .args(["--dump-dom", &url])
        .output()
        .expect("chromium runs");
    assert!(out.status.success(), "{}", text(&out));
    String::from_utf8_lossy(&out.stdout).into_owned()
}

#[test]
fn the_report_opens_in_a_browser_and_its_toggle_switches() {
    if gpu().is_none() {
        return;
    }
    let Some(browser) = browser() else {
        return;
    };
    let ws = base_and_new_runs();
    let report = ws.path().join("report.html");
    let (base, new) = (ws.path().join("base"), ws.path().join("new"));
    let d = mirage(&[
        "diff",
        base.to_str().unwrap(),
        new.to_str().unwrap(),
        "--report",
        report.to_str().unwrap(),
    ]);
    assert_eq!(d.status.code(), Some(1), "{}", text(&d));
    let pairs = 7;
    let images = pairs * 3; // base, new, heatmap
    let page = dom(browser, &report, "");
    assert_eq!(
        page.matches("data-loaded=\"yes\"").count(),
        images,
        "every image loads"
    );
    assert_eq!(page.matches("data-showing=\"new\"").count(), pairs);
    let toggled = dom(browser, &report, "#toggle");
    assert_eq!(toggled.matches("data-loaded=\"yes\"").count(), images);
    assert_eq!(
        toggled.matches("data-showing=\"base\"").count(),
        pairs,
        "the toggle shows the base"
    );
    assert!(toggled.contains("showing base"), "the button says so");
}

/// A scene that does not load fails its own captures only: the others are
/// written and indexed, the failure is listed, and the exit status is 1.
#[test]
fn one_failing_capture_does_not_lose_the_others() {
    if gpu().is_none() {
        return;
    }
    let ws = workspace();
    std::fs::write(ws.path().join("broken.toml"), "[camera]\neye = [0, 1, 5]\n").unwrap();
    let set = ws.path().join("set.toml");
    let text_before = std::fs::read_to_string(&set).unwrap();
    std::fs::write(
        &set,
        format!("{text_before}\n[[scene]]\nfile = \"broken.toml\"\n"),
    )
    .unwrap();
    let out = capture(ws.path(), "a", &[]);
    assert_eq!(out.status.code(), Some(1), "{}", text(&out));
    assert!(
        text(&out).contains("7 rendered, 0 up to date, 1 failed"),
        "{}",
        text(&out)
    );
    assert!(text(&out).contains("broken.toml"), "{}", text(&out));
    assert_eq!(
        text(&out).matches("broken.toml").count(),
        1,
        "the file is named once: {}",
        text(&out)
    );
    assert_eq!(pngs(&ws.path().join("a")).len(), 7);
    let index = mirage::capture::index::Index::load(&ws.path().join("a/index.json")).unwrap();
    assert_eq!(index.captures.len(), 7);
    assert_eq!(index.failures.len(), 1);
    assert!(
        index.failures[0].error.contains("target"),
        "{:?}",
        index.failures
    );
}

/// Two matrix entries that would give one file name are refused (exit 2)
/// before anything is written, instead of overwriting each other.
#[test]
fn captures_that_would_share_a_name_are_refused() {
    if gpu().is_none() {
        return;
    }
    let ws = workspace();
    set_is_refused(
        ws.path(),
        "[[scene]]\nfile = \"two_mirrors.toml\"\nsizes = [\"32x18\"]\ncameras = [{ orbit = 2 }, { orbit = 2 }]\n",
        &["scene[0]", "orbit2-000"],
    );
}

/// A keyframe path's frames are checked as a scene's camera is: each bad
/// one is refused (exit 2) naming the set, the path and the frame, before
/// anything is written (they rendered blank images, exit 0).
#[test]
fn keyframe_cameras_are_checked_like_a_scenes_camera() {
    // Checked before any device is opened: no GPU needed.
    let ws = workspace();
    let cases = [
        // Eye and target swap: the middle frame has them at one point.
        (
            "{ keyframes = [{ eye = [0, 1, 3], target = [0, 1, -3] }, { eye = [0, 1, -3], target = [0, 1, 3] }], frames = 3 }",
            "camera.target equals camera.eye",
        ),
        (
            "{ keyframes = [{ eye = [0, 5, 0], target = [0, 0, 0] }], frames = 1 }",
            "camera.up is parallel",
        ),
        (
            "{ keyframes = [{ eye = [0, 1, 3], target = [0, 1, 0], fov_y = 1e-7 }], frames = 1 }",
            "camera.fov_y",
        ),
        (
            "{ keyframes = [{ eye = [0, 1, 3e6], target = [0, 1, 0] }], frames = 1 }",
            "camera.eye",
        ),
    ];
    for (path, why) in cases {
        set_is_refused(
            ws.path(),
            &format!(
                "[[scene]]\nfile = \"two_mirrors.toml\"\nsizes = [\"32x18\"]\ncameras = [{path}]\n"
            ),
            &[
                "set.toml",
                "scene[0].cameras[0]: the frame of",
                "keyframes[0]",
                why,
            ],
        );
    }
}

/// `diff`'s and `capture`'s outputs may not replace what they read or
/// wrote: a report onto the base's index, a JUnit file or a contact sheet
/// onto a capture, a capture onto its own scene's texture. Shards that
/// share an image, two empty runs, and a bless the base's index could not
/// record are refused too; each exits 2 and leaves every file as it was.
#[test]
fn diff_and_capture_never_replace_their_own_files() {
    if gpu().is_none() {
        return;
    }
    let ws = base_and_new_runs();
    let (base, new) = (ws.path().join("base"), ws.path().join("new"));
    let image = "floor_mirror-stencil-b1-96x54.png";
    let before = |p: &Path| std::fs::read(p).unwrap();
    let (index_bytes, image_bytes) = (before(&base.join("index.json")), before(&new.join(image)));
    let refused = |args: &[&str], says: &str| {
        let o = mirage(args);
        assert_eq!(o.status.code(), Some(2), "{args:?}: {}", text(&o));
        assert!(text(&o).contains(says), "{args:?}: {}", text(&o));
    };
    let (b, n) = (base.to_str().unwrap(), new.to_str().unwrap());
    let through = format!("{n}/../base/index.json");
    refused(
        &["diff", b, n, "--report", &through],
        "which this command reads or writes",
    );
    let onto_image = format!("{n}/{image}");
    refused(
        &["diff", b, n, "--junit", &onto_image],
        "which this command reads or writes",
    );
    refused(
        &["diff", b, n, "--sheet", &onto_image],
        "which this command reads or writes",
    );
    assert_eq!(before(&base.join("index.json")), index_bytes);
    assert_eq!(before(&new.join(image)), image_bytes);
    // One shard given twice.
    refused(&["diff", b, n, n], "the same run, given twice");
    // Two empty runs.
    let (e1, e2) = (ws.path().join("e1"), ws.path().join("e2"));
    std::fs::create_dir(&e1).unwrap();
    std::fs::create_dir(&e2).unwrap();
    refused(
        &["diff", e1.to_str().unwrap(), e2.to_str().unwrap()],
        "no images in either run",
    );
    // A new run without an index cannot be blessed into a base with one.
    let loose = ws.path().join("loose");
    std::fs::create_dir(&loose).unwrap();
    std::fs::copy(new.join(image), loose.join("extra.png")).unwrap();
    refused(
        &["diff", b, loose.to_str().unwrap(), "--bless"],
        "no index entry",
    );
    assert!(!base.join("extra.png").exists());
    assert_eq!(before(&base.join("index.json")), index_bytes);
    // capture --sheet onto one of its own captures (known from the set).
    let sheet = format!("{}/{image}", ws.path().join("again").display());
    let o = capture(ws.path(), "again", &["--sheet", &sheet]);
    assert_eq!(o.status.code(), Some(2), "{}", text(&o));
    assert!(
        text(&o).contains("contact sheet would replace"),
        "{}",
        text(&o)
    );
    assert!(
        !ws.path().join("again").exists(),
        "refused before anything is rendered or made"
    );
    // A capture named like a texture its scene reads.
    std::fs::copy(new.join(image), ws.path().join("tex-32x18.png")).unwrap();
    std::fs::write(
        ws.path().join("t.toml"),
        "[camera]\neye = [0, 1, 3]\ntarget = [0, 0, 0]\n[materials.t]\ntexture = \"tex-32x18.png\"\n\
         [[object]]\nprimitive = \"cube\"\nmaterial = \"t\"\n",
    )
    .unwrap();
    std::fs::write(
        ws.path().join("set.toml"),
        "[[scene]]\nfile = \"tex.toml\"\nsizes = [\"32x18\"]\n",
    )
    .unwrap();
    std::fs::rename(ws.path().join("t.toml"), ws.path().join("tex.toml")).unwrap();
    let texture = before(&ws.path().join("tex-32x18.png"));
    let o = capture(ws.path(), ".", &[]);
    assert_eq!(o.status.code(), Some(2), "{}", text(&o));
    assert!(
        text(&o).contains("which this command reads or writes"),
        "{}",
        text(&o)
    );
    assert_eq!(before(&ws.path().join("tex-32x18.png")), texture);
}

/// Image names are unique across the whole set, not only within a scene.
#[test]
fn captures_of_two_scenes_that_would_share_a_name_are_refused() {
    // Checked before any device is opened: no GPU needed.
    let ws = workspace();
    std::fs::copy(
        ws.path().join("two_mirrors.toml"),
        ws.path().join("two_mirrors-b0.toml"),
    )
    .unwrap();
    set_is_refused(
        ws.path(),
        "[defaults]\nsizes = [\"32x18\"]\n[[scene]]\nfile = \"two_mirrors.toml\"\nbounces = [0]\n\
         [[scene]]\nfile = \"two_mirrors-b0.toml\"\n",
        &["two_mirrors-b0-32x18.png", "scene[0] makes it too"],
    );
}

/// A technique that fits no object of its scene is refused, as `--reflect`
/// is, instead of capturing the scene's own image under its name.
#[test]
fn a_technique_that_fits_no_object_of_its_scene_is_refused() {
    // Checked before any device is opened: no GPU needed.
    let ws = workspace();
    for (key, value) in [("reflect", "envmap"), ("refract", "exact")] {
        set_is_refused(
            ws.path(),
            &format!("[[scene]]\nfile = \"floor_mirror.toml\"\nsizes = [\"32x18\"]\n{key} = [\"{value}\"]\n"),
            &[&format!("scene[0].{key}"), "for it to apply to"],
        );
    }
    // From [defaults], the error names it, and the scene that takes it.
    set_is_refused(
        ws.path(),
        "[defaults]\nreflect = [\"envmap\"]\n[[scene]]\nfile = \"floor_mirror.toml\"\nsizes = [\"32x18\"]\n",
        &["defaults.reflect", "scene[0] takes it"],
    );
}

/// A diff re-run in the same place finds its own earlier contact sheet in
/// a compared directory that has no index: that is not an image to
/// compare, and the re-run gives what the first run gave.
#[test]
fn a_diff_rerun_ignores_its_own_earlier_sheet() {
    let dir = tempfile::tempdir().unwrap();
    let (a, b) = (dir.path().join("a"), dir.path().join("b"));
    std::fs::create_dir(&a).unwrap();
    std::fs::create_dir(&b).unwrap();
    image::RgbImage::from_pixel(8, 8, image::Rgb([0, 0, 0]))
        .save(a.join("x.png"))
        .unwrap();
    image::RgbImage::from_pixel(8, 8, image::Rgb([9, 0, 0]))
        .save(b.join("x.png"))
        .unwrap();
    let sheet = b.join("sheet.png");
    let args = [
        "diff",
        a.to_str().unwrap(),
        b.to_str().unwrap(),
        "--sheet",
        sheet.to_str().unwrap(),
    ];
    let first = mirage(&args);
    assert!(sheet.exists(), "{}", text(&first));
    let again = mirage(&args);
    assert_eq!(again.status.code(), first.status.code(), "{}", text(&again));
    assert!(!text(&again).contains("sheet.png is"), "{}", text(&again));
}

/// A capture directory whose index.json cannot be read is rendered again
/// whole, as before, but with one warning naming the file (it re-rendered
/// everything silently).
#[test]
fn a_corrupt_index_is_named_once_and_everything_rerendered() {
    if gpu().is_none() {
        return;
    }
    let ws = workspace();
    std::fs::write(
        ws.path().join("set.toml"),
        "[[scene]]\nfile = \"two_mirrors.toml\"\nsizes = [\"32x18\"]\n",
    )
    .unwrap();
    std::fs::create_dir(ws.path().join("a")).unwrap();
    std::fs::write(ws.path().join("a/index.json"), "{ not json").unwrap();
    let out = capture(ws.path(), "a", &[]);
    assert!(out.status.success(), "{}", text(&out));
    let err = String::from_utf8_lossy(&out.stderr);
    let warned: Vec<&str> = err.lines().filter(|l| l.contains("index.json")).collect();
    assert_eq!(warned.len(), 1, "{err}");
    assert!(warned[0].contains("rendered again"), "{err}");
    assert!(
        text(&out).contains("1 rendered, 0 up to date"),
        "{}",
        text(&out)
    );
    mirage::capture::index::Index::load(&ws.path().join("a/index.json")).expect("rewritten");
}

/// A run into a directory replaces the run before it: the images that one
/// made and this one does not (a scene taken out of the set, another
/// shard) are removed and named, so that a directory uploaded or diffed
/// without its index holds the set as it is. What the old index did not
/// list, or a listed image changed since, is the user's and stays. A
/// `--validate` run that kept images says it did not validate them.
#[test]
fn a_rerun_removes_the_images_the_set_no_longer_makes() {
    if gpu().is_none() {
        return;
    }
    let ws = workspace();
    let first = capture(ws.path(), "out", &[]);
    assert!(first.status.success(), "{}", text(&first));
    let out = ws.path().join("out");
    let names = |dir: &Path| -> Vec<String> { pngs(dir).into_iter().map(|(n, _)| n).collect() };
    let before = names(&out);
    let two_mirrors: Vec<&String> = before
        .iter()
        .filter(|n| n.starts_with("two_mirrors"))
        .collect();
    assert_eq!(two_mirrors.len(), 3, "{before:?}");
    // The user's own file, and one of the run's changed by hand.
    std::fs::write(out.join("notes.png"), b"mine").unwrap();
    std::fs::write(out.join(two_mirrors[0]), b"edited").unwrap();
    let set = std::fs::read_to_string(ws.path().join("set.toml")).unwrap();
    let cut = set.find("[[scene]]\nfile = \"two_mirrors.toml\"").unwrap();
    std::fs::write(ws.path().join("set.toml"), &set[..cut]).unwrap();
    let second = capture(ws.path(), "out", &[]);
    assert!(second.status.success(), "{}", text(&second));
    assert!(
        text(&second).contains("removed 2 image(s) of the earlier run"),
        "{}",
        text(&second)
    );
    let mut kept: Vec<String> = before
        .iter()
        .filter(|n| !n.starts_with("two_mirrors"))
        .cloned()
        .collect();
    kept.push(two_mirrors[0].clone());
    kept.push("notes.png".into());
    kept.sort();
    assert_eq!(names(&out), kept);
    // Nothing to render: --validate says it validated none of the images.
    let third = capture(ws.path(), "out", &["--validate"]);
    assert!(third.status.success(), "{}", text(&third));
    assert!(
        text(&third)
            .contains("--validate checked the 0 image(s) rendered; the 4 up to date were kept"),
        "{}",
        text(&third)
    );
}
