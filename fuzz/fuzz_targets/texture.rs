//! The texture path: the input is a texture file (PNG, JPEG or anything the
//! decoder may sniff) used by a material. Any input gives a scene or an
//! error, never a panic.
#![no_main]

mod scratch;

use libfuzzer_sys::fuzz_target;

const SCENE: &str = "[camera]\neye = [0.0, 1.0, 4.0]\ntarget = [0.0, 0.0, 0.0]\n\
                     [materials.t]\ntexture = \"t.png\"\n\
                     [[object]]\nprimitive = \"cube\"\nmaterial = \"t\"\n";

fuzz_target!(|data: &[u8]| {
    std::fs::write(scratch::dir().join("t.png"), data).unwrap();
    scratch::load(SCENE);
});
