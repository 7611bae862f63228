//! Named presets for the dynamic depth, stencil and raster state, recorded
//! explicitly where each step of a technique needs them.

use ash::vk;

/// Depth test and write.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Depth {
    /// Test against the depth buffer.
    pub test: bool,
    /// Write depth.
    pub write: bool,
    /// Comparison when testing.
    pub compare: vk::CompareOp,
}

impl Depth {
    /// Ordinary opaque geometry: nearer fragments win.
    pub const OPAQUE: Depth = Depth {
        test: true,
        write: true,
        compare: vk::CompareOp::LESS,
    };
    /// A region's scene: nearer or equal fragments win, so among equal
    /// depths the last drawn (`interreflection::draw_region`).
    pub const NEAREST_LAST: Depth = Depth {
        test: true,
        write: true,
        compare: vk::CompareOp::LESS_OR_EQUAL,
    };
    /// Depth written unconditionally (resetting a region to the far plane).
    pub const OVERWRITE: Depth = Depth {
        test: true,
        write: true,
        compare: vk::CompareOp::ALWAYS,
    };
    /// Tested but not written (marking a visible surface).
    pub const TEST_ONLY: Depth = Depth {
        test: true,
        write: false,
        compare: vk::CompareOp::LESS,
    };
    /// No depth test or write (full-screen passes).
    pub const OFF: Depth = Depth {
        test: false,
        write: false,
        compare: vk::CompareOp::ALWAYS,
    };
}

/// Stencil test and update, for both faces. The test passes where
/// `(reference & compare_mask) op (stencil & compare_mask)`; passing fragments
/// apply `pass`, writing `reference & write_mask` for REPLACE. What the bits
/// mean is [`layout`].
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Stencil {
    /// Whether the stencil test runs.
    pub test: bool,
    /// Comparison with `reference`.
    pub compare: vk::CompareOp,
    /// Value compared and written.
    pub reference: u32,
    /// Bits compared.
    pub compare_mask: u32,
    /// Bits written.
    pub write_mask: u32,
    /// Operation when both the stencil and depth tests pass.
    pub pass: vk::StencilOp,
}

/// The one definition of the 8-bit stencil value.
///
/// | bits | meaning |
/// |---|---|
/// | 0–5 ([`layout::LEVEL`]) | portal level: the length of the portal path whose region the pixel is in (0: the camera's own view) |
/// | 6 ([`layout::REFRACTOR`]) | reserved for refractor regions, beside the mirror levels (a region that also keeps a second layer, such as water that reflects and refracts) |
/// | 7 ([`layout::FINISHED`]) | a finished region (`stencil-erase`): no later pass draws over it |
///
/// Level tests compare all eight bits, so a pixel with bit 6 or 7 set is in
/// no level's region.
pub mod layout {
    /// Portal levels: up to [`MAX_LEVEL`].
    pub const LEVEL: u32 = 0x3f;
    /// Reserved for refractor regions.
    pub const REFRACTOR: u32 = 0x40;
    /// A finished region.
    pub const FINISHED: u32 = 0x80;
    /// The deepest portal level, and so the most `render.bounces` there can be.
    pub const MAX_LEVEL: u32 = LEVEL;
}

use layout::FINISHED;

// The scene's bounce limit is the stencil's level range.
const _: () = assert!(crate::scene::MAX_BOUNCES == layout::MAX_LEVEL);

impl Stencil {
    /// No stencil test, stencil untouched.
    pub const OFF: Stencil = Stencil {
        test: false,
        compare: vk::CompareOp::ALWAYS,
        reference: 0,
        compare_mask: 0xff,
        write_mask: 0,
        pass: vk::StencilOp::KEEP,
    };

    /// Only where no finished mirror region is; stencil untouched.
    pub const UNFINISHED: Stencil = Stencil {
        test: true,
        compare: vk::CompareOp::EQUAL,
        reference: 0,
        compare_mask: FINISHED,
        write_mask: 0,
        pass: vk::StencilOp::KEEP,
    };

    /// Marks the mirror being drawn (stencil = 1) wherever no finished region is.
    pub const MARK_MIRROR: Stencil = Stencil {
        test: true,
        compare: vk::CompareOp::EQUAL,
        reference: 1,
        compare_mask: FINISHED,
        write_mask: 0xff,
        pass: vk::StencilOp::REPLACE,
    };

    /// Inside the marked mirror region, turning it into a finished region.
    pub const FINISH_MIRROR: Stencil = Stencil {
        test: true,
        compare: vk::CompareOp::EQUAL,
        reference: FINISHED | 1,
        compare_mask: !FINISHED & 0xff,
        write_mask: 0xff,
        pass: vk::StencilOp::REPLACE,
    };

    /// Where the stencil is `level`, raise it to `level + 1` (a mirror's region
    /// inside its parent's).
    pub const fn increment(level: u32) -> Stencil {
        Stencil {
            pass: vk::StencilOp::INCREMENT_AND_CLAMP,
            write_mask: 0xff,
            ..Stencil::equal(level)
        }
    }

    /// Where the stencil is `level`, lower it to `level - 1` (restoring the
    /// parent's region for the siblings).
    pub const fn decrement(level: u32) -> Stencil {
        Stencil {
            pass: vk::StencilOp::DECREMENT_AND_CLAMP,
            write_mask: 0xff,
            ..Stencil::equal(level)
        }
    }

    /// Only where the stencil is exactly `level`; stencil untouched.
    pub const fn equal(level: u32) -> Stencil {
        Stencil {
            test: true,
            compare: vk::CompareOp::EQUAL,
            reference: level,
            compare_mask: 0xff,
            write_mask: 0,
            pass: vk::StencilOp::KEEP,
        }
    }
}

/// Records the viewport (`area` of the target), the scissor (within it),
/// culling, winding, depth and stencil state.
pub fn record(
    device: &ash::Device,
    cmd: vk::CommandBuffer,
    area: vk::Rect2D,
    scissor: vk::Rect2D,
    front: vk::FrontFace,
    depth: Depth,
    stencil: Stencil,
) {
    // A negative-height viewport puts NDC y = +1 at the top of the image, so
    // projection matrices and winding keep their right-handed, y-up meaning.
    let (origin, extent) = (area.offset, area.extent);
    let viewport = vk::Viewport {
        x: origin.x as f32,
        y: (origin.y + extent.height as i32) as f32,
        width: extent.width as f32,
        height: -(extent.height as f32),
        min_depth: 0.0,
        max_depth: 1.0,
    };
    let faces = vk::StencilFaceFlags::FRONT_AND_BACK;
    // SAFETY: cmd is recording and the bound pipeline declares these states dynamic.
    unsafe {
        device.cmd_set_viewport(cmd, 0, &[viewport]);
        device.cmd_set_scissor(cmd, 0, &[scissor]);
        device.cmd_set_cull_mode(cmd, vk::CullModeFlags::BACK);
        device.cmd_set_front_face(cmd, front);
        device.cmd_set_depth_test_enable(cmd, depth.test);
        device.cmd_set_depth_write_enable(cmd, depth.write);
        device.cmd_set_depth_compare_op(cmd, depth.compare);
        device.cmd_set_stencil_test_enable(cmd, stencil.test);
        device.cmd_set_stencil_op(
            cmd,
            faces,
            vk::StencilOp::KEEP,
            stencil.pass,
            vk::StencilOp::KEEP,
            stencil.compare,
        );
        device.cmd_set_stencil_compare_mask(cmd, faces, stencil.compare_mask);
        device.cmd_set_stencil_write_mask(cmd, faces, stencil.write_mask);
        device.cmd_set_stencil_reference(cmd, faces, stencil.reference);
    }
}
