//! `MIRAGE_NO_MULTIVIEW=1` turns multiview off for the renderer's choice
//! while the device feature stays on. Its own test binary, holding this one
//! test, because it sets the variable for the whole process.

mod common;

use common::gpu;

#[test]
fn the_env_switch_turns_multiview_off_but_leaves_the_feature() {
    // Set before any context exists; no other test shares this process.
    std::env::set_var("MIRAGE_NO_MULTIVIEW", "1");
    let Some(ctx) = gpu() else { return };
    let counts = ctx.validation();
    assert!(!ctx.has_multiview(), "MIRAGE_NO_MULTIVIEW=1 was ignored");
    // What the device offers is unchanged, so view masks stay valid to test.
    let (feature, trusted) = (ctx.multiview_feature(), ctx.multiview_trusted());
    eprintln!(
        "{}: multiview feature {feature}, trusted {trusted}",
        ctx.device_name()
    );
    assert!(feature || !trusted);
    drop(ctx);
    assert_eq!(counts.total(), 0);
}
