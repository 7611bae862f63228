//! `mirage diff` and `--bless` on capture runs made here, without a GPU: a
//! run is a directory of PNGs and the `index.json` a capture would write,
//! failures included, so every case of the diff can be set up exactly.

use std::path::{Path, PathBuf};
use std::process::Command;

use mirage::capture::index::{Entry, Failure, Index};

fn mirage(dir: &Path, args: &[&str]) -> std::process::Output {
    Command::new(env!("CARGO_BIN_EXE_mirage"))
        .current_dir(dir)
        .args(args)
        .output()
        .expect("mirage runs")
}

fn stdout(o: &std::process::Output) -> String {
    String::from_utf8_lossy(&o.stdout).into_owned()
}

fn text(o: &std::process::Output) -> String {
    format!("{}{}", stdout(o), String::from_utf8_lossy(&o.stderr))
}

/// A solid `w`×`h` image of grey `shade`.
fn png(path: &Path, (w, h): (u32, u32), shade: u8) {
    image::RgbImage::from_pixel(w, h, image::Rgb([shade, shade, shade]))
        .save(path)
        .unwrap();
}

/// The index entry a capture of `name` at `w`×`h` would have.
fn entry(name: &str, (w, h): (u32, u32)) -> Entry {
    Entry {
        name: name.into(),
        scene: "s.toml".into(),
        scene_digest: "0".repeat(64),
        reflect: None,
        refract: None,
        bounces: 1,
        width: w,
        height: h,
        camera: "scene".into(),
        render_ms: 1.0,
        hash: String::new(),
        inputs: String::new(),
        max_flip: None,
        mirage: "test".into(),
        driver: "test driver".into(),
    }
}

/// The names of a run of seven images, as `sets/ci.toml` gives.
fn seven() -> Vec<String> {
    (0..7).map(|i| format!("img{i}.png")).collect()
}

/// Writes capture run `dir`: `images` (name, grey shade) at 16×9, with an
/// index listing them and `failed` as failed captures.
fn run(dir: &Path, images: &[(&str, u8)], failed: &[&str]) -> PathBuf {
    std::fs::create_dir_all(dir).unwrap();
    let mut index = Index {
        set: "set.toml".into(),
        ..Index::default()
    };
    for (name, shade) in images {
        png(&dir.join(name), (16, 9), *shade);
        index.captures.push(entry(name, (16, 9)));
    }
    for name in failed {
        index.failures.push(Failure {
            name: (*name).into(),
            error: "Vulkan error ERROR_DEVICE_LOST in waiting for a frame".into(),
        });
    }
    index.save(&dir.join("index.json")).unwrap();
    dir.to_path_buf()
}

/// A base of seven images and a run in which five of them failed to
/// capture (as `MIRAGE_TEST_FAULT=lost:N` makes them).
fn base_and_failed_run(ws: &Path) {
    let names = seven();
    let all: Vec<(&str, u8)> = names.iter().map(|n| (n.as_str(), 100)).collect();
    run(&ws.join("base"), &all, &[]);
    let failed: Vec<&str> = names[2..].iter().map(String::as_str).collect();
    run(&ws.join("failrun"), &all[..2], &failed);
}

/// A failed capture is reported once, as FAILED: it was also listed as
/// MISSING, and the JUnit file had 12 test cases for 7 images.
#[test]
fn a_failed_capture_is_reported_once() {
    let ws = tempfile::tempdir().unwrap();
    base_and_failed_run(ws.path());
    let o = mirage(
        ws.path(),
        &["diff", "base", "failrun", "--junit", "rep/fail.xml"],
    );
    assert_eq!(o.status.code(), Some(1), "{}", text(&o));
    let out = stdout(&o);
    assert!(!out.contains("MISSING"), "{out}");
    for name in &seven()[2..] {
        let lines = out.lines().filter(|l| l.contains(name.as_str())).count();
        assert_eq!(lines, 1, "{name} once: {out}");
        assert!(
            out.contains(&format!("FAILED {name}: Vulkan error")),
            "{out}"
        );
    }
    assert!(out.contains("0 missing"), "{out}");
    assert!(out.contains("5 failed captures"), "{out}");

    let xml = std::fs::read_to_string(ws.path().join("rep/fail.xml")).unwrap();
    let doc = roxmltree::Document::parse(&xml).expect("the JUnit file parses");
    let suite = doc.root_element();
    assert_eq!(suite.attribute("tests"), Some("7"), "{xml}");
    assert_eq!(suite.attribute("failures"), Some("0"), "{xml}");
    assert_eq!(suite.attribute("errors"), Some("5"), "{xml}");
    let mut names: Vec<&str> = suite
        .children()
        .filter(|n| n.has_tag_name("testcase"))
        .filter_map(|n| n.attribute("name"))
        .collect();
    names.sort();
    names.dedup();
    assert_eq!(names.len(), 7, "one test case per image: {xml}");
    let errors: Vec<_> = suite
        .descendants()
        .filter(|n| n.has_tag_name("error"))
        .collect();
    assert_eq!(errors.len(), 5, "{xml}");
    for e in errors {
        assert!(e.attribute("message").is_some(), "{xml}");
        assert!(
            e.text().is_some_and(|t| t.contains("ERROR_DEVICE_LOST")),
            "{xml}"
        );
    }
}

/// In JUnit, a real difference is a `<failure>` with a message and a
/// body, and a pair that cannot be compared an `<error>`.
#[test]
fn junit_tells_failures_from_errors() {
    let ws = tempfile::tempdir().unwrap();
    run(
        &ws.path().join("base"),
        &[("a.png", 10), ("b.png", 10)],
        &[],
    );
    let new = run(
        &ws.path().join("new"),
        &[("a.png", 200), ("b.png", 10)],
        &[],
    );
    std::fs::write(new.join("b.png"), b"\x89PNG truncated").unwrap();
    let o = mirage(ws.path(), &["diff", "base", "new", "--junit", "j.xml"]);
    assert_eq!(o.status.code(), Some(1), "{}", text(&o));
    let xml = std::fs::read_to_string(ws.path().join("j.xml")).unwrap();
    let doc = roxmltree::Document::parse(&xml).expect("the JUnit file parses");
    let suite = doc.root_element();
    assert_eq!(suite.attribute("tests"), Some("2"), "{xml}");
    assert_eq!(suite.attribute("failures"), Some("1"), "{xml}");
    assert_eq!(suite.attribute("errors"), Some("1"), "{xml}");
    let case = |name: &str| {
        suite
            .children()
            .find(|n| n.attribute("name") == Some(name))
            .unwrap()
    };
    let failure = case("a.png")
        .children()
        .find(|n| n.has_tag_name("failure"))
        .expect("a.png fails");
    assert!(
        failure.attribute("message").unwrap().contains("FLIP mean"),
        "{xml}"
    );
    assert!(failure.text().unwrap().contains("a.png"), "{xml}");
    let error = case("b.png")
        .children()
        .find(|n| n.has_tag_name("error"))
        .expect("b.png cannot be compared");
    assert!(
        error.attribute("message").unwrap().contains("cannot"),
        "{xml}"
    );
    // Seconds, as dashboards read them: each case's comparison and their sum.
    let seconds = |n: roxmltree::Node| -> f64 {
        n.attribute("time")
            .and_then(|t| t.parse().ok())
            .unwrap_or_else(|| panic!("a time attribute: {xml}"))
    };
    let (a, b) = (seconds(case("a.png")), seconds(case("b.png")));
    // (Milliseconds are written: 64-pixel images compare in less than one.)
    assert!(a >= 0.0 && b >= 0.0, "{xml}");
    assert!((seconds(suite) - (a + b)).abs() < 0.002, "{xml}");
}

/// Every file under `dir`, name and bytes, by name.
fn files(dir: &Path) -> Vec<(String, Vec<u8>)> {
    let mut v: Vec<_> = std::fs::read_dir(dir)
        .unwrap()
        .flatten()
        .map(|e| {
            (
                e.file_name().to_string_lossy().into_owned(),
                std::fs::read(e.path()).unwrap(),
            )
        })
        .collect();
    v.sort();
    v
}

/// A bless makes the base match the new run: images the new run no longer
/// has leave the base's index and directory (it blessed nothing, and the
/// next diff failed again). Files the index does not list are left alone.
#[test]
fn bless_drops_what_the_new_run_no_longer_has() {
    let ws = tempfile::tempdir().unwrap();
    let names = seven();
    let all: Vec<(&str, u8)> = names.iter().map(|n| (n.as_str(), 100)).collect();
    let base = run(&ws.path().join("base"), &all, &[]);
    std::fs::write(base.join("notes.png"), b"not listed").unwrap();
    run(&ws.path().join("new"), &all[2..], &[]);
    let o = mirage(ws.path(), &["diff", "base", "new", "--bless"]);
    assert_eq!(o.status.code(), Some(0), "{}", text(&o));
    assert!(stdout(&o).contains("blessed 0 image(s)"), "{}", text(&o));
    assert!(
        stdout(&o).contains("removed 2 image(s) the new run no longer has"),
        "{}",
        text(&o)
    );
    let index = Index::load(&base.join("index.json")).unwrap();
    let listed: Vec<&str> = index.captures.iter().map(|e| e.name.as_str()).collect();
    assert_eq!(listed, &names[2..], "the index lists the new run's images");
    for gone in &names[..2] {
        assert!(!base.join(gone).exists(), "{gone} removed");
    }
    assert!(base.join("notes.png").exists(), "an unlisted file is kept");
    let again = mirage(ws.path(), &["diff", "base", "new"]);
    assert_eq!(again.status.code(), Some(0), "{}", text(&again));
}

/// A run with failed captures is not blessed: exit 1, naming them, and the
/// base byte for byte as it was (it exited 0 having blessed nothing).
#[test]
fn a_run_with_failed_captures_is_not_blessed() {
    let ws = tempfile::tempdir().unwrap();
    base_and_failed_run(ws.path());
    let before = files(&ws.path().join("base"));
    let o = mirage(ws.path(), &["diff", "base", "failrun", "--bless"]);
    assert_eq!(o.status.code(), Some(1), "{}", text(&o));
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(err.contains("5 failed capture(s)"), "{err}");
    assert!(
        err.contains("img2.png") && err.contains("img6.png"),
        "{err}"
    );
    assert!(err.contains("nothing was blessed"), "{err}");
    assert_eq!(
        files(&ws.path().join("base")),
        before,
        "the base is untouched"
    );
}

/// A contact sheet an earlier diff left in a directory without an index is
/// not one of its images, whatever it is called now, and a bless does not
/// copy it into the base (it was `EXTRA sheet.png` unless the same
/// `--sheet` was given again). Sheets carry a `mirage:output` text chunk.
#[test]
fn an_earlier_sheet_is_not_an_image_of_the_run() {
    let ws = tempfile::tempdir().unwrap();
    for (dir, shade) in [("pa", 0), ("pb", 9)] {
        std::fs::create_dir(ws.path().join(dir)).unwrap();
        png(&ws.path().join(dir).join("x.png"), (8, 8), shade);
    }
    let first = mirage(ws.path(), &["diff", "pa", "pb", "--sheet", "pb/sheet.png"]);
    assert_eq!(first.status.code(), Some(1), "{}", text(&first));
    let sheet = ws.path().join("pb/sheet.png");
    let chunks = mirage::capture::png_text::read(&std::fs::read(&sheet).unwrap()).unwrap();
    assert!(
        chunks
            .iter()
            .any(|(k, v)| k == "mirage:output" && v == "contact sheet"),
        "{chunks:?}"
    );
    std::fs::copy(&sheet, ws.path().join("pb/renamed.png")).unwrap();
    let again = mirage(ws.path(), &["diff", "pa", "pb"]);
    assert_eq!(again.status.code(), Some(1), "{}", text(&again));
    assert!(!stdout(&again).contains("EXTRA"), "{}", text(&again));
    assert!(stdout(&again).contains("1 compared"), "{}", text(&again));
    let bless = mirage(ws.path(), &["diff", "pa", "pb", "--bless"]);
    assert_eq!(bless.status.code(), Some(0), "{}", text(&bless));
    let names: Vec<String> = files(&ws.path().join("pa"))
        .into_iter()
        .map(|f| f.0)
        .collect();
    assert_eq!(names, ["x.png"], "only the image is blessed");
}

/// Pairs that cannot be compared (sizes differ, a truncated PNG) have a
/// count of their own, not "changed" and "over threshold", and a size
/// mismatch names both files and says which is the base.
#[test]
fn pairs_that_cannot_be_compared_are_counted_apart() {
    let ws = tempfile::tempdir().unwrap();
    let base = run(
        &ws.path().join("base"),
        &[("a.png", 10), ("b.png", 10), ("c.png", 10)],
        &[],
    );
    png(&base.join("a.png"), (80, 45), 10);
    let new = run(
        &ws.path().join("new"),
        &[("a.png", 10), ("b.png", 10), ("c.png", 200)],
        &[],
    );
    png(&new.join("a.png"), (160, 90), 10);
    std::fs::write(new.join("b.png"), b"\x89PNG\r\n\x1a\n truncated").unwrap();
    let o = mirage(ws.path(), &["diff", "base", "new", "--report", "r.html"]);
    assert_eq!(o.status.code(), Some(1), "{}", text(&o));
    let out = stdout(&o);
    assert!(
        out.contains("3 compared, 1 changed, 1 over threshold, 2 cannot be compared"),
        "{out}"
    );
    assert!(
        out.contains("the base's base/a.png is 80x45 but the new run's new/a.png is 160x90"),
        "{out}"
    );
    assert!(
        out.contains("the new run's new/b.png: cannot decode"),
        "{out}"
    );
    let html = std::fs::read_to_string(ws.path().join("r.html")).unwrap();
    assert!(
        html.contains("<td>cannot be compared</td><td>2</td>"),
        "{html}"
    );
}

/// A bless into a base without an index (an empty folder) gives it the new
/// run's index: it copied the PNGs and wrote none, so the base lost its
/// thresholds and metadata.
#[test]
fn a_bless_into_a_base_without_an_index_writes_one() {
    let ws = tempfile::tempdir().unwrap();
    let new = run(&ws.path().join("new"), &[("a.png", 10), ("b.png", 20)], &[]);
    let mut index = Index::load(&new.join("index.json")).unwrap();
    index.captures[0].max_flip = Some(0.25);
    index.save(&new.join("index.json")).unwrap();
    std::fs::create_dir(ws.path().join("fresh")).unwrap();
    let o = mirage(ws.path(), &["diff", "fresh", "new", "--bless"]);
    assert_eq!(o.status.code(), Some(0), "{}", text(&o));
    assert!(stdout(&o).contains("blessed 2 image(s)"), "{}", text(&o));
    let written = Index::load(&ws.path().join("fresh/index.json")).expect("an index");
    assert_eq!(written.captures, index.captures, "the new run's entries");
    assert_eq!(written.set, "set.toml");
    let again = mirage(ws.path(), &["diff", "fresh", "new"]);
    assert_eq!(again.status.code(), Some(0), "{}", text(&again));
}

/// Messages that stand on their own: the last line (on standard error,
/// apart from the image lines) counts what failed instead of pointing
/// "above"; a run that does not exist says so; one shard given twice is
/// named as such (it was "x is in both out/s1 and out/s1").
#[test]
fn diff_messages_say_what_is_wrong() {
    let ws = tempfile::tempdir().unwrap();
    run(
        &ws.path().join("base"),
        &[("a.png", 10), ("b.png", 10), ("c.png", 10)],
        &[],
    );
    run(&ws.path().join("new"), &[("a.png", 10), ("b.png", 99)], &[]);
    let o = mirage(ws.path(), &["diff", "base", "new"]);
    assert_eq!(o.status.code(), Some(1), "{}", text(&o));
    let err = String::from_utf8_lossy(&o.stderr);
    assert_eq!(err.trim(), "error: 2 of 3 images failed the diff");

    let o = mirage(ws.path(), &["diff", "nosuch", "new"]);
    assert_eq!(o.status.code(), Some(2), "{}", text(&o));
    assert!(text(&o).contains("nosuch: does not exist"), "{}", text(&o));

    // Two shards that both hold an image are still told apart from that.
    run(&ws.path().join("new2"), &[("a.png", 10)], &[]);
    let o = mirage(ws.path(), &["diff", "base", "new", "new2"]);
    assert_eq!(o.status.code(), Some(2), "{}", text(&o));
    assert!(text(&o).contains("a.png is in both"), "{}", text(&o));
    // A threshold edited into an index outside FLIP's range is refused,
    // naming the file, the key and the image.
    let odd = ws.path().join("odd");
    run(&odd, &[("a.png", 10)], &[]);
    let mut index = Index::load(&odd.join("index.json")).unwrap();
    index.captures[0].max_flip = Some(-1.0);
    index.save(&odd.join("index.json")).unwrap();
    let o = mirage(ws.path(), &["diff", "base", "odd"]);
    assert_eq!(o.status.code(), Some(2), "{}", text(&o));
    assert!(
        text(&o).contains("captures.max_flip") && text(&o).contains("a.png: -1 is not a FLIP mean"),
        "{}",
        text(&o)
    );
    for twice in [&["new", "new"][..], &["new", "./new/index.json"][..]] {
        let mut args = vec!["diff", "base"];
        args.extend(twice);
        let o = mirage(ws.path(), &args);
        assert_eq!(o.status.code(), Some(2), "{twice:?}: {}", text(&o));
        assert!(
            text(&o).contains("the same run, given twice"),
            "{twice:?}: {}",
            text(&o)
        );
    }
}

/// An image its index lists but that is gone is named as gone, not as an
/// image that "cannot decode"; one wider than mirage makes says its size.
#[test]
fn an_image_that_cannot_be_read_says_why() {
    let ws = tempfile::tempdir().unwrap();
    run(
        &ws.path().join("base"),
        &[("a.png", 10), ("b.png", 10)],
        &[],
    );
    let new = run(&ws.path().join("new"), &[("a.png", 10), ("b.png", 10)], &[]);
    std::fs::remove_file(new.join("a.png")).unwrap();
    image::RgbImage::new(20000, 1)
        .save(new.join("b.png"))
        .unwrap();
    let o = mirage(ws.path(), &["diff", "base", "new"]);
    assert_eq!(o.status.code(), Some(1), "{}", text(&o));
    let out = stdout(&o);
    assert!(
        out.contains("the new run's new/a.png: No such file") && !out.contains("cannot decode"),
        "{out}"
    );
    assert!(
        out.contains("the new run's new/b.png: it is 20000x1; mirage compares images of at most 16384 a side"),
        "{out}"
    );
}

/// `--help` of `diff` and `capture` says what each exit status means (CI
/// steps branch on them).
#[test]
fn help_gives_the_exit_statuses() {
    let ws = tempfile::tempdir().unwrap();
    for command in ["diff", "capture"] {
        let o = mirage(ws.path(), &[command, "--help"]);
        assert_eq!(o.status.code(), Some(0), "{}", text(&o));
        let help = stdout(&o);
        let statuses = help
            .split("Exit status:")
            .nth(1)
            .unwrap_or_else(|| panic!("{help}"));
        for code in ["0  ", "1  ", "2  "] {
            assert!(statuses.contains(code), "{command}: {help}");
        }
    }
}

/// The diff's contact sheet shows every image the diff covers, the failing
/// ones framed in red: a changed pair, a failed capture, a missing and a
/// new image each get a cell, an unchanged pair one without a frame (the
/// sheet held the compared pairs only, without a verdict, and an image
/// that could not be decoded failed the whole sheet).
#[test]
fn the_diff_sheet_shows_every_verdict() {
    let ws = tempfile::tempdir().unwrap();
    let base = run(
        &ws.path().join("base"),
        &[
            ("same.png", 100),
            ("changed.png", 100),
            ("gone.png", 100),
            ("broken.png", 100),
            ("lost.png", 100),
        ],
        &[],
    );
    let new = run(
        &ws.path().join("new"),
        &[
            ("same.png", 100),
            ("changed.png", 200),
            ("added.png", 50),
            ("broken.png", 100),
        ],
        &["lost.png"],
    );
    std::fs::write(new.join("broken.png"), b"not a png").unwrap();
    let sheet = ws.path().join("sheet.png");
    let out = mirage(
        ws.path(),
        &[
            "diff",
            base.to_str().unwrap(),
            new.to_str().unwrap(),
            "--sheet",
            sheet.to_str().unwrap(),
        ],
    );
    assert_eq!(out.status.code(), Some(1), "{}", text(&out));
    let sheet = image::open(&sheet).unwrap().to_rgb8();
    // Four columns of 252-wide cells; six images: two rows.
    let (cw, rows) = (252, 2);
    assert_eq!(sheet.width(), 4 * cw);
    let ch = sheet.height() / rows;
    let framed = |k: u32| {
        let (x, y) = ((k % 4) * cw + 3, (k / 4) * ch + 3);
        *sheet.get_pixel(x, y) == image::Rgb([210, 30, 30])
    };
    // Worst first: broken (cannot be compared), changed; then same; then the
    // failed capture, the missing image and the new one.
    let verdicts: Vec<bool> = (0..6).map(framed).collect();
    assert_eq!(verdicts, [true, true, false, true, true, true], "frames");
}
