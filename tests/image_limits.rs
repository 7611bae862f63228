//! A `reflect.resolution` or `refract.resolution` the device cannot make an
//! image of is refused before anything is allocated, naming the file, the
//! key and the object (it was "GPU memory allocation failed", exit 1).

mod common;

use std::process::Command;

const SCENES: &str = concat!(env!("CARGO_MANIFEST_DIR"), "/scenes");

/// `scene` from `scenes/` with its texture paths made absolute and the
/// line `technique = "FROM"` replaced by `to`.
fn edited(scene: &str, from: &str, to: &str) -> String {
    let text = std::fs::read_to_string(format!("{SCENES}/{scene}.toml"))
        .unwrap()
        .replace("\"textures/", &format!("\"{SCENES}/textures/"));
    let line = format!("technique = \"{from}\"");
    assert!(text.contains(&line), "{scene} has {line}");
    text.replacen(&line, to, 1)
}

fn refused(scene: &str, says: &[&str]) {
    let dir = tempfile::tempdir().unwrap();
    std::fs::write(dir.path().join("s.toml"), scene).unwrap();
    let out = Command::new(env!("CARGO_BIN_EXE_mirage"))
        .current_dir(dir.path())
        .env("MIRAGE_VALIDATION", "1")
        .args(["render", "s.toml", "--size", "32x18", "-o", "out.png"])
        .output()
        .unwrap();
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(2), "{stderr}");
    for needle in says {
        assert!(stderr.contains(needle), "says {needle:?}: {stderr}");
    }
    assert!(!dir.path().join("out.png").exists(), "no output written");
}

#[test]
fn images_the_device_cannot_make_are_refused_naming_the_key() {
    let Some(ctx) = common::gpu() else {
        return;
    };
    // The six faces side by side: 49 152 texels wide, more than any device's
    // largest image.
    refused(
        &edited(
            "glass_ball_1m",
            "envmap-pixel",
            "technique = \"envmap-pixel\"\nresolution = 16384",
        ),
        &[
            "s.toml: refract.resolution:",
            "object `glass ball`",
            "largest image side",
            "at most",
        ],
    );
    // A 16384² RGBA32F mirror texture is 4 GiB in one allocation.
    let texture = edited(
        "wall_mirror",
        "stencil",
        "technique = \"texture\"\nresolution = 16384",
    );
    // Bytes per texel of the device's HDR target (RGBA16F where RGBA32F
    // cannot be blended).
    let texel: u64 = if ctx.hdr_format() == ash::vk::Format::R16G16B16A16_SFLOAT {
        8
    } else {
        16
    };
    if 16384 * 16384 * texel > ctx.max_allocation() {
        refused(
            &texture,
            &[
                "s.toml: reflect.resolution:",
                "object `wall mirror`",
                "in one allocation",
            ],
        );
    } else {
        eprintln!("this device allocates 4 GiB at once: the texture case does not apply");
    }
    // 11 000² fits one allocation on lavapipe (1.8 GiB) but not, with its
    // depth, the 2 GiB lavapipe reports as its memory.
    let total = 11_000u64 * 11_000 * (texel + 8);
    if total > ctx.device_memory() && 11_000 * 11_000 * texel <= ctx.max_allocation() {
        refused(
            &texture.replace("resolution = 16384", "resolution = 11000"),
            &[
                "s.toml: reflect.resolution:",
                "object `wall mirror`",
                "memory this device has",
            ],
        );
    }
}
