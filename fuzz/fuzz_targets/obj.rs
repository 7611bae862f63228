//! The OBJ/MTL path: the input is split at its first NUL byte into an OBJ
//! file and the MTL file it may name (`m.mtl`), loaded through a scene that
//! uses the mesh with a material of its own. Any input gives a scene or an
//! error, never a panic.
#![no_main]

mod scratch;

use libfuzzer_sys::fuzz_target;

const SCENE: &str = "[camera]\neye = [0.0, 1.0, 4.0]\ntarget = [0.0, 0.0, 0.0]\n\
                     [[object]]\nmesh = \"m.obj\"\n";

fuzz_target!(|data: &[u8]| {
    let (obj, mtl) = match data.iter().position(|&b| b == 0) {
        Some(i) => (&data[..i], &data[i + 1..]),
        None => (data, &[][..]),
    };
    std::fs::write(scratch::dir().join("m.obj"), obj).unwrap();
    std::fs::write(scratch::dir().join("m.mtl"), mtl).unwrap();
    scratch::load(SCENE);
});
