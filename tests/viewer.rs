//! `mirage view` under Xvfb: scripted frames with a moving camera and a
//! resizing window, validation on, and a screenshot that matches what
//! `mirage render` makes of the same camera and size.

use std::path::Path;
use std::process::{Child, Command, Output, Stdio};

/// An Xvfb server on its own display, stopped on drop.
struct Xvfb {
    child: Child,
    display: String,
}

/// Held while a server starts and while one stops: a server stopping
/// unlinks its socket, and one starting at that moment may have just taken
/// the same display number, leaving a display no client can reach (seen:
/// "Failed to open connection to X server" once in a few runs).
static SERVERS: std::sync::Mutex<()> = std::sync::Mutex::new(());

impl Xvfb {
    fn start() -> Option<Xvfb> {
        let _one_at_a_time = SERVERS.lock().unwrap_or_else(|e| e.into_inner());
        // -displayfd: the server picks a free display itself and writes its
        // number once it accepts connections, so neither a display in use
        // nor the lock of one killed earlier gets in the way. -noreset: an X
        // server resets when its last client leaves, and refuses clients
        // while it does, so a test that starts a second viewer after the
        // first has gone could find no display (seen: "Failed to open
        // connection to X server" in 3 of 5 runs of the early-end test).
        let mut child = match Command::new("Xvfb")
            .args([
                "-noreset",
                "-displayfd",
                "1",
                "-screen",
                "0",
                "1024x768x24",
                "-nolisten",
                "tcp",
            ])
            .stdout(Stdio::piped())
            .stderr(Stdio::null())
            .spawn()
        {
            Ok(c) => c,
            Err(e) if std::env::var_os("CI").is_none() => {
                eprintln!("SKIPPED (Xvfb is not installed: {e}; under CI this fails)");
                return None;
            }
            Err(e) => panic!("Xvfb is needed for the viewer tests: {e}"),
        };
        let mut line = String::new();
        let stdout = child.stdout.take().expect("piped");
        std::io::BufRead::read_line(&mut std::io::BufReader::new(stdout), &mut line).unwrap();
        let number: u32 = line
            .trim()
            .parse()
            .unwrap_or_else(|_| panic!("Xvfb gave no display number: {line:?}"));
        Some(Xvfb {
            child,
            display: format!(":{number}"),
        })
    }

    /// `mirage args` started in `dir` on this display, stdout dropped and
    /// stderr piped, for a test that acts on it while it runs.
    fn spawn(&self, dir: &Path, args: &[&str]) -> Child {
        self.command(dir, args)
            .stdout(Stdio::null())
            .stderr(Stdio::piped())
            .spawn()
            .unwrap()
    }

    /// `mirage args` run in `dir` on this display to its end.
    fn mirage(&self, dir: &Path, args: &[&str]) -> Output {
        self.command(dir, args).output().unwrap()
    }

    /// `mirage args` in `dir` on this display (and only on it: no Wayland).
    fn command(&self, dir: &Path, args: &[&str]) -> Command {
        let mut c = Command::new(env!("CARGO_BIN_EXE_mirage"));
        c.args(args)
            .current_dir(dir)
            .env("DISPLAY", &self.display)
            .env_remove("WAYLAND_DISPLAY");
        c
    }
}

impl Drop for Xvfb {
    fn drop(&mut self) {
        let _one_at_a_time = SERVERS.lock().unwrap_or_else(|e| e.into_inner());
        // SIGTERM, not SIGKILL: the server removes its socket and lock file.
        // SAFETY: signalling our own child.
        unsafe { libc::kill(self.child.id() as i32, libc::SIGTERM) };
        let _ = self.child.wait();
    }
}

/// The scene text with its `[camera]` table replaced by `camera`.
fn with_camera(scene: &str, camera: &str) -> String {
    let mut out = String::new();
    let mut skipping = false;
    for line in scene.lines() {
        if line.trim_start().starts_with('[') {
            skipping = line.trim() == "[camera]";
        }
        if !skipping {
            out.push_str(line);
            out.push('\n');
        }
    }
    out + "\n" + camera
}

/// Runs a scripted viewer session and checks its screenshot; returns how many
/// swapchains it made.
fn scripted(args: &[&str], scene_name: &str) -> u32 {
    let Some(x) = Xvfb::start() else { return 0 };
    let dir = tempfile::tempdir().unwrap();
    let scene_src = Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("scenes")
        .join(scene_name);
    let mut full = vec![
        "view",
        scene_src.to_str().unwrap(),
        "--validate",
        "--screenshot",
        "view.png",
    ];
    full.extend(args);
    let out = x.mirage(dir.path(), &full);
    let stdout = String::from_utf8_lossy(&out.stdout);
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert_eq!(
        out.status.code(),
        Some(0),
        "stdout: {stdout}\nstderr: {stderr}"
    );
    assert!(!stderr.contains("validation"), "{stderr}");
    // The viewer prints the final window size and camera.
    let size_line = stdout
        .lines()
        .find(|l| l.starts_with("# window "))
        .expect("window size line");
    let size = size_line.split_whitespace().nth(2).unwrap().to_string();
    let camera = &stdout[stdout.find("[camera]").expect("camera block")..];
    let text = with_camera(&std::fs::read_to_string(&scene_src).unwrap(), camera);
    // Same scene, same camera, same size, rendered headless.
    let scene_copy = scene_src
        .parent()
        .unwrap()
        .join(format!(".viewer-test-{}.toml", std::process::id()));
    std::fs::write(&scene_copy, text).unwrap();
    let render = Command::new(env!("CARGO_BIN_EXE_mirage"))
        .args([
            "render",
            scene_copy.to_str().unwrap(),
            "--size",
            &size,
            "-o",
        ])
        .arg(dir.path().join("render.png"))
        .output()
        .unwrap();
    std::fs::remove_file(&scene_copy).unwrap();
    assert_eq!(
        render.status.code(),
        Some(0),
        "{}",
        String::from_utf8_lossy(&render.stderr)
    );
    let a = image::open(dir.path().join("view.png")).unwrap().to_rgb8();
    let b = image::open(dir.path().join("render.png"))
        .unwrap()
        .to_rgb8();
    let m = mirage::compare::compare(&b, &a).unwrap();
    eprintln!("viewer screenshot vs mirage render ({size}): {m}");
    assert!(m.flip_mean <= 0.01, "{m}");
    size_line
        .split(", ")
        .nth(1)
        .and_then(|s| s.split(' ').next())
        .and_then(|n| n.parse().ok())
        .expect("swapchain count")
}

#[test]
fn scripted_frames_with_an_orbiting_camera_match_mirage_render() {
    scripted(
        &["--frames", "12", "--orbit", "3", "--size", "320x180"],
        "floor_mirror.toml",
    );
}

#[test]
fn resizing_while_running_keeps_rendering_cleanly() {
    let swapchains = scripted(
        &["--frames", "20", "--resize", "--size", "320x180"],
        "facing_mirrors.toml",
    );
    if swapchains > 0 {
        assert!(
            swapchains >= 3,
            "the window was resized but only {swapchains} swapchain(s) were made"
        );
    }
}

/// A scripted run covered by another window goes on drawing: X11 reports a
/// window wholly under another as occluded, and the viewer, which pauses
/// there, waited for ever with `--frames` (nothing ever uncovered it).
#[test]
fn a_scripted_run_under_another_window_still_finishes() {
    let Some(x) = Xvfb::start() else { return };
    let dir = tempfile::tempdir().unwrap();
    let scene = concat!(env!("CARGO_MANIFEST_DIR"), "/scenes/two_mirrors.toml");
    let spawn = |frames: &str| {
        x.spawn(
            dir.path(),
            &["view", scene, "--size", "320x180", "--frames", frames],
        )
    };
    let mut under = spawn("600");
    std::thread::sleep(std::time::Duration::from_millis(1000));
    // Mapped later at the same place and size (no window manager): on top,
    // while the first is still drawing (600 frames take it seconds).
    let mut over = spawn("1000000");
    let start = std::time::Instant::now();
    let status = loop {
        if let Some(status) = under.try_wait().unwrap() {
            break Some(status);
        }
        if start.elapsed() > std::time::Duration::from_secs(60) {
            break None;
        }
        std::thread::sleep(std::time::Duration::from_millis(100));
    };
    let _ = over.kill();
    let _ = over.wait();
    let Some(status) = status else {
        let _ = under.kill();
        let _ = under.wait();
        panic!("the covered viewer did not finish its 600 frames in 60 s");
    };
    let mut stderr = String::new();
    std::io::Read::read_to_string(&mut under.stderr.take().unwrap(), &mut stderr).unwrap();
    assert!(status.success(), "{stderr}");
}

/// A scripted run whose window goes before its last frame — destroyed from
/// outside, or quit with Esc — fails (exit 1) and says nothing was written:
/// it ended with exit 0 and no screenshot. `xdotool` (which `.ci/run`
/// installs) does both.
#[test]
fn a_scripted_run_whose_window_goes_early_fails() {
    let Some(x) = Xvfb::start() else { return };
    let xdotool = |args: &[&str]| {
        Command::new("xdotool")
            .args(args)
            .env("DISPLAY", &x.display)
            .output()
    };
    if let Err(e) = xdotool(&["version"]) {
        assert!(std::env::var_os("CI").is_none(), "xdotool is needed: {e}");
        eprintln!("SKIPPED (no xdotool: {e}; under CI this fails)");
        return;
    }
    let scene = concat!(env!("CARGO_MANIFEST_DIR"), "/scenes/two_mirrors.toml");
    for how in ["windowclose", "Escape"] {
        let dir = tempfile::tempdir().unwrap();
        let mut viewer = x.spawn(
            dir.path(),
            &[
                "view",
                scene,
                "--size",
                "320x180",
                "--frames",
                "1000000",
                "--screenshot",
                "shot.png",
            ],
        );
        let start = std::time::Instant::now();
        let mut done = false;
        let status = loop {
            if let Some(status) = viewer.try_wait().unwrap() {
                break status;
            }
            assert!(
                start.elapsed() < std::time::Duration::from_secs(60),
                "the viewer did not end ({how})"
            );
            if !done {
                let found = xdotool(&["search", "--name", "mirage"]).unwrap();
                // The newest window of that name is this viewer's.
                let ids = String::from_utf8_lossy(&found.stdout).into_owned();
                if let Some(id) = ids.lines().last().filter(|l| !l.trim().is_empty()) {
                    std::thread::sleep(std::time::Duration::from_millis(500));
                    // Attempted is enough: the outcome is what the viewer does
                    // (xdotool may report an X error after the window went).
                    let _ = match how {
                        "Escape" => {
                            let _ = xdotool(&["windowfocus", "--sync", id]);
                            xdotool(&["key", "--clearmodifiers", "Escape"])
                        }
                        _ => xdotool(&["windowclose", id]),
                    };
                    done = true;
                }
            }
            std::thread::sleep(std::time::Duration::from_millis(100));
        };
        let mut stderr = String::new();
        std::io::Read::read_to_string(&mut viewer.stderr.take().unwrap(), &mut stderr).unwrap();
        assert!(done, "the window was never found ({how}): {stderr}");
        assert_eq!(status.code(), Some(1), "{how}: {stderr}");
        assert!(
            stderr.contains("the window was closed") && stderr.contains("nothing was written"),
            "{how}: {stderr}"
        );
        assert!(!dir.path().join("shot.png").exists());
    }
}

#[test]
fn without_a_display_it_says_so_and_suggests_render() {
    let out = Command::new(env!("CARGO_BIN_EXE_mirage"))
        .arg("view")
        .env_remove("DISPLAY")
        .env_remove("WAYLAND_DISPLAY")
        .output()
        .unwrap();
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(1), "{stderr}");
    assert!(
        stderr.contains("display") && stderr.contains("mirage render"),
        "{stderr}"
    );
}

/// A stale `WAYLAND_DISPLAY` (no such socket) beside a working X display:
/// the viewer runs on X11 (winit tried Wayland, failed, and allows no second
/// try), and a display that cannot be opened is named without winit's
/// source path.
#[test]
fn a_stale_wayland_display_falls_back_to_x11() {
    let Some(x) = Xvfb::start() else {
        return;
    };
    let dir = tempfile::tempdir().unwrap();
    let scene = concat!(env!("CARGO_MANIFEST_DIR"), "/scenes/wall_mirror.toml");
    let run = |display: &str| {
        Command::new(env!("CARGO_BIN_EXE_mirage"))
            .args(["view", scene, "--size", "32x18", "--frames", "2"])
            .current_dir(dir.path())
            .env("DISPLAY", display)
            .env("WAYLAND_DISPLAY", "no-such-wayland-socket")
            .output()
            .unwrap()
    };
    let out = run(&x.display);
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(0), "{stderr}");
    let out = run(":4242");
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(1), "{stderr}");
    assert!(
        stderr.contains("needs a display") && !stderr.contains(".cargo"),
        "{stderr}"
    );
}

/// Editing the scene file while the viewer runs: a broken edit shows its error
/// and keeps the last good scene; the next good edit is picked up.
#[test]
fn scene_edits_are_picked_up_and_broken_ones_are_survived() {
    let Some(x) = Xvfb::start() else { return };
    let dir = tempfile::tempdir().unwrap();
    let original = std::fs::read_to_string(
        Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/scenes/prim_sphere.toml"),
    )
    .unwrap();
    let scene = dir.path().join("live.toml");
    std::fs::write(&scene, &original).unwrap();
    let child = Command::new(env!("CARGO_BIN_EXE_mirage"))
        .args([
            "view",
            scene.to_str().unwrap(),
            "--validate",
            "--seconds",
            "5",
            "--screenshot",
            "live.png",
            "--size",
            "320x180",
        ])
        .current_dir(dir.path())
        .env("DISPLAY", &x.display)
        .env_remove("WAYLAND_DISPLAY")
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    std::thread::sleep(std::time::Duration::from_millis(1500));
    std::fs::write(
        &scene,
        original.replace("primitive = \"sphere\"", "primitive = \"sphere\"\ncolr = 1"),
    )
    .unwrap();
    std::thread::sleep(std::time::Duration::from_millis(1500));
    let edited = original.replace(
        "background = [0.1, 0.12, 0.16]",
        "background = [0.5, 0.1, 0.1]",
    );
    assert_ne!(edited, original);
    std::fs::write(&scene, &edited).unwrap();
    let out = child.wait_with_output().unwrap();
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(0), "{stderr}");
    assert!(
        stderr.contains("object[0].colr"),
        "the broken edit's error was not shown: {stderr}"
    );
    // The final frame is the edited scene's.
    let shot = image::open(dir.path().join("live.png")).unwrap().to_rgb8();
    let corner = shot.get_pixel(0, 0);
    assert!(
        corner[0] > 150 && corner[1] < 100,
        "background after the edit: {corner:?}"
    );
}

/// Runs `mirage` (no display needed) in `dir`, failing on a non-zero exit.
fn headless(dir: &Path, args: &[&str]) {
    let out = Command::new(env!("CARGO_BIN_EXE_mirage"))
        .args(args)
        .current_dir(dir)
        .output()
        .unwrap();
    assert!(
        out.status.success(),
        "{args:?}: {}",
        String::from_utf8_lossy(&out.stderr)
    );
}

/// A scripted run in a truth mode with the scene's own camera: returns the
/// screenshot, the window size and stdout.
fn truth_screenshot(x: &Xvfb, dir: &Path, scene: &Path, mode: &str) -> (image::RgbImage, String) {
    let out = x.mirage(
        dir,
        &[
            "view",
            scene.to_str().unwrap(),
            "--validate",
            "--size",
            "160x90",
            "--frames",
            "3",
            "--truth",
            mode,
            "--screenshot",
            &format!("{mode}.png"),
        ],
    );
    let stdout = String::from_utf8_lossy(&out.stdout).into_owned();
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(0), "{stdout}\n{stderr}");
    assert!(!stderr.contains("validation"), "{stderr}");
    let size = stdout
        .lines()
        .find_map(|l| l.strip_prefix("# window "))
        .and_then(|l| l.split_whitespace().next())
        .expect("window size line")
        .to_string();
    let shot = image::open(dir.join(format!("{mode}.png")))
        .unwrap()
        .to_rgb8();
    (shot, size)
}

/// `mirage render`, `mirage reference` and `mirage compare --heatmap` of
/// `scene` at `size`, made in `dir`. The render and the reference differ in
/// the right half (checked), so a split that showed one image throughout
/// would fail the tests that use them.
fn what_the_tools_make(
    dir: &Path,
    scene: &Path,
    size: &str,
) -> (image::RgbImage, image::RgbImage, image::RgbImage) {
    let s = scene.to_str().unwrap();
    headless(dir, &["render", s, "--size", size, "-o", "render.png"]);
    headless(
        dir,
        &["reference", s, "--size", size, "-o", "reference.png"],
    );
    headless(
        dir,
        &[
            "compare",
            "reference.png",
            "render.png",
            "--heatmap",
            "heat.png",
        ],
    );
    let load = |n: &str| image::open(dir.join(n)).unwrap().to_rgb8();
    let (render, reference) = (load("render.png"), load("reference.png"));
    let column = render.width() / 2 + 4;
    assert!(
        render
            .enumerate_pixels()
            .any(|(x, y, p)| x >= column && p != reference.get_pixel(x, y)),
        "render and reference agree on the right half: the split tests would prove nothing"
    );
    (render, reference, load("heat.png"))
}

/// Split and heatmap modes show exactly what the command-line tools make of
/// the same camera and size: the halves of `mirage render` and `mirage
/// reference`, and `mirage compare --heatmap` of the two.
#[test]
fn truth_modes_show_what_render_reference_and_compare_make() {
    let Some(x) = Xvfb::start() else { return };
    let dir = tempfile::tempdir().unwrap();
    let scene = Path::new(env!("CARGO_MANIFEST_DIR")).join("scenes/floor_mirror.toml");
    let (heat, size) = truth_screenshot(&x, dir.path(), &scene, "heatmap");
    let (split, split_size) = truth_screenshot(&x, dir.path(), &scene, "split");
    assert_eq!(size, split_size);
    let (render, reference, want_heat) = what_the_tools_make(dir.path(), &scene, &size);
    assert!(heat == want_heat, "the heatmap mode's screenshot differs");
    let column = render.width() / 2;
    for (x, y, p) in split.enumerate_pixels() {
        let want = if x < column { &render } else { &reference };
        assert_eq!(p, want.get_pixel(x, y), "split pixel ({x}, {y})");
    }
}

/// A camera that moves every frame cancels each trace it outdates: traces
/// start, and those a new camera overtakes are cancelled. The
/// frame time with the tracer running is printed beside the one without it
/// (for the closing note; not asserted, as timings on a shared machine are
/// not a test).
#[test]
fn moving_the_camera_cancels_the_trace_in_progress() {
    let Some(x) = Xvfb::start() else { return };
    let dir = tempfile::tempdir().unwrap();
    let scene = Path::new(env!("CARGO_MANIFEST_DIR")).join("scenes/facing_mirrors.toml");
    let run = |truth: &str| {
        let out = x.mirage(
            dir.path(),
            &[
                "view",
                scene.to_str().unwrap(),
                "--size",
                "640x360",
                "--frames",
                "30",
                "--orbit",
                "2",
                "--truth",
                truth,
            ],
        );
        let stdout = String::from_utf8_lossy(&out.stdout).into_owned();
        assert_eq!(
            out.status.code(),
            Some(0),
            "{stdout}\n{}",
            String::from_utf8_lossy(&out.stderr)
        );
        stdout
    };
    let moving = run("split");
    let alone = run("off");
    let line = moving
        .lines()
        .find_map(|l| l.strip_prefix("# truth: "))
        .expect("truth line");
    let count = |what: &str| -> u64 {
        let before = line.split(what).next().unwrap();
        before.split_whitespace().last().unwrap().parse().unwrap()
    };
    let (started, finished, cancelled) =
        (count(" started"), count(" finished"), count(" cancelled"));
    let mean = |s: &str| {
        s.lines()
            .find(|l| l.starts_with("# mean frame"))
            .unwrap_or("")
            .to_string()
    };
    eprintln!(
        "tracing beside it: {} | alone: {} | {line}",
        mean(&moving),
        mean(&alone)
    );
    assert!(started >= 2, "{line}");
    assert!(cancelled >= 1, "{line}");
    assert!(cancelled + finished <= started, "{line}");
}

/// Keyframes added during a scripted run (`--keyframe-at`) are saved as a
/// capture set; `mirage capture` of that set renders exactly the
/// screenshots taken at those keyframes.
#[test]
fn saved_keyframes_capture_the_frames_seen_at_them() {
    let Some(x) = Xvfb::start() else { return };
    let dir = tempfile::tempdir().unwrap();
    let scene = Path::new(env!("CARGO_MANIFEST_DIR")).join("scenes/floor_mirror.toml");
    let out = x.mirage(
        dir.path(),
        &[
            "view",
            scene.to_str().unwrap(),
            "--validate",
            "--size",
            "160x90",
            "--frames",
            "6",
            "--orbit",
            "7",
            "--keyframe-at",
            "2,5",
            "--keyframes",
            "set.toml",
        ],
    );
    let stdout = String::from_utf8_lossy(&out.stdout);
    assert_eq!(
        out.status.code(),
        Some(0),
        "{stdout}\n{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let set = dir.path().join("set.toml");
    let caps = dir.path().join("caps");
    headless(
        dir.path(),
        &[
            "capture",
            set.to_str().unwrap(),
            "-o",
            caps.to_str().unwrap(),
        ],
    );
    let mut names: Vec<String> = std::fs::read_dir(&caps)
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .filter(|n| n.ends_with(".png"))
        .collect();
    names.sort();
    assert_eq!(names.len(), 2, "{names:?}");
    let shots: Vec<image::RgbImage> = (1..=2)
        .map(|i| {
            image::open(dir.path().join(format!("keyframe-{i}.png")))
                .unwrap()
                .to_rgb8()
        })
        .collect();
    assert!(
        shots[0] != shots[1],
        "the camera did not move between keyframes"
    );
    for (name, shot) in names.iter().zip(&shots) {
        let captured = image::open(caps.join(name)).unwrap().to_rgb8();
        assert!(
            &captured == shot,
            "{name} differs from its keyframe's screenshot"
        );
    }
}

/// The gallery of an object shows exactly the techniques that apply to it,
/// each labelled with the FLIP that `mirage compare` gives for `mirage
/// render` with that technique against `mirage reference`, at the tile's
/// size; an object no technique applies to is refused.
#[test]
fn the_gallery_shows_exactly_the_techniques_of_the_picked_object() {
    let Some(x) = Xvfb::start() else { return };
    let dir = tempfile::tempdir().unwrap();
    let scenes = Path::new(env!("CARGO_MANIFEST_DIR")).join("scenes");
    let gallery = |scene: &str, object: &str| {
        let path = scenes.join(scene);
        x.mirage(
            dir.path(),
            &[
                "view",
                path.to_str().unwrap(),
                "--validate",
                "--size",
                "320x180",
                "--frames",
                "2",
                "--gallery",
                object,
            ],
        )
    };
    let cases = [
        (
            "floor_mirror.toml",
            "floor mirror",
            "stencil, stencil-erase, texture",
        ),
        (
            "chrome_sphere.toml",
            "chrome sphere",
            "envmap, facets, interpolated, explosion",
        ),
        ("pool_30.toml", "water", "virtual-eye, exact"),
        (
            "glass_ball_1m.toml",
            "glass ball",
            "envmap-vertex, envmap-pixel",
        ),
    ];
    let mut floor_mirror_line = String::new();
    for (scene, object, expected) in cases {
        let out = gallery(scene, object);
        let stdout = String::from_utf8_lossy(&out.stdout).into_owned();
        let stderr = String::from_utf8_lossy(&out.stderr);
        assert_eq!(out.status.code(), Some(0), "{scene}: {stdout}\n{stderr}");
        assert!(!stderr.contains("validation"), "{stderr}");
        let line = stdout
            .lines()
            .find_map(|l| l.strip_prefix(&format!("# gallery {object}: ")))
            .unwrap_or_else(|| panic!("{scene}: no gallery line in {stdout}"))
            .to_string();
        let names: Vec<&str> = line
            .split(", ")
            .map(|t| t.split(" · ").next().unwrap())
            .collect();
        assert_eq!(names.join(", "), expected, "{scene}: {line}");
        if scene == "floor_mirror.toml" {
            floor_mirror_line = line;
        }
    }
    // Three tiles make a 2x2 grid of 160x90 tiles; the texture tile's FLIP
    // is what the command-line tools give for that technique and size.
    let s = scenes.join("floor_mirror.toml");
    let s = s.to_str().unwrap();
    headless(
        dir.path(),
        &[
            "render",
            s,
            "--reflect",
            "texture",
            "--size",
            "160x90",
            "-o",
            "t.png",
        ],
    );
    headless(
        dir.path(),
        &["reference", s, "--size", "160x90", "-o", "r.png"],
    );
    let out = Command::new(env!("CARGO_BIN_EXE_mirage"))
        .args(["compare", "r.png", "t.png"])
        .current_dir(dir.path())
        .output()
        .unwrap();
    let figures = String::from_utf8_lossy(&out.stdout);
    let mean = figures
        .split_whitespace()
        .nth(2)
        .expect("FLIP mean in compare's output");
    assert!(
        floor_mirror_line.contains(&format!("texture · FLIP {mean}")),
        "{floor_mirror_line} vs compare: {figures}"
    );
    // Refusals name what could have been meant: the objects with a gallery.
    for (object, why) in [
        ("ball", "no reflection or refraction technique"),
        ("floor mirorr", "no object of that name"),
    ] {
        let refused = gallery("floor_mirror.toml", object);
        assert_eq!(refused.status.code(), Some(2));
        let stderr = String::from_utf8_lossy(&refused.stderr);
        assert!(
            stderr.contains(why) && stderr.contains("objects with a gallery: 'floor mirror'"),
            "{stderr}"
        );
    }
}

/// The root window of `display` as captured by `xwd` (RGB, row 0 at the top,
/// cropped to `w`×`h`); None (skipped) where xwd is not installed outside CI.
fn grab_screen(display: &str, w: u32, h: u32) -> Option<image::RgbImage> {
    let out = match Command::new("xwd")
        .args(["-root", "-silent", "-display", display])
        .output()
    {
        Ok(o) => o,
        Err(e) if std::env::var_os("CI").is_none() => {
            eprintln!("SKIPPED (xwd is not installed: {e}; under CI this fails)");
            return None;
        }
        Err(e) => panic!("xwd (x11-apps) is needed to check what the window shows: {e}"),
    };
    assert!(out.status.success(), "xwd failed");
    let d = &out.stdout;
    let field = |i: usize| u32::from_be_bytes([d[4 * i], d[4 * i + 1], d[4 * i + 2], d[4 * i + 3]]);
    let (header, byte_order, bits, bytes_per_line) = (field(0), field(7), field(11), field(12));
    let (red, green, blue, colours) = (field(14), field(15), field(16), field(19));
    assert_eq!(bits, 32, "xwd: {bits} bits a pixel");
    let start = header as usize + colours as usize * 12;
    let channel = |p: u32, mask: u32| ((p & mask) >> mask.trailing_zeros()) as u8;
    Some(image::RgbImage::from_fn(w, h, |x, y| {
        let i = start + y as usize * bytes_per_line as usize + x as usize * 4;
        let b = [d[i], d[i + 1], d[i + 2], d[i + 3]];
        let p = if byte_order == 0 {
            u32::from_le_bytes(b)
        } else {
            u32::from_be_bytes(b)
        };
        image::Rgb([channel(p, red), channel(p, green), channel(p, blue)])
    }))
}

/// What the window itself shows in split and heatmap mode, grabbed from the
/// X server once the viewer says the comparison is on screen: right of the
/// divider the reference, left of it (beside the panel) the frame, and the
/// heatmap, each pixel as the command-line tools make them.
#[test]
fn the_window_shows_the_split_and_the_heatmap_pixel_for_pixel() {
    let Some(x) = Xvfb::start() else { return };
    let dir = tempfile::tempdir().unwrap();
    let scene = Path::new(env!("CARGO_MANIFEST_DIR")).join("scenes/floor_mirror.toml");
    let s = scene.to_str().unwrap();
    let (w, h) = (960u32, 540u32);
    let (render, reference, heat) = what_the_tools_make(dir.path(), &scene, "960x540");
    // The panel sits at the top left; what lies right of this is the image.
    let beside_panel = 400;
    for mode in ["split", "heatmap"] {
        let mut child = Command::new(env!("CARGO_BIN_EXE_mirage"))
            .args([
                "view",
                s,
                "--size",
                "960x540",
                "--seconds",
                "60",
                "--truth",
                mode,
            ])
            .current_dir(dir.path())
            .env("DISPLAY", &x.display)
            .env_remove("WAYLAND_DISPLAY")
            .stdout(Stdio::piped())
            .stderr(Stdio::null())
            .spawn()
            .unwrap();
        let stdout = child.stdout.take().unwrap();
        let done = format!("# truth: {mode} complete on screen");
        let seen = std::io::BufRead::lines(std::io::BufReader::new(stdout))
            .map_while(Result::ok)
            .any(|l| l == done);
        assert!(
            seen,
            "{mode}: the viewer never said the comparison was on screen"
        );
        // A few frames for it to be presented.
        std::thread::sleep(std::time::Duration::from_millis(1500));
        let screen = grab_screen(&x.display, w, h);
        // SAFETY: signalling our own child.
        unsafe { libc::kill(child.id() as i32, libc::SIGTERM) };
        let _ = child.wait();
        let Some(screen) = screen else { return };
        let divider = w / 2;
        for (px, py, p) in screen.enumerate_pixels() {
            let want = match mode {
                "split" if px >= divider + 4 => reference.get_pixel(px, py),
                "split" if px >= beside_panel && px + 4 < divider => render.get_pixel(px, py),
                "heatmap" if px >= beside_panel => heat.get_pixel(px, py),
                _ => continue,
            };
            assert_eq!(p, want, "{mode}: window pixel ({px}, {py})");
        }
    }
}
