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

fn cases() -> Vec<Case> {
    let tri = "v 0 0 0\nv 1 0 0\nv 0 1 0\n";
    vec![
        case("unknown key", "[[object]]\nprimitive = \"cube\"\ncolr = 1\n", &["object[0].colr", "unknown field"]),
        case("unknown top-level table", "[camra]\neye = [0, 0, 0]\n", &["camra"]),
        case("TOML syntax error", "[[object]\nprimitive = \"cube\"\n", &["line 4"]),
        case("wrong type", "[materials.red]\ndiffuse = [1.0, \"x\", 0.0]\n", &["materials.red.diffuse", "invalid type"]),
        case("NaN", "[[object]]\nprimitive = \"cube\"\ntranslate = [0.0, nan, 0.0]\n", &["object[0].translate", "finite"]),
        case("infinity", "[render]\nambient = [inf, 0.0, 0.0]\n", &["render.ambient", "finite"]),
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
        with_file(case("OBJ face index out of range", "[[object]]\nmesh = \"far.obj\"\n", &["object[0].mesh", "far.obj"]), "far.obj", format!("{tri}f 1 2 9\n")),
        with_file(case("OBJ normal index out of range", "[[object]]\nmesh = \"n.obj\"\n", &["object[0].mesh", "n.obj"]), "n.obj", format!("{tri}vn 0 0 1\nf 1//1 2//4 3//1\n")),
        with_file(case("OBJ zero-area face", "[[object]]\nmesh = \"flat.obj\"\n", &["object[0].mesh", "zero area"]), "flat.obj", "v 0 0 0\nv 1 0 0\nv 2 0 0\nf 1 2 3\n"),
        with_file(case("OBJ without faces", "[[object]]\nmesh = \"empty.obj\"\n", &["object[0].mesh", "no faces"]), "empty.obj", tri),
        with_file(case("OBJ with a missing MTL", "[[object]]\nmesh = \"m.obj\"\n", &["object[0].mesh", "MTL"]), "m.obj", format!("mtllib gone.mtl\n{tri}usemtl Gold\nf 1 2 3\n")),
        case("missing texture", "[materials.red]\ntexture = \"nothere.png\"\n", &["materials.red.texture", "nothere.png"]),
        with_file(case("corrupt texture", "[materials.red]\ntexture = \"t.png\"\n", &["materials.red.texture", "t.png"]), "t.png", "this is not a png"),
        with_file(case("texture over the size limit", "[materials.red]\ntexture = \"wide.png\"\n", &["materials.red.texture", "wide.png"]), "wide.png", huge_png()),
        with_args(case("--size not WxH", "", &["--size", "WxH"]), &["--size", "10by10"]),
        with_args(case("--size zero", "", &["--size", "between 1 and"]), &["--size", "0x10"]),
        with_args(case("output not a PNG", "", &["out.jpg", ".png"]), &["-o", "out.jpg"]),
        with_args(case("output directory missing", "", &["no/such/dir", "does not exist"]), &["-o", "no/such/dir/out.png"]),
        with_args(case("unknown flag", "", &["--frobnicate"]), &["--frobnicate"]),
        with_args(case("--refract with a reflection technique", "", &["--refract", "explosion"]), &["--refract", "explosion"]),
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
