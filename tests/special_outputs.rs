//! An output path that names a FIFO (or a device, or a socket) is refused,
//! never replaced by a regular file: outputs are renamed into place, and as
//! root that would have replaced even `/dev/null`. Nor may an output be
//! one of the command's own inputs.

use std::os::unix::fs::FileTypeExt;
use std::path::Path;
use std::process::Command;

fn mirage() -> Command {
    Command::new(env!("CARGO_BIN_EXE_mirage"))
}

fn golden(name: &str) -> String {
    format!("{}/tests/golden/{name}.png", env!("CARGO_MANIFEST_DIR"))
}

fn fifo(path: &Path) {
    let made = Command::new("mkfifo").arg(path).status().unwrap();
    assert!(made.success(), "mkfifo {}", path.display());
}

/// `mirage compare A B --heatmap TARGET`.
fn heatmap_onto(a: &str, b: &str, target: &Path) -> std::process::Output {
    mirage()
        .args(["compare", a, b, "--heatmap"])
        .arg(target)
        .output()
        .unwrap()
}

fn assert_refused_and_kept(out: std::process::Output, target: &Path) {
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(2), "{stderr}");
    assert!(stderr.contains("is not a regular file"), "{stderr}");
    let kind = std::fs::symlink_metadata(target).unwrap().file_type();
    assert!(kind.is_fifo(), "{} is still a FIFO", target.display());
}

#[test]
fn a_heatmap_onto_a_fifo_is_refused_before_comparing() {
    let dir = tempfile::tempdir().unwrap();
    let target = dir.path().join("heat.png");
    fifo(&target);
    let a = golden("light_point");
    assert_refused_and_kept(heatmap_onto(&a, &a, &target), &target);
}

#[test]
fn diff_reports_onto_a_fifo_are_refused() {
    let dir = tempfile::tempdir().unwrap();
    for (run, image) in [("base", "light_point"), ("new", "light_directional")] {
        std::fs::create_dir(dir.path().join(run)).unwrap();
        std::fs::copy(golden(image), dir.path().join(run).join("x.png")).unwrap();
    }
    for flag in ["--junit", "--report"] {
        let target = dir.path().join(format!("out{flag}"));
        fifo(&target);
        let out = mirage()
            .current_dir(dir.path())
            .args(["diff", "base", "new", flag])
            .arg(&target)
            .output()
            .unwrap();
        assert_refused_and_kept(out, &target);
    }
}

fn assert_input_kept(out: std::process::Output, input: &Path, bytes: &[u8]) {
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(2), "{stderr}");
    assert!(
        stderr.contains("which this command reads or writes"),
        "{stderr}"
    );
    assert_eq!(
        std::fs::read(input).unwrap(),
        bytes,
        "{} kept",
        input.display()
    );
}

/// `compare a b --heatmap a` replaced `a` with the heatmap; by any name of
/// the same file it is now refused before anything is compared.
#[test]
fn a_heatmap_onto_an_input_image_is_refused() {
    let dir = tempfile::tempdir().unwrap();
    let (a, b) = (dir.path().join("a.png"), dir.path().join("b.png"));
    std::fs::copy(golden("light_point"), &a).unwrap();
    std::fs::copy(golden("light_directional"), &b).unwrap();
    std::fs::create_dir(dir.path().join("sub")).unwrap();
    std::fs::hard_link(&b, dir.path().join("b-too.png")).unwrap();
    let bytes_b = std::fs::read(&b).unwrap();
    for (heatmap, input) in [("a.png", &a), ("sub/../b.png", &b), ("b-too.png", &b)] {
        let bytes = std::fs::read(input).unwrap();
        let out = mirage()
            .current_dir(dir.path())
            .args(["compare", "a.png", "b.png", "--heatmap", heatmap])
            .output()
            .unwrap();
        assert_input_kept(out, input, &bytes);
    }
    assert_eq!(std::fs::read(&b).unwrap(), bytes_b);
}

/// `render -o` (and `reference -o`, and `render --compare`'s images beside
/// it) naming a texture the scene reads is refused before rendering.
#[test]
fn an_image_onto_the_scenes_texture_is_refused() {
    let dir = tempfile::tempdir().unwrap();
    let texture = dir.path().join("tex-flip.png");
    std::fs::copy(golden("light_point"), &texture).unwrap();
    std::fs::write(
        dir.path().join("s.toml"),
        "[camera]\neye = [0, 1, 3]\ntarget = [0, 0, 0]\n\
         [materials.t]\ntexture = \"tex-flip.png\"\n\
         [[object]]\nprimitive = \"cube\"\nmaterial = \"t\"\n",
    )
    .unwrap();
    let bytes = std::fs::read(&texture).unwrap();
    for args in [
        &["render", "s.toml", "-o", "tex-flip.png"][..],
        // Its heatmap would be tex-flip.png.
        &["render", "s.toml", "-o", "tex.png", "--compare"][..],
        &["reference", "s.toml", "-o", "./tex-flip.png"][..],
    ] {
        let out = mirage()
            .current_dir(dir.path())
            .args(args)
            .output()
            .unwrap();
        assert_input_kept(out, &texture, &bytes);
    }
}

/// An output replaced keeps its permissions, and one reached through a
/// symbolic link replaces the file the link names, keeping the link (the
/// link was replaced by a file, and a 600 file became 644). A link to a
/// FIFO is refused as the FIFO is.
#[test]
fn an_output_keeps_its_mode_and_is_written_through_links() {
    use std::os::unix::fs::PermissionsExt;
    let dir = tempfile::tempdir().unwrap();
    let (a, b) = (golden("light_point"), golden("light_directional"));
    let real = dir.path().join("real.png");
    std::fs::write(&real, b"old").unwrap();
    std::fs::set_permissions(&real, std::fs::Permissions::from_mode(0o600)).unwrap();
    let link = dir.path().join("link.png");
    std::os::unix::fs::symlink("real.png", &link).unwrap();
    for target in [&real, &link] {
        let out = heatmap_onto(&a, &b, target);
        assert_eq!(
            out.status.code(),
            Some(0),
            "{}",
            String::from_utf8_lossy(&out.stderr)
        );
        let mode = std::fs::metadata(&real).unwrap().permissions().mode() & 0o777;
        assert_eq!(mode, 0o600, "written to {}", target.display());
        assert!(std::fs::read(&real).unwrap().starts_with(b"\x89PNG"));
        let kind = std::fs::symlink_metadata(&link).unwrap().file_type();
        assert!(kind.is_symlink(), "the link is still a link");
        std::fs::write(&real, b"old").unwrap();
    }
    let names: Vec<_> = std::fs::read_dir(dir.path())
        .unwrap()
        .map(|e| e.unwrap().file_name())
        .collect();
    assert_eq!(names.len(), 2, "no temporary file: {names:?}");
    // Through a link to a FIFO: refused, the FIFO kept.
    let pipe = dir.path().join("pipe");
    fifo(&pipe);
    let to_pipe = dir.path().join("to-pipe.png");
    std::os::unix::fs::symlink(&pipe, &to_pipe).unwrap();
    assert_refused_and_kept(heatmap_onto(&a, &b, &to_pipe), &pipe);
}

/// As root, an output replaced keeps its owner and group: a user's image
/// rewritten by `sudo mirage ...` must not become root's. (Only root can
/// give a file away, so elsewhere there is nothing to check.)
#[test]
fn an_output_replaced_as_root_keeps_its_owner() {
    use std::os::unix::fs::MetadataExt;
    let dir = tempfile::tempdir().unwrap();
    let real = dir.path().join("theirs.png");
    std::fs::write(&real, b"old").unwrap();
    if std::fs::metadata(&real).unwrap().uid() != 0 {
        eprintln!("SKIPPED: not root, so no file can be given away to test with");
        return;
    }
    std::os::unix::fs::chown(&real, Some(4242), Some(4343)).unwrap();
    let out = heatmap_onto(&golden("light_point"), &golden("light_directional"), &real);
    assert_eq!(
        out.status.code(),
        Some(0),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let meta = std::fs::metadata(&real).unwrap();
    assert!(std::fs::read(&real).unwrap().starts_with(b"\x89PNG"));
    assert_eq!((meta.uid(), meta.gid()), (4242, 4343));
}

/// The scene file itself is an input too: a scene named `s.png` rendered
/// to its default output `s.png`, and `accuracy -o` naming a scene.
#[test]
fn an_output_onto_the_scene_file_is_refused() {
    let dir = tempfile::tempdir().unwrap();
    let scene = "[camera]\neye = [0, 1, 3]\ntarget = [0, 0, 0]\n[[object]]\nprimitive = \"cube\"\n";
    for name in ["s.png", "s.toml"] {
        std::fs::write(dir.path().join(name), scene).unwrap();
    }
    for args in [
        &["render", "s.png"][..],
        &["reference", "s.png", "-o", "s.png"][..],
        &["accuracy", "s.toml", "--size", "8x8", "-o", "s.toml"][..],
    ] {
        let out = mirage()
            .current_dir(dir.path())
            .args(args)
            .output()
            .unwrap();
        let name = if args[1] == "s.png" {
            "s.png"
        } else {
            "s.toml"
        };
        assert_input_kept(out, &dir.path().join(name), scene.as_bytes());
    }
}

/// Links that lead nowhere are refused before any work: one that loops,
/// and one into a directory that does not exist (it failed after
/// rendering, exit 1).
#[test]
fn outputs_through_broken_links_are_refused_before_rendering() {
    let dir = tempfile::tempdir().unwrap();
    let (a, b) = (golden("light_point"), golden("light_directional"));
    std::os::unix::fs::symlink("loop.png", dir.path().join("loop.png")).unwrap();
    std::os::unix::fs::symlink("nowhere/x.png", dir.path().join("dangling.png")).unwrap();
    for (name, says) in [("loop.png", "loop"), ("dangling.png", "does not exist")] {
        let out = heatmap_onto(&a, &b, &dir.path().join(name));
        let stderr = String::from_utf8_lossy(&out.stderr);
        assert_eq!(out.status.code(), Some(2), "{name}: {stderr}");
        assert!(stderr.contains(says), "{name}: {stderr}");
        assert!(
            !String::from_utf8_lossy(&out.stdout).contains("FLIP"),
            "compared nothing"
        );
    }
}

/// A name near the 255-byte limit is written: its temporary file's name
/// (`.NAME.PID.N.tmp`) went past the limit, and the write failed after
/// the work.
#[test]
fn an_output_name_near_the_length_limit_is_written() {
    let dir = tempfile::tempdir().unwrap();
    let a = golden("light_point");
    let name = format!("{}.png", "é".repeat(125));
    assert!(name.len() > 240 && name.len() <= 255);
    let out = mirage()
        .current_dir(dir.path())
        .args(["compare", &a, &a, "--heatmap", &name])
        .output()
        .unwrap();
    assert_eq!(
        out.status.code(),
        Some(0),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    assert!(dir.path().join(&name).is_file());
}

/// `/dev/stdout` on a pipe leads to `pipe:[N]`, not a path: `diff --junit
/// /dev/stdout | tail` compared everything, then failed ("No such file or
/// directory", exit 1). It, a heatmap and `render -o` through a link to it,
/// are refused before any work, exit 2. (`output()` pipes standard output.)
#[test]
fn an_output_onto_a_piped_stdout_is_refused_before_any_work() {
    let dir = tempfile::tempdir().unwrap();
    for (run, image) in [("base", "light_point"), ("new", "light_directional")] {
        std::fs::create_dir(dir.path().join(run)).unwrap();
        std::fs::copy(golden(image), dir.path().join(run).join("x.png")).unwrap();
    }
    std::os::unix::fs::symlink("/dev/stdout", dir.path().join("out.png")).unwrap();
    let scene = format!(
        "{}/tests/scenes/light_point.toml",
        env!("CARGO_MANIFEST_DIR")
    );
    let a = golden("light_point");
    for args in [
        &["diff", "base", "new", "--junit", "/dev/stdout"][..],
        &["diff", "base", "new", "--report", "/proc/self/fd/1"][..],
        &["compare", &a, &a, "--heatmap", "out.png"][..],
        &["render", &scene, "-o", "out.png"][..],
    ] {
        let out = mirage()
            .current_dir(dir.path())
            .args(args)
            .output()
            .unwrap();
        let stderr = String::from_utf8_lossy(&out.stderr);
        assert_eq!(out.status.code(), Some(2), "{args:?}: {stderr}");
        assert!(
            stderr.contains("is not a regular file but a pipe"),
            "{args:?}: {stderr}"
        );
        let stdout = String::from_utf8_lossy(&out.stdout);
        assert!(
            !stdout.contains("FLIP"),
            "{args:?}: compared nothing: {stdout}"
        );
    }
}

/// Two outputs of one diff naming one file, by any spelling, are refused
/// before any work, naming both flags (one silently replaced the other).
#[test]
fn two_outputs_naming_one_file_are_refused() {
    let dir = tempfile::tempdir().unwrap();
    for (run, image) in [("base", "light_point"), ("new", "light_directional")] {
        std::fs::create_dir(dir.path().join(run)).unwrap();
        std::fs::copy(golden(image), dir.path().join(run).join("x.png")).unwrap();
    }
    std::fs::create_dir(dir.path().join("rep")).unwrap();
    std::os::unix::fs::symlink("rep/s.png", dir.path().join("link.png")).unwrap();
    for (args, flags) in [
        (
            &["--report", "rep/x.png", "--junit", "rep/x.png"][..],
            ["--report", "--junit"],
        ),
        (
            &["--report", "./r.html", "--junit", "r.html"][..],
            ["--report", "--junit"],
        ),
        (
            &["--junit", "rep/../s.png", "--sheet", "s.png"][..],
            ["--junit", "--sheet"],
        ),
        (
            &["--report", "link.png", "--sheet", "rep/s.png"][..],
            ["--report", "--sheet"],
        ),
    ] {
        let out = mirage()
            .current_dir(dir.path())
            .args(["diff", "base", "new"])
            .args(args)
            .output()
            .unwrap();
        let stderr = String::from_utf8_lossy(&out.stderr);
        assert_eq!(out.status.code(), Some(2), "{args:?}: {stderr}");
        assert!(stderr.contains("name the same file"), "{args:?}: {stderr}");
        for flag in flags {
            assert!(stderr.contains(flag), "{args:?} names {flag}: {stderr}");
        }
        assert!(out.stdout.is_empty(), "{args:?}: compared nothing");
    }
    let left: Vec<_> = std::fs::read_dir(dir.path().join("rep")).unwrap().collect();
    assert!(left.is_empty(), "nothing written: {left:?}");
    assert!(!dir.path().join("r.html").exists() && !dir.path().join("s.png").exists());
}
