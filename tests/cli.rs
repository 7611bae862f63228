//! The quick-start command: `mirage` with no arguments renders the built-in
//! showcase to showcase.png from any directory and says where it went.

use std::process::{Command, Output};

/// True (and says so) when a GPU command failed only for want of Vulkan on a
/// machine outside CI; under `CI` the test goes on and fails.
fn no_vulkan_here(out: &Output) -> bool {
    let stderr = String::from_utf8_lossy(&out.stderr);
    let skip = out.status.code() == Some(1)
        && std::env::var_os("CI").is_none()
        && stderr.contains("Vulkan");
    if skip {
        eprintln!("SKIPPED (no Vulkan here; under CI this fails): {stderr}");
    }
    skip
}

#[test]
fn no_arguments_renders_the_showcase_from_any_directory() {
    let dir = tempfile::tempdir().unwrap();
    let out = Command::new(env!("CARGO_BIN_EXE_mirage"))
        .current_dir(dir.path())
        .env("MIRAGE_VALIDATION", "1")
        .output()
        .unwrap();
    let stdout = String::from_utf8_lossy(&out.stdout);
    let stderr = String::from_utf8_lossy(&out.stderr);
    if no_vulkan_here(&out) {
        return;
    }
    assert_eq!(out.status.code(), Some(0), "stderr: {stderr}");
    let png = dir.path().join("showcase.png");
    let image = image::open(&png)
        .expect("showcase.png is a readable PNG")
        .to_rgb8();
    assert_eq!(image.dimensions(), (960, 540));
    assert!(
        stdout.contains("showcase.png") && stdout.contains(" s"),
        "stdout names the file and the time: {stdout}"
    );
    assert!(
        !stderr.contains("validation"),
        "validation messages: {stderr}"
    );
}

/// `--version -v` prints the version and the Vulkan driver, nothing else:
/// -v there asks for the driver, not for log lines (it printed the
/// context's INFO logs on stderr).
#[test]
fn version_verbose_names_the_driver_without_logging() {
    let out = Command::new(env!("CARGO_BIN_EXE_mirage"))
        .args(["--version", "-v"])
        .output()
        .unwrap();
    if no_vulkan_here(&out) {
        return;
    }
    let stdout = String::from_utf8_lossy(&out.stdout);
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(0), "{stderr}");
    let lines: Vec<&str> = stdout.lines().collect();
    assert_eq!(lines.len(), 2, "{stdout}");
    assert!(lines[0].starts_with("mirage "), "{stdout}");
    assert!(lines[1].starts_with("Vulkan: "), "{stdout}");
    assert!(stderr.is_empty(), "nothing on stderr: {stderr}");
}

#[test]
fn render_writes_the_named_output_at_the_requested_size() {
    let dir = tempfile::tempdir().unwrap();
    let scene = concat!(env!("CARGO_MANIFEST_DIR"), "/tests/scenes/prim_sphere.toml");
    let out = Command::new(env!("CARGO_BIN_EXE_mirage"))
        .current_dir(dir.path())
        .args([
            "render",
            scene,
            "-o",
            "ball.png",
            "--size",
            "64x48",
            "--validate",
        ])
        .output()
        .unwrap();
    let stderr = String::from_utf8_lossy(&out.stderr);
    if no_vulkan_here(&out) {
        return;
    }
    assert_eq!(out.status.code(), Some(0), "stderr: {stderr}");
    let image = image::open(dir.path().join("ball.png")).unwrap();
    assert_eq!((image.width(), image.height()), (64, 48));
}

#[test]
fn reflect_overrides_the_technique_of_every_planar_mirror() {
    // Both mirrors of two_mirrors.toml say `stencil`; give them a 24² texture
    // resolution, which only the `texture` technique uses. So `--reflect texture`
    // must blur the reflections, and `--reflect stencil` must change nothing.
    let dir = tempfile::tempdir().unwrap();
    let original = concat!(env!("CARGO_MANIFEST_DIR"), "/scenes/two_mirrors.toml");
    let text = std::fs::read_to_string(original).unwrap().replace(
        "technique = \"stencil\"",
        "technique = \"stencil\"\nresolution = 24",
    );
    let scene = std::path::Path::new(original)
        .with_file_name(format!(".reflect-test-{}.toml", std::process::id()));
    std::fs::write(&scene, text).unwrap();
    let mut images = Vec::new();
    for tech in [None, Some("stencil"), Some("texture")] {
        let mut cmd = Command::new(env!("CARGO_BIN_EXE_mirage"));
        cmd.current_dir(dir.path()).args([
            "render",
            scene.to_str().unwrap(),
            "--size",
            "160x90",
            "--validate",
            "-o",
            "out.png",
        ]);
        if let Some(t) = tech {
            cmd.args(["--reflect", t]);
        }
        let out = cmd.output().unwrap();
        if no_vulkan_here(&out) {
            std::fs::remove_file(&scene).unwrap();
            return;
        }
        assert_eq!(
            out.status.code(),
            Some(0),
            "stderr: {}",
            String::from_utf8_lossy(&out.stderr)
        );
        images.push(image::open(dir.path().join("out.png")).unwrap().to_rgb8());
    }
    std::fs::remove_file(&scene).unwrap();
    assert!(
        images[0].as_raw() == images[1].as_raw(),
        "--reflect stencil changed a stencil scene"
    );
    let m = mirage::compare::compare(&images[0], &images[2]).unwrap();
    assert!(
        m.over[1] > 0.005,
        "--reflect texture left the mirrors as they were: {m}"
    );
}

#[test]
fn bench_prints_a_table_with_ratios_to_off() {
    let scene = concat!(env!("CARGO_MANIFEST_DIR"), "/scenes/floor_mirror.toml");
    let out = Command::new(env!("CARGO_BIN_EXE_mirage"))
        .args(["bench", scene, "--size", "64x36"])
        .output()
        .unwrap();
    let stdout = String::from_utf8_lossy(&out.stdout);
    let stderr = String::from_utf8_lossy(&out.stderr);
    if no_vulkan_here(&out) {
        return;
    }
    assert_eq!(out.status.code(), Some(0), "stderr: {stderr}");
    for row in ["off", "stencil", "stencil-erase", "texture"] {
        assert!(
            stdout.lines().any(|l| l.starts_with(row)),
            "no `{row}` row in:\n{stdout}"
        );
    }
    assert!(stdout.contains("1.00x"), "{stdout}");
    let sweep = Command::new(env!("CARGO_BIN_EXE_mirage"))
        .args([
            "bench",
            concat!(env!("CARGO_MANIFEST_DIR"), "/scenes/facing_mirrors.toml"),
            "--size",
            "64x36",
            "--bounces",
            "0-2",
            "--in-flight",
        ])
        .output()
        .unwrap();
    let stdout = String::from_utf8_lossy(&sweep.stdout);
    assert_eq!(
        sweep.status.code(),
        Some(0),
        "{}",
        String::from_utf8_lossy(&sweep.stderr)
    );
    assert!(
        stdout.contains("bounces 2") && stdout.contains("[1, 1]"),
        "{stdout}"
    );
    // --in-flight: a row per bounce count, one at a time and two in flight.
    let table = stdout
        .split("two in flight)")
        .nth(1)
        .unwrap_or_else(|| panic!("no read-back table in:\n{stdout}"));
    assert_eq!(
        table.lines().filter(|l| l.starts_with("bounces ")).count(),
        3,
        "{stdout}"
    );
    // --passes: per-pass times, and on lavapipe (which has pipeline
    // statistics) the main pass's triangles and fragments, more of both
    // with each mirror level.
    let passes = Command::new(env!("CARGO_BIN_EXE_mirage"))
        .args([
            "bench",
            concat!(env!("CARGO_MANIFEST_DIR"), "/scenes/facing_mirrors.toml"),
            "--size",
            "64x36",
            "--bounces",
            "0-2",
            "--passes",
        ])
        .env("MIRAGE_VALIDATION", "1")
        .output()
        .unwrap();
    let stdout = String::from_utf8_lossy(&passes.stdout);
    assert_eq!(
        passes.status.code(),
        Some(0),
        "{}",
        String::from_utf8_lossy(&passes.stderr)
    );
    assert!(
        !String::from_utf8_lossy(&passes.stderr).contains("validation"),
        "{}",
        String::from_utf8_lossy(&passes.stderr)
    );
    let table = stdout
        .split("triangles and fragments")
        .nth(1)
        .unwrap_or_else(|| panic!("no --passes table in:\n{stdout}"));
    let counts: Vec<(u64, u64)> = table
        .lines()
        .filter(|l| l.starts_with("bounces "))
        .filter_map(|l| {
            let w: Vec<&str> = l.split_whitespace().collect();
            Some((w.get(w.len() - 2)?.parse().ok()?, w.last()?.parse().ok()?))
        })
        .collect();
    assert_eq!(
        counts.len(),
        3,
        "a row per bounce count with counts:\n{stdout}"
    );
    assert!(
        counts
            .windows(2)
            .all(|w| w[1].0 > w[0].0 && w[1].1 > w[0].1),
        "{counts:?}"
    );
    let few = Command::new(env!("CARGO_BIN_EXE_mirage"))
        .args(["bench", scene, "--frames", "5"])
        .output()
        .unwrap();
    assert_eq!(
        few.status.code(),
        Some(2),
        "fewer than 30 frames is refused"
    );
}

/// `bench --passes` counts with pipeline statistics, which lavapipe of
/// Mesa 22 cannot do over `interpolated` views (it crashed with a
/// segmentation fault, and so did every render, capture and viewer frame of
/// that technique while the counts were always on): such rows are marked not
/// counted, the others keep their counts.
#[test]
fn bench_passes_on_curved_reflectors_counts_what_the_driver_can() {
    let out = Command::new(env!("CARGO_BIN_EXE_mirage"))
        .args([
            "bench",
            concat!(env!("CARGO_MANIFEST_DIR"), "/scenes/chrome_sphere.toml"),
            "--size",
            "32x18",
            "--passes",
        ])
        .env("MIRAGE_VALIDATION", "1")
        .output()
        .unwrap();
    if no_vulkan_here(&out) {
        return;
    }
    let stdout = String::from_utf8_lossy(&out.stdout);
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(0), "{stdout}\n{stderr}");
    assert!(!stderr.contains("validation"), "{stderr}");
    let table = stdout
        .split("triangles and fragments")
        .nth(1)
        .unwrap_or_else(|| panic!("no --passes table in:\n{stdout}"));
    let row = |name: &str| {
        table
            .lines()
            .find(|l| l.split_whitespace().next() == Some(name))
            .unwrap_or_else(|| panic!("no {name} row in:\n{stdout}"))
            .split_whitespace()
            .map(str::to_string)
            .collect::<Vec<_>>()
    };
    // A device without pipeline statistics prints no counts at all.
    let facets = row("facets");
    let Ok(triangles) = facets[facets.len() - 2].parse::<u64>() else {
        assert!(!stdout.contains("-: not counted"), "{stdout}");
        eprintln!("no pipeline statistics on this device: nothing counted");
        return;
    };
    // facets draws a virtual triangle per real one and view: counted.
    assert!(triangles > 0, "{stdout}");
    let interpolated = row("interpolated");
    if interpolated.last().map(String::as_str) == Some("-") {
        assert!(stdout.contains("-: not counted"), "{stdout}");
    } else {
        let n: u64 = interpolated[interpolated.len() - 2]
            .parse()
            .expect("a count");
        assert!(n > 0, "{stdout}");
    }
}

#[test]
fn a_bounces_flag_over_the_stencil_limit_is_refused_naming_the_flag() {
    // Two planar mirrors: the one bounce rule allows at most 63. Refused while
    // the scene is prepared, so this needs no Vulkan.
    let scene = concat!(env!("CARGO_MANIFEST_DIR"), "/scenes/two_mirrors.toml");
    for args in [
        vec!["render", scene, "--bounces", "64", "-o", "out.png"],
        vec![
            "render",
            scene,
            "--bounces",
            "64",
            "--compare",
            "-o",
            "out.png",
        ],
        vec!["reference", scene, "--bounces", "64", "-o", "out.png"],
        vec!["bench", scene, "--bounces", "0,64"],
    ] {
        let dir = tempfile::tempdir().unwrap();
        let out = Command::new(env!("CARGO_BIN_EXE_mirage"))
            .current_dir(dir.path())
            .args(&args)
            .output()
            .unwrap();
        let stderr = String::from_utf8_lossy(&out.stderr);
        assert_eq!(out.status.code(), Some(2), "{args:?}: {stderr}");
        assert!(
            stderr.contains("--bounces 64") && stderr.contains("at most 63"),
            "{args:?}: the message names the flag and the limit: {stderr}"
        );
        let written: Vec<_> = std::fs::read_dir(dir.path()).unwrap().collect();
        assert!(written.is_empty(), "{args:?} wrote {written:?}");
    }
}

#[test]
fn more_lights_than_the_device_can_shade_are_refused_naming_the_file_and_key() {
    // The lights live in one uniform buffer of at most 64 KiB: 2046 of them.
    let dir = tempfile::tempdir().unwrap();
    let mut scene = String::from(
        "[camera]\neye = [0.0, 1.0, 3.0]\ntarget = [0.0, 0.0, 0.0]\n\n\
         [[object]]\nprimitive = \"cube\"\n",
    );
    for i in 0..2100 {
        scene.push_str(&format!(
            "\n[[light]]\ntype = \"point\"\nposition = [{}.0, 3.0, 0.0]\nintensity = 0.001\n",
            i % 7
        ));
    }
    render_is_refused(
        &dir,
        "many_lights.toml",
        &scene,
        &["many_lights.toml: light:", "2100 lights", "at most 2046"],
    );
}

/// Renders `scene`, written to `file` in `dir`, and checks that it is
/// refused as bad input (exit 2), with a message holding each of `says`
/// and no output written.
fn render_is_refused(dir: &tempfile::TempDir, file: &str, scene: &str, says: &[&str]) {
    std::fs::write(dir.path().join(file), scene).unwrap();
    let out = Command::new(env!("CARGO_BIN_EXE_mirage"))
        .current_dir(dir.path())
        .args(["render", file, "--size", "32x18", "-o", "out.png"])
        .output()
        .unwrap();
    if no_vulkan_here(&out) {
        return;
    }
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(2), "bad input: {stderr}");
    for needle in says {
        assert!(
            stderr.contains(needle),
            "the message says {needle:?}: {stderr}"
        );
    }
    assert!(!dir.path().join("out.png").exists(), "no output written");
}

/// The showcase, its meshes and textures found from anywhere, edited by `edit`.
fn showcase_with(edit: impl Fn(String) -> String) -> String {
    let scenes = concat!(env!("CARGO_MANIFEST_DIR"), "/scenes");
    let scene = std::fs::read_to_string(format!("{scenes}/showcase.toml"))
        .unwrap()
        .replace("\"meshes/", &format!("\"{scenes}/meshes/"))
        .replace("\"textures/", &format!("\"{scenes}/textures/"));
    edit(scene)
}

#[test]
fn a_frame_that_needs_too_many_maps_or_placed_vertices_is_refused() {
    // Explosion maps of 4096² for each of the knot's curved views: 1.8 GiB
    // a frame, over the 256 MiB a frame may hold.
    let dir = tempfile::tempdir().unwrap();
    let maps = showcase_with(|s| {
        s.replace(
            "technique = \"explosion\"",
            "technique = \"explosion\"\nresolution = 4096",
        )
    });
    assert!(maps.contains("resolution = 4096"));
    render_is_refused(
        &dir,
        "maps.toml",
        &maps,
        &["maps.toml", "reflect.resolution", "at most 256 MiB"],
    );
    // Edges of 1 cm: 2.5 GiB of placed vertices a frame, over 512 MiB.
    let placed = showcase_with(|s| s.replace("bounces = 3\n", "bounces = 3\nmax_edge = 0.01\n"));
    assert!(placed.contains("max_edge = 0.01"));
    render_is_refused(
        &dir,
        "placed.toml",
        &placed,
        &["placed.toml", "render.max_edge", "at most 512 MiB"],
    );
}

#[test]
fn a_max_edge_too_small_for_memory_is_refused_before_splitting() {
    // 0.0005 would split the showcase's knot alone into tens of millions of
    // vertices: refused at once, naming the file and key, nothing written.
    let dir = tempfile::tempdir().unwrap();
    let scene = showcase_with(|s| s.replace("bounces = 3\n", "bounces = 3\nmax_edge = 0.0005\n"));
    assert!(scene.contains("max_edge = 0.0005"));
    render_is_refused(
        &dir,
        "fine.toml",
        &scene,
        &["fine.toml: render.max_edge:", "at most 16777216"],
    );
}

#[test]
fn render_compare_writes_the_image_reference_and_heatmap_and_prints_flip() {
    let dir = tempfile::tempdir().unwrap();
    let scene = concat!(env!("CARGO_MANIFEST_DIR"), "/scenes/floor_mirror.toml");
    let out = Command::new(env!("CARGO_BIN_EXE_mirage"))
        .current_dir(dir.path())
        .env("MIRAGE_VALIDATION", "1")
        .args(["render", scene, "--size", "96x54", "--compare", "-o"])
        .arg(dir.path().join("x.png"))
        .output()
        .unwrap();
    let stdout = String::from_utf8_lossy(&out.stdout);
    let stderr = String::from_utf8_lossy(&out.stderr);
    if no_vulkan_here(&out) {
        return;
    }
    assert_eq!(out.status.code(), Some(0), "stderr: {stderr}");
    for name in ["x.png", "x-reference.png", "x-flip.png"] {
        let image = image::open(dir.path().join(name))
            .unwrap_or_else(|e| panic!("{name}: {e}"))
            .to_rgb8();
        assert_eq!(image.dimensions(), (96, 54), "{name}");
    }
    let flip: f32 = stdout
        .split("FLIP mean ")
        .nth(1)
        .and_then(|rest| rest.split_whitespace().next())
        .and_then(|v| v.parse().ok())
        .unwrap_or_else(|| panic!("no FLIP figure in: {stdout}"));
    // The stencil mirror agrees with the reference on this scene to FLIP
    // about 0.0025 (at 320x180); a broken comparison or mirror is far above.
    assert!(flip < 0.01, "FLIP {flip} against the reference: {stdout}");
    assert!(
        !stderr.contains("validation"),
        "validation messages: {stderr}"
    );
}

/// A GPU that does not finish in time is an error naming the fix (exit 1),
/// not a hang and not a crash: what the GPU may still use is left alive
/// (`Context::is_stuck`), the process ends without tearing the driver down
/// under its running threads, and no image is written. Two cases: a wait
/// that times out at the first upload, and one that times out in a frame.
#[test]
fn a_stuck_gpu_is_an_error_not_a_crash() {
    for (scene, timeout) in [("chrome_gourd", "0.000001"), ("showcase", "0.5")] {
        let dir = tempfile::tempdir().unwrap();
        let path = format!("{}/scenes/{scene}.toml", env!("CARGO_MANIFEST_DIR"));
        let out = Command::new(env!("CARGO_BIN_EXE_mirage"))
            .current_dir(dir.path())
            .args(["render", &path, "-o", "out.png", "--size", "320x180"])
            .env("MIRAGE_GPU_TIMEOUT", timeout)
            .output()
            .unwrap();
        let stderr = String::from_utf8_lossy(&out.stderr);
        if no_vulkan_here(&out) {
            return;
        }
        assert_eq!(
            out.status.code(),
            Some(1),
            "{scene}: an exit status, not a signal: {stderr}"
        );
        assert!(
            stderr.contains("did not finish") && stderr.contains("MIRAGE_GPU_TIMEOUT"),
            "{scene}: {stderr}"
        );
        assert!(!dir.path().join("out.png").exists());
    }
}

/// Renders a small scene with its pipeline cache in `cache`; returns stderr.
fn render_with_cache(cache: &std::path::Path, out_dir: &std::path::Path) -> Option<String> {
    let scene = concat!(env!("CARGO_MANIFEST_DIR"), "/tests/scenes/prim_cube.toml");
    let out = Command::new(env!("CARGO_BIN_EXE_mirage"))
        .current_dir(out_dir)
        .env("MIRAGE_CACHE_DIR", cache)
        .args([
            "render",
            scene,
            "-o",
            "cube.png",
            "--size",
            "32x24",
            "--validate",
        ])
        .output()
        .unwrap();
    if no_vulkan_here(&out) {
        return None;
    }
    let stderr = String::from_utf8_lossy(&out.stderr).into_owned();
    assert_eq!(out.status.code(), Some(0), "stderr: {stderr}");
    Some(stderr)
}

/// The one cache file in `cache`, checked to be a whole, valid cache.
fn valid_cache_file(cache: &std::path::Path) -> std::path::PathBuf {
    let files: Vec<_> = std::fs::read_dir(cache)
        .unwrap()
        .map(|e| e.unwrap().path())
        .collect();
    assert_eq!(files.len(), 1, "one cache file and no temporary: {files:?}");
    let bytes = std::fs::read(&files[0]).unwrap();
    mirage::gpu::pipeline_cache::unwrap_file(&bytes).expect("the cache file is valid");
    files[0].clone()
}

#[test]
fn a_corrupt_pipeline_cache_is_ignored_with_a_warning_and_replaced() {
    let out_dir = tempfile::tempdir().unwrap();
    let cache = tempfile::tempdir().unwrap();
    let Some(first) = render_with_cache(cache.path(), out_dir.path()) else {
        return;
    };
    assert!(!first.contains("pipeline cache"), "first run: {first}");
    let file = valid_cache_file(cache.path());
    let good = std::fs::read(&file).unwrap();
    let mut flipped = good.clone();
    *flipped.last_mut().unwrap() ^= 0x40;
    let damaged: [(&str, Vec<u8>); 4] = [
        ("garbage", b"not a pipeline cache at all".to_vec()),
        ("empty", Vec::new()),
        ("cut short", good[..good.len() - 3].to_vec()),
        ("bit flipped", flipped),
    ];
    for (what, bytes) in damaged {
        std::fs::write(&file, &bytes).unwrap();
        let stderr = render_with_cache(cache.path(), out_dir.path()).unwrap();
        assert!(
            stderr.contains("ignoring the pipeline cache")
                && stderr.contains(&*file.to_string_lossy()),
            "{what}: a warning naming the file: {stderr}"
        );
        assert_eq!(valid_cache_file(cache.path()), file, "{what}: replaced");
        let again = render_with_cache(cache.path(), out_dir.path()).unwrap();
        assert!(
            !again.contains("pipeline cache"),
            "{what}, after replacing: {again}"
        );
    }
}

/// A directory (or FIFO, or device) where the cache file goes is left
/// alone: one warning, exit 0, nothing written beside it (it was "ignored
/// ... it will be replaced", then "could not write", on every run). A cache
/// directory that is a regular file says so.
#[test]
fn a_pipeline_cache_that_is_not_a_file_is_left_alone() {
    let cache = tempfile::tempdir().unwrap();
    let out = tempfile::tempdir().unwrap();
    let Some(_) = render_with_cache(cache.path(), out.path()) else {
        return;
    };
    let file = valid_cache_file(cache.path());
    std::fs::remove_file(&file).unwrap();
    std::fs::create_dir(&file).unwrap();
    let stderr = render_with_cache(cache.path(), out.path()).unwrap();
    assert_eq!(stderr.matches("not a regular file").count(), 1, "{stderr}");
    assert!(!stderr.contains("could not write"), "{stderr}");
    assert!(file.is_dir());
    assert_eq!(
        std::fs::read_dir(cache.path()).unwrap().count(),
        1,
        "nothing beside it"
    );
    let plain = cache.path().join("plain");
    std::fs::write(&plain, b"x").unwrap();
    let stderr = render_with_cache(&plain, out.path()).unwrap();
    assert!(stderr.contains("is not a directory"), "{stderr}");
}

/// A `MIRAGE_VALIDATION` that is neither on nor off says so (a typo left the
/// layer off silently), and a `MIRAGE_DEVICE` that is not UTF-8 is refused
/// as naming no device (it was ignored); nor is a format override that is
/// not UTF-8 (it was taken for unset).
#[test]
fn odd_environment_values_are_not_ignored_silently() {
    let scene = concat!(env!("CARGO_MANIFEST_DIR"), "/tests/scenes/prim_cube.toml");
    let dir = tempfile::tempdir().unwrap();
    let run = |key: &str, value: &std::ffi::OsStr| {
        Command::new(env!("CARGO_BIN_EXE_mirage"))
            .current_dir(dir.path())
            .env_remove("MIRAGE_VALIDATION")
            .env(key, value)
            .args(["render", scene, "-o", "out.png", "--size", "16x9"])
            .output()
            .unwrap()
    };
    let out = run("MIRAGE_VALIDATION", "maybe".as_ref());
    if no_vulkan_here(&out) {
        return;
    }
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(0), "{stderr}");
    assert!(
        stderr.contains("MIRAGE_VALIDATION=\"maybe\" is neither on"),
        "{stderr}"
    );
    use std::os::unix::ffi::OsStrExt;
    let out = run("MIRAGE_DEVICE", std::ffi::OsStr::from_bytes(b"\xff"));
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(2), "{stderr}");
    assert!(stderr.contains("matches no device"), "{stderr}");
    let out = run(
        "MIRAGE_HDR_FORMAT",
        std::ffi::OsStr::from_bytes(b"rgba16f\xff"),
    );
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(0), "{stderr}");
    assert!(
        stderr.contains("ignoring MIRAGE_HDR_FORMAT=rgba16f"),
        "{stderr}"
    );
}
