//! Bad input of every kind: a clear error naming the file and the key, exit
//! status 2, no panic, and no output file. These fail before any GPU work.

use std::path::Path;
use std::process::Command;

const HEADER: &str = "[camera]\neye = [0.0, 1.0, 4.0]\ntarget = [0.0, 0.0, 0.0]\n";

struct Case {
    name: &'static str,
    scene: String,
    /// Extra files next to the scene: (relative path, contents).
    files: Vec<(&'static str, Vec<u8>)>,
    /// Extra CLI arguments after the scene.
    args: Vec<&'static str>,
    /// Every one of these must appear in stderr.
    expect: Vec<&'static str>,
}

fn case(name: &'static str, body: &str, expect: &[&'static str]) -> Case {
    Case {
        name,
        scene: format!("{HEADER}{body}"),
        files: vec![],
        args: vec![],
        expect: expect.to_vec(),
    }
}

fn with_file(mut c: Case, path: &'static str, data: impl Into<Vec<u8>>) -> Case {
    c.files.push((path, data.into()));
    c
}

fn with_args(mut c: Case, args: &[&'static str]) -> Case {
    c.args = args.to_vec();
    c
}

fn huge_png() -> Vec<u8> {
    let img = image::RgbImage::new(20000, 1);
    let mut bytes = Vec::new();
    img.write_to(
        &mut std::io::Cursor::new(&mut bytes),
        image::ImageFormat::Png,
    )
    .unwrap();
    bytes
}

/// A scene of `n` materials, each with a texture of its own, and an object
/// of each material.
fn textures(n: usize) -> Case {
    let mut c = case(
        "more textures than a scene may use",
        "",
        &["texture", "at most 16 distinct textures"],
    );
    let png = {
        let mut bytes = Vec::new();
        image::RgbImage::new(2, 2)
            .write_to(
                &mut std::io::Cursor::new(&mut bytes),
                image::ImageFormat::Png,
            )
            .unwrap();
        bytes
    };
    for i in 0..n {
        c.scene += &format!(
            "[materials.m{i:02}]\ntexture = \"t{i:02}.png\"\n[[object]]\nprimitive = \"cube\"\nmaterial = \"m{i:02}\"\n"
        );
        // Case's paths are static: these few bytes live as long as the test.
        c.files.push((
            Box::leak(format!("t{i:02}.png").into_boxed_str()),
            png.clone(),
        ));
    }
    c
}

fn cases() -> Vec<Case> {
    let tri = "v 0 0 0\nv 1 0 0\nv 0 1 0\n";
    vec![
        case("unknown key", "[[object]]\nprimitive = \"cube\"\ncolr = 1\n", &["object[0].colr", "unknown field"]),
        case("unknown top-level table", "[camra]\neye = [0, 0, 0]\n", &["camra"]),
        case("TOML syntax error", "[[object]\nprimitive = \"cube\"\n", &["line 4"]),
        case("wrong type", "[materials.red]\ndiffuse = [1.0, \"x\", 0.0]\n", &["materials.red.diffuse", "invalid type"]),
        case("NaN", "[[object]]\nprimitive = \"cube\"\ntranslate = [0.0, nan, 0.0]\n", &["object[0].translate", "finite"]),
        case("infinity", "[render]\nambient = [inf, 0.0, 0.0]\n", &["render.ambient", "finite"]),
        Case {
            scene: "[camera]\neye = [1e30, 1.0, 4.0]\ntarget = [0.0, 0.0, 0.0]\n".into(),
            ..case("huge eye", "", &["camera.eye", "too coarse"])
        },
        case("huge scale", "[[object]]\nprimitive = \"cube\"\nscale = 1e30\n", &["object[0].scale", "too coarse"]),
        case("huge translate", "[[object]]\nprimitive = \"cube\"\ntranslate = [0.0, 3e20, 0.0]\n", &["object[0].translate", "too coarse"]),
        case("tiny near", "near = 1e-8\n", &["camera.near", "far / near"]),
        case("tiny fov", "fov_y = 1e-7\n", &["camera.fov_y", "precision"]),
        case("negative colour", "[render]\nbackground = [-0.1, 0.0, 0.0]\n", &["render.background", "negative"]),
        case("zero-length up", "up = [0.0, 0.0, 0.0]\n", &["camera.up", "zero length"]),
        Case {
            name: "eye equals target",
            scene: "[camera]\neye = [1.0, 1.0, 1.0]\ntarget = [1.0, 1.0, 1.0]\n".into(),
            files: vec![],
            args: vec![],
            expect: vec!["camera.target", "camera.eye"],
        },
        case("zero width", "[render]\nwidth = 0\n", &["render.width", "out of range"]),
        case("negative bounces", "[render]\nbounces = -1\n", &["render.bounces"]),
        case("unknown primitive", "[[object]]\nprimitive = \"cone\"\n", &["object[0].primitive", "cone"]),
        case("mesh and primitive", "[[object]]\nprimitive = \"cube\"\nmesh = \"a.obj\"\n", &["object[0].primitive", "not both"]),
        case("no geometry", "[[object]]\nname = \"ghost\"\n", &["object[0].mesh"]),
        case("zero scale", "[[object]]\nprimitive = \"cube\"\nscale = [1.0, 0.0, 1.0]\n", &["object[0].scale", "zero"]),
        case("an array of four numbers", "[[object]]\nprimitive = \"cube\"\ntranslate = [0.0, 1.0, 0.0, 100.0]\n", &["object[0].translate", "invalid length 4", "length 3"]),
        case("a colour of four numbers", "[materials.red]\ndiffuse = [1.0, 0.0, 0.0, 1.0]\n", &["materials.red.diffuse", "invalid length 4"]),
        case("a light position of four numbers", "[[light]]\ntype = \"point\"\nposition = [0.0, 3.0, 0.0, 1.0]\n", &["light[0].position", "invalid length 4"]),
        textures(17),
        case("bad scale shape", "[[object]]\nprimitive = \"cube\"\nscale = [1.0, 2.0]\n", &["object[0].scale", "3 numbers"]),
        case("segments on a cube", "[[object]]\nprimitive = \"cube\"\nsegments = 8\n", &["object[0].segments"]),
        case("too few segments", "[[object]]\nprimitive = \"sphere\"\nsegments = 2\n", &["object[0].segments", "out of range"]),
        case("unknown material", "[[object]]\nprimitive = \"cube\"\nmaterial = \"gold\"\n", &["object[0].material", "gold"]),
        case("point light without position", "[[light]]\ntype = \"point\"\n", &["light[0].position"]),
        case("directional light with zero direction", "[[light]]\ntype = \"directional\"\ndirection = [0.0, 0.0, 0.0]\n", &["light[0].direction", "zero length"]),
        case(
            "bounces beyond the stencil depth",
            "[render]\nbounces = 200\n[[object]]\nprimitive = \"plane\"\n[object.reflect]\n[[object]]\nprimitive = \"plane\"\nrotate = [90.0, 0.0, 0.0]\n[object.reflect]\n",
            &["render.bounces", "63"],
        ),
        case("unknown light type", "[[light]]\ntype = \"spot\"\n", &["light[0].type", "spot"]),
        case("negative ior", "[materials.glass]\nior = -1.0\n", &["materials.glass.ior"]),
        case("unknown technique", "[[object]]\nprimitive = \"plane\"\n[object.reflect]\ntechnique = \"raytrace\"\n", &["object[0].reflect.technique", "raytrace", "stencil"]),
        case("technique that does not fit", "[[object]]\nname = \"floor\"\nprimitive = \"plane\"\n[object.reflect]\ntechnique = \"explosion\"\n", &["object[0].reflect.technique", "explosion", "planar", "floor"]),
        case("missing mesh file", "[[object]]\nmesh = \"nothere.obj\"\n", &["object[0].mesh", "nothere.obj"]),
        with_file(case("malformed OBJ", "[[object]]\nmesh = \"bad.obj\"\n", &["object[0].mesh", "bad.obj"]), "bad.obj", "v 0 0 zero\nf 1 2 3\n"),
        with_file(case("OBJ face index out of range", "[[object]]\nmesh = \"far.obj\"\n", &["object[0].mesh", "far.obj", "line 4", "vertex index 9", "3 `v` lines"]), "far.obj", format!("{tri}f 1 2 9\n")),
        with_file(case("OBJ normal index out of range", "[[object]]\nmesh = \"n.obj\"\n", &["object[0].mesh", "n.obj", "line 5", "normal index 4"]), "n.obj", format!("{tri}vn 0 0 1\nf 1//1 2//4 3//1\n")),
        with_file(case("OBJ zero-area face", "[[object]]\nmesh = \"flat.obj\"\n", &["object[0].mesh", "flat.obj", "zero area"]), "flat.obj", "v 0 0 0\nv 1 0 0\nv 2 0 0\nf 1 2 3\n"),
        with_file(case("OBJ without faces", "[[object]]\nmesh = \"empty.obj\"\n", &["object[0].mesh", "no faces"]), "empty.obj", tri),
        with_file(case("OBJ with a missing MTL", "[[object]]\nmesh = \"m.obj\"\n", &["object[0].mesh", "MTL"]), "m.obj", format!("mtllib gone.mtl\n{tri}usemtl Gold\nf 1 2 3\n")),
        with_file(with_file(case("OBJ usemtl naming no MTL material", "[[object]]\nmesh = \"typo.obj\"\n", &["object[0].mesh", "typo.obj", "usemtl Glod", "Gold"]), "typo.obj", format!("mtllib m.mtl\n{tri}usemtl Glod\nf 1 2 3\n")), "m.mtl", "newmtl Gold\nKd 1 0.8 0\n"),
        case("missing texture", "[materials.red]\ntexture = \"nothere.png\"\n", &["materials.red.texture", "nothere.png"]),
        with_file(case("corrupt texture", "[materials.red]\ntexture = \"t.png\"\n", &["materials.red.texture", "t.png"]), "t.png", "this is not a png"),
        with_file(case("texture over the size limit", "[materials.red]\ntexture = \"wide.png\"\n", &["materials.red.texture", "wide.png", "20000x1", "16384"]), "wide.png", huge_png()),
        with_args(case("--size not WxH", "", &["--size", "WxH"]), &["--size", "10by10"]),
        with_args(case("--size zero", "", &["--size", "between 1 and 16384"]), &["--size", "0x10"]),
        with_args(case("--size too wide", "", &["--size", "between 1 and 16384"]), &["--size", "20000x10"]),
        with_args(case("--size beyond a u32", "", &["--size", "between 1 and 16384"]), &["--size", "99999999999x10"]),
        with_args(case("output not a PNG", "", &["out.jpg", ".png"]), &["-o", "out.jpg"]),
        with_args(case("output directory missing", "", &["no/such/dir", "does not exist"]), &["-o", "no/such/dir/out.png"]),
        with_args(case("unknown flag", "", &["--frobnicate"]), &["--frobnicate"]),
        with_args(case("--refract with a reflection technique", "", &["--refract", "explosion"]), &["--refract", "explosion"]),
        with_args(case("--reflect that fits no object", "[[object]]\nprimitive = \"plane\"\n[object.reflect]\n", &["--reflect envmap", "no curved reflector"]), &["--reflect", "envmap"]),
        with_args(case("--refract that fits no object", "[[object]]\nprimitive = \"cube\"\n", &["--refract exact", "no planar refractor"]), &["--refract", "exact"]),
        with_args(case("--reflect with an unknown technique", "", &["--reflect", "mirrorball"]), &["--reflect", "mirrorball"]),
    ]
}

fn run_case(c: &Case, dir: &Path) -> Result<(), String> {
    std::fs::write(dir.join("scene.toml"), &c.scene).unwrap();
    for (path, data) in &c.files {
        std::fs::write(dir.join(path), data).unwrap();
    }
    let mut args = vec!["render", "scene.toml"];
    if !c.args.contains(&"-o") {
        args.extend(["-o", "out.png"]);
    }
    args.extend(&c.args);
    let out = Command::new(env!("CARGO_BIN_EXE_mirage"))
        .args(&args)
        .current_dir(dir)
        .output()
        .unwrap();
    let stderr = String::from_utf8_lossy(&out.stderr);
    let mut problems = Vec::new();
    if out.status.code() != Some(2) {
        problems.push(format!("exit status {:?}, want 2", out.status.code()));
    }
    if stderr.contains("panicked") {
        problems.push("it panicked".into());
    }
    // Scene errors name the scene file; flag errors name the flag.
    let names_file = c.args.is_empty()
        && !stderr.contains("scene.toml")
        && !c.files.iter().any(|(p, _)| stderr.contains(p));
    if names_file {
        problems.push("the message names no file".into());
    }
    for want in &c.expect {
        if !stderr.contains(want) {
            problems.push(format!("stderr lacks `{want}`"));
        }
    }
    let written: Vec<_> = std::fs::read_dir(dir)
        .unwrap()
        .flatten()
        .map(|e| e.file_name().to_string_lossy().into_owned())
        .filter(|n| {
            n.ends_with(".png") && !c.files.iter().any(|(p, _)| p == n) || n.ends_with(".tmp")
        })
        .collect();
    if !written.is_empty() {
        problems.push(format!("output was written: {written:?}"));
    }
    if problems.is_empty() {
        Ok(())
    } else {
        Err(format!(
            "{}: {} — stderr was: {}",
            c.name,
            problems.join("; "),
            stderr.trim()
        ))
    }
}

#[test]
fn every_bad_input_is_a_clear_error_with_exit_2_and_no_output() {
    let cases = cases();
    assert!(cases.len() >= 15);
    let mut failures = Vec::new();
    for c in &cases {
        let dir = tempfile::tempdir().unwrap();
        if let Err(e) = run_case(c, dir.path()) {
            failures.push(e);
        }
    }
    assert!(
        failures.is_empty(),
        "{} of {} cases failed:\n{}",
        failures.len(),
        cases.len(),
        failures.join("\n")
    );
}

#[test]
fn a_missing_scene_file_is_exit_2() {
    let dir = tempfile::tempdir().unwrap();
    let out = Command::new(env!("CARGO_BIN_EXE_mirage"))
        .args(["render", "nothere.toml"])
        .current_dir(dir.path())
        .output()
        .unwrap();
    assert_eq!(out.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&out.stderr).contains("nothere.toml"));
}

/// Runs mirage with `args` in `dir`, killing it (and failing) after 20 s:
/// a special file must be refused, never read until killed or blocked on.
fn run_bounded(dir: &Path, args: &[&str]) -> (Option<i32>, String) {
    let mut child = Command::new(env!("CARGO_BIN_EXE_mirage"))
        .args(args)
        .current_dir(dir)
        // As on a headless CI machine (the test command runs under Xvfb):
        // a bad scene must be named before the display is looked for.
        .env_remove("DISPLAY")
        .env_remove("WAYLAND_DISPLAY")
        .stdout(std::process::Stdio::null())
        .stderr(std::process::Stdio::piped())
        .spawn()
        .unwrap();
    let start = std::time::Instant::now();
    loop {
        if let Some(status) = child.try_wait().unwrap() {
            let mut stderr = String::new();
            use std::io::Read;
            child
                .stderr
                .take()
                .unwrap()
                .read_to_string(&mut stderr)
                .unwrap();
            return (status.code(), stderr);
        }
        if start.elapsed() > std::time::Duration::from_secs(20) {
            let _ = child.kill();
            let _ = child.wait();
            panic!("mirage {args:?} was still running after 20 s");
        }
        std::thread::sleep(std::time::Duration::from_millis(20));
    }
}

fn mkfifo(path: &Path) {
    use std::os::unix::ffi::OsStrExt;
    let c = std::ffi::CString::new(path.as_os_str().as_bytes()).unwrap();
    // SAFETY: a valid NUL-terminated path.
    assert_eq!(unsafe { libc::mkfifo(c.as_ptr(), 0o644) }, 0, "mkfifo");
}

/// FIFOs, devices and directories given as a scene, mesh, texture or image
/// are refused at once with exit 2 and a message naming the file: a FIFO
/// would block for ever, /dev/zero would be read until the process is killed.
#[test]
fn special_files_are_refused_at_once() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    mkfifo(&d.join("pipe.toml"));
    mkfifo(&d.join("pipe.obj"));
    mkfifo(&d.join("pipe.png"));
    mkfifo(&d.join("pipe.mtl"));
    let obj = "mtllib pipe.mtl\nv 0 0 0\nv 1 0 0\nv 0 1 0\nusemtl m\nf 1 2 3\n";
    std::fs::write(d.join("fifo_mtl.obj"), obj).unwrap();
    std::os::unix::fs::symlink("/dev/urandom", d.join("noise.png")).unwrap();
    std::os::unix::fs::symlink("/dev/zero", d.join("zero.obj")).unwrap();
    std::fs::create_dir(d.join("folder.toml")).unwrap();
    let mesh = |m: &str| format!("{HEADER}[[object]]\nmesh = \"{m}\"\n");
    let texture = |t: &str| {
        format!("{HEADER}[materials.m]\ntexture = \"{t}\"\n[[object]]\nprimitive = \"cube\"\nmaterial = \"m\"\n")
    };
    for (name, text) in [
        ("fifo_mesh.toml", mesh("pipe.obj")),
        ("zero_mesh.toml", mesh("zero.obj")),
        ("fifo_mtl.toml", mesh("fifo_mtl.obj")),
        ("fifo_texture.toml", texture("pipe.png")),
        ("noise_texture.toml", texture("noise.png")),
    ] {
        std::fs::write(d.join(name), text).unwrap();
    }
    // A capture run whose index.json is a FIFO: diff must not fall back to
    // its PNGs (losing the index's thresholds) nor block reading it.
    std::fs::create_dir(d.join("run")).unwrap();
    mkfifo(&d.join("run/index.json"));
    image::RgbImage::new(4, 4)
        .save(d.join("run/a.png"))
        .unwrap();
    std::fs::create_dir(d.join("base")).unwrap();
    image::RgbImage::new(4, 4)
        .save(d.join("base/a.png"))
        .unwrap();
    let cases: [(&[&str], &str); 11] = [
        (&["reference", "fifo_mtl.toml", "-o", "out.png"], "pipe.mtl"),
        (&["diff", "base", "run"], "run/index.json"),
        (&["render", "pipe.toml", "-o", "out.png"], "pipe.toml"),
        (&["render", "/dev/zero", "-o", "out.png"], "/dev/zero"),
        (&["render", "folder.toml", "-o", "out.png"], "folder.toml"),
        (&["reference", "pipe.toml", "-o", "out.png"], "pipe.toml"),
        (&["render", "fifo_mesh.toml", "-o", "out.png"], "pipe.obj"),
        (&["render", "zero_mesh.toml", "-o", "out.png"], "zero.obj"),
        (
            &["render", "fifo_texture.toml", "-o", "out.png"],
            "pipe.png",
        ),
        (
            &["render", "noise_texture.toml", "-o", "out.png"],
            "noise.png",
        ),
        (&["compare", "pipe.png", "noise.png"], "pipe.png"),
    ];
    for (args, file) in cases {
        let (code, stderr) = run_bounded(d, args);
        assert_eq!(code, Some(2), "{args:?}: exit status; stderr: {stderr}");
        assert!(
            stderr.contains(file) && stderr.contains("not a regular file"),
            "{args:?}: the message names {file} and says why: {stderr}"
        );
        assert!(!d.join("out.png").exists(), "{args:?} wrote an image");
    }
}

/// Input larger than its documented limit is refused by size, naming the file.
#[test]
fn an_oversized_scene_file_is_refused() {
    let dir = tempfile::tempdir().unwrap();
    let big = dir.path().join("big.toml");
    let file = std::fs::File::create(&big).unwrap();
    file.set_len(mirage::output::MAX_SCENE_BYTES + 1).unwrap();
    let (code, stderr) = run_bounded(dir.path(), &["render", "big.toml"]);
    assert_eq!(code, Some(2), "stderr: {stderr}");
    assert!(
        stderr.contains("big.toml") && stderr.contains("MiB"),
        "{stderr}"
    );
}

/// Flags out of range are refused before any work, with exit 2 and the flag
/// named: a NaN duration would never end a scripted viewer run, a huge bounce
/// range would be expanded until memory runs out.
#[test]
fn bad_flags_are_refused_before_any_work() {
    let dir = tempfile::tempdir().unwrap();
    let scene = concat!(env!("CARGO_MANIFEST_DIR"), "/scenes/facing_mirrors.toml");
    let set = concat!(env!("CARGO_MANIFEST_DIR"), "/captures/smoke.toml");
    let cases: [(&[&str], &str); 16] = [
        // Checked before the display is looked for (CI has none).
        (&["view", "nothere.toml"], "nothere.toml"),
        (&["view", "--frames", "0"], "--frames"),
        (
            &["view", "--frames", "4", "--keyframe-at", "5"],
            "--keyframe-at 5",
        ),
        (
            &["view", "--frames", "4", "--keyframe-at", "0"],
            "--keyframe-at 0",
        ),
        (
            &["view", "--frames", "4", "--keyframes", "nodir/k.toml"],
            "nodir",
        ),
        (&["view", "--seconds", "NaN"], "--seconds"),
        (&["view", "--seconds=-1"], "--seconds"),
        (&["view", "--seconds", "0"], "--seconds"),
        (&["view", "--orbit", "NaN"], "--orbit"),
        (&["view", "--size", "0x0"], "--size"),
        // winit panicked opening an X11 window of a side over 65535.
        (&["view", "--size", "70000x10"], "'70000x10' for '--size"),
        (&["render", scene, "--size", "0x10"], "--size"),
        (&["bench", scene, "--bounces", "0-4294967295"], "--bounces"),
        (&["bench", scene, "--bounces", "0-200"], "bounces"),
        (
            &["capture", set, "-o", "out", "--frames-in-flight", "3"],
            "--frames-in-flight",
        ),
        (
            &["capture", set, "-o", "out", "--frames-in-flight", "0"],
            "--frames-in-flight",
        ),
    ];
    for (args, flag) in cases {
        let (code, stderr) = run_bounded(dir.path(), args);
        assert_eq!(code, Some(2), "{args:?}: stderr: {stderr}");
        assert!(stderr.contains(flag), "{args:?}: names {flag}: {stderr}");
    }
}

/// `accuracy` takes minutes: its output path, its --exclude rows and every
/// scene (with --size) are checked before the first scene is measured,
/// which prints `accuracy: SCENE` (they were checked after all of them).
#[test]
fn accuracy_refuses_bad_flags_before_measuring_anything() {
    let dir = tempfile::tempdir().unwrap();
    let floor = concat!(env!("CARGO_MANIFEST_DIR"), "/scenes/floor_mirror.toml");
    let here = dir.path().to_str().unwrap();
    // Run where scenes/ holds no scene file: `accuracy` alone measures nothing.
    std::fs::create_dir(dir.path().join("scenes")).unwrap();
    // An editor's lock file (a hidden, broken link) is not a scene.
    std::os::unix::fs::symlink("root@host.1234", dir.path().join("scenes/.#wall.toml")).unwrap();
    let cases: [(&[&str], &str); 7] = [
        (&["accuracy"], "scenes/ holds no *.toml"),
        (
            &["accuracy", floor, floor],
            "two scenes named `floor_mirror`",
        ),
        (&["accuracy", floor, "-o", "nowhere/x.md"], "nowhere"),
        (&["accuracy", floor, "-o", here], "is a directory"),
        (
            &["accuracy", floor, "--exclude", "floor_mirror/stencl"],
            "--exclude floor_mirror/stencl",
        ),
        (
            &["accuracy", floor, "--exclude", "floor/stencil"],
            "--exclude floor/stencil",
        ),
        (&["accuracy", floor, "nothere.toml"], "nothere.toml"),
    ];
    for (args, says) in cases {
        let (code, stderr) = run_bounded(dir.path(), args);
        assert_eq!(code, Some(2), "{args:?}: stderr: {stderr}");
        assert!(stderr.contains(says), "{args:?}: says {says}: {stderr}");
        assert!(
            !stderr.contains("accuracy:"),
            "{args:?}: measured nothing: {stderr}"
        );
    }
}

/// A name of megabytes is not echoed whole into the message.
#[test]
fn a_huge_unknown_name_is_shortened_in_the_message() {
    let dir = tempfile::tempdir().unwrap();
    let name = "m".repeat(1 << 20);
    let text = format!("{HEADER}[[object]]\nprimitive = \"cube\"\nmaterial = \"{name}\"\n");
    std::fs::write(dir.path().join("scene.toml"), text).unwrap();
    let (code, stderr) = run_bounded(dir.path(), &["render", "scene.toml"]);
    assert_eq!(code, Some(2), "{}", &stderr[..stderr.len().min(500)]);
    assert!(
        stderr.contains("object[0].material") && stderr.contains("1048576 bytes"),
        "{}",
        &stderr[..stderr.len().min(500)]
    );
    assert!(
        stderr.len() < 1000,
        "the message is {} bytes long",
        stderr.len()
    );
    // Elsewhere too: an unknown key, an object's name in a message, a mesh
    // path, each a megabyte long, give messages of a few kilobytes.
    let cases = [
        format!("{HEADER}[[object]]\nprimitive = \"cube\"\n{name} = 1\n"),
        format!("{HEADER}[[object]]\nname = \"{name}\"\nprimitive = \"plane\"\n[object.reflect]\ntechnique = \"explosion\"\n"),
        format!("{HEADER}[[object]]\nmesh = \"{name}.obj\"\n"),
    ];
    for text in cases {
        std::fs::write(dir.path().join("scene.toml"), text).unwrap();
        let (code, stderr) = run_bounded(dir.path(), &["render", "scene.toml"]);
        assert_eq!(code, Some(2), "{}", &stderr[..stderr.len().min(500)]);
        assert!(
            stderr.len() < 5000,
            "the message is {} bytes long",
            stderr.len()
        );
        assert!(
            stderr.contains("bytes in all"),
            "{}",
            &stderr[..stderr.len().min(500)]
        );
    }
}
