//! The `gpu` module's targets for the coming techniques, on the device with
//! validation on: cube maps rendered with multiview and face by face, an
//! integer ID target, and a uniform buffer read at dynamic offsets. Every
//! texel is checked exactly, and every test fails on any validation message
//! (leak reports at device destruction included).

mod common;

use std::sync::Arc;

use ash::vk;
use common::gpu;
use mirage::gpu::commands::{submit_once, transition, Transition};
use mirage::gpu::descriptors::{dynamic_stride, DescriptorSet, SetLayout};
use mirage::gpu::pipeline::{AttachmentOutput, Blend, GraphicsDesc, Pipeline, PipelineLayout};
use mirage::gpu::readback::{
    layer_bytes, layers_readback_buffer, record_host_barrier, record_layer_copy, words,
};
use mirage::gpu::rendering::{
    begin_rendering, end_rendering, AttachmentSet, ColorAttachment, ColorLoad,
};
use mirage::gpu::shaders::spirv;
use mirage::gpu::{Buffer, Context, Image, ImageDesc};

/// Runs `body` on a fresh validated context, then drops everything (the
/// context last) and fails on any validation message.
fn validated<T>(body: impl FnOnce(&Arc<Context>) -> T) -> Option<T> {
    let ctx = gpu()?;
    let counts = ctx.validation();
    let value = body(&ctx);
    drop(ctx);
    assert_eq!(
        (counts.errors(), counts.warnings()),
        (0, 0),
        "validation errors / warnings (see the log above)"
    );
    Some(value)
}

/// Every dynamic state of mirage's pipelines, set to "draw everything":
/// `scissor` is the part of `extent` drawn into.
fn plain_state(device: &ash::Device, cmd: vk::CommandBuffer, extent: vk::Extent2D) {
    let viewport = vk::Viewport {
        x: 0.0,
        y: 0.0,
        width: extent.width as f32,
        height: extent.height as f32,
        min_depth: 0.0,
        max_depth: 1.0,
    };
    let faces = vk::StencilFaceFlags::FRONT_AND_BACK;
    let keep = vk::StencilOp::KEEP;
    // SAFETY: cmd is recording and the bound pipeline declares these states dynamic.
    unsafe {
        device.cmd_set_viewport(cmd, 0, &[viewport]);
        device.cmd_set_scissor(cmd, 0, &[extent.into()]);
        device.cmd_set_cull_mode(cmd, vk::CullModeFlags::NONE);
        device.cmd_set_front_face(cmd, vk::FrontFace::COUNTER_CLOCKWISE);
        device.cmd_set_depth_test_enable(cmd, false);
        device.cmd_set_depth_write_enable(cmd, false);
        device.cmd_set_depth_compare_op(cmd, vk::CompareOp::ALWAYS);
        device.cmd_set_stencil_test_enable(cmd, false);
        device.cmd_set_stencil_op(cmd, faces, keep, keep, keep, vk::CompareOp::ALWAYS);
        device.cmd_set_stencil_compare_mask(cmd, faces, 0xff);
        device.cmd_set_stencil_write_mask(cmd, faces, 0xff);
        device.cmd_set_stencil_reference(cmd, faces, 0);
    }
}

/// A pipeline without vertex buffers or depth drawing into `format`.
fn pipeline(
    ctx: &Arc<Context>,
    layout: &PipelineLayout,
    shaders: (&[u8], &[u8]),
    format: vk::Format,
    view_mask: u32,
) -> Pipeline {
    let formats = [format];
    let desc = GraphicsDesc {
        vertex: shaders.0,
        fragment: shaders.1,
        vertices: None,
        color_formats: &formats,
        depth_format: None,
        color_write: true,
        blend: Blend::Off,
        per_attachment: &[AttachmentOutput::REPLACE],
        view_mask,
        constants: &[],
    };
    Pipeline::graphics(ctx, layout, &desc).unwrap()
}

/// After rendering: every layer of `image` from attachment to copy source,
/// copied to the host. Returns the texels of each layer as 32-bit words.
fn read_layers(
    ctx: &Arc<Context>,
    image: &Image,
    record: impl FnOnce(vk::CommandBuffer),
) -> Vec<Vec<u32>> {
    let device = ctx.device();
    let buffer = layers_readback_buffer(ctx, image).unwrap();
    let bytes = layer_bytes(image).unwrap();
    let layers = image.desc().layers;
    submit_once(ctx, "a test pass", |cmd| {
        transition(
            device,
            cmd,
            image.handle(),
            image.desc().full_range(),
            Transition::COLOR_ATTACHMENT,
        );
        record(cmd);
        transition(
            device,
            cmd,
            image.handle(),
            image.desc().full_range(),
            Transition {
                old: vk::ImageLayout::COLOR_ATTACHMENT_OPTIMAL,
                new: vk::ImageLayout::TRANSFER_SRC_OPTIMAL,
                src_stage: vk::PipelineStageFlags2::COLOR_ATTACHMENT_OUTPUT,
                src_access: vk::AccessFlags2::COLOR_ATTACHMENT_WRITE,
                dst_stage: vk::PipelineStageFlags2::COPY,
                dst_access: vk::AccessFlags2::TRANSFER_READ,
            },
        );
        for layer in 0..layers {
            record_layer_copy(device, cmd, image, layer, &buffer, u64::from(layer) * bytes)?;
        }
        record_host_barrier(device, cmd);
        Ok(())
    })
    .unwrap();
    let all = buffer.read().unwrap();
    all.chunks_exact(bytes as usize).map(words).collect()
}

/// The colour `shaders/gpu_test/face_*.frag` give face `f`, as an RGBA8 word.
fn face_color(f: u32) -> u32 {
    u32::from_le_bytes([
        (40 * f + 15) as u8,
        (250 - 35 * f) as u8,
        (17 * f + 3) as u8,
        255,
    ])
}

const CUBE_SIZE: u32 = 8;
const ALL_FACES: u32 = 0b11_1111;

/// Renders the six faces of a cube map, with one multiview pass or six
/// single-layer passes, and reads them back.
fn cube_faces(ctx: &Arc<Context>, multiview: bool) -> Vec<Vec<u32>> {
    let device = ctx.device();
    let format = vk::Format::R8G8B8A8_UNORM;
    let desc =
        ImageDesc::cube_target(CUBE_SIZE, format).with_usage(vk::ImageUsageFlags::TRANSFER_SRC);
    let image = Image::new(ctx, "cube", desc).unwrap();
    let layout = PipelineLayout::new(ctx, &[], 4).unwrap();
    let (fragment, mask) = if multiview {
        (spirv::GPU_TEST_FACE_VIEW_FRAG, ALL_FACES)
    } else {
        (spirv::GPU_TEST_FACE_PUSH_FRAG, 0)
    };
    let pipe = pipeline(
        ctx,
        &layout,
        (spirv::BASE_FULLSCREEN_VERT, fragment),
        format,
        mask,
    );
    let extent = desc.extent;
    let clear = ColorLoad::Clear([0.0; 4]);
    read_layers(ctx, &image, |cmd| {
        let draw = |face: u32| {
            plain_state(device, cmd, extent);
            // SAFETY: cmd is recording inside a scope matching the pipeline.
            unsafe {
                device.cmd_bind_pipeline(cmd, vk::PipelineBindPoint::GRAPHICS, pipe.handle());
                device.cmd_push_constants(
                    cmd,
                    layout.handle(),
                    mirage::gpu::descriptors::STAGES,
                    0,
                    &face.to_le_bytes(),
                );
                device.cmd_draw(cmd, 3, 1, 0, 0);
            }
        };
        if multiview {
            let colors = [ColorAttachment::new(image.view(), clear)];
            let set = AttachmentSet::new(extent, &colors).with_view_mask(ALL_FACES);
            begin_rendering(device, cmd, &set);
            draw(0);
            end_rendering(device, cmd);
        } else {
            for face in 0..6 {
                let view = image.layer_view(face).unwrap();
                let colors = [ColorAttachment::new(view, clear)];
                begin_rendering(device, cmd, &AttachmentSet::new(extent, &colors));
                draw(face);
                end_rendering(device, cmd);
            }
        }
    })
}

fn check_faces(faces: &[Vec<u32>], how: &str) {
    assert_eq!(faces.len(), 6);
    for (f, texels) in faces.iter().enumerate() {
        let want = face_color(f as u32);
        assert_eq!(texels.len(), (CUBE_SIZE * CUBE_SIZE) as usize);
        if let Some(i) = texels.iter().position(|&t| t != want) {
            panic!(
                "{how}: face {f} texel {i} is {:08x}, expected {want:08x}",
                texels[i]
            );
        }
    }
}

#[test]
fn cube_faces_render_in_one_multiview_pass_and_in_six_passes() {
    validated(|ctx| {
        assert_eq!(
            ImageDesc::cube_target(4, vk::Format::R8G8B8A8_UNORM)
                .full_range()
                .layer_count,
            6
        );
        check_faces(&cube_faces(ctx, false), "six single-layer passes");
        // Regardless of MIRAGE_NO_MULTIVIEW: the device feature decides.
        if !ctx.multiview_feature() {
            eprintln!(
                "SKIPPED the multiview half: {} lacks multiview",
                ctx.device_name()
            );
            return;
        }
        // Recorded and validated even where the driver is known to get it
        // wrong; its pixels are checked wherever it is trusted.
        let faces = cube_faces(ctx, true);
        if ctx.multiview_trusted() {
            check_faces(&faces, "one multiview pass");
        } else {
            eprintln!(
                "NOT CHECKED: {} is known to misrender multiview (first texel per face {:08x?})",
                ctx.device_name(),
                faces.iter().map(|f| f[0]).collect::<Vec<_>>()
            );
        }
    });
}

/// The triangles of `shaders/gpu_test/ids.vert`, in pixels of a 16×16 target.
const TRIANGLES: [[(f64, f64); 3]; 3] = [
    [(1.0, 1.0), (9.0, 1.0), (1.0, 7.0)],
    [(15.0, 2.0), (15.0, 14.0), (10.0, 14.0)],
    [(2.0, 15.0), (8.0, 9.0), (8.0, 15.0)],
];
const ID_BASE: u32 = 0xABC0_0000;
const ID_CLEAR: u32 = 0x1234_5678;

/// The ID pixel centre `(x, y)` must hold, or `None` where the centre lies
/// exactly on an edge (the rasteriser's tie-break rule decides there).
fn expected_id(x: u32, y: u32) -> Option<u32> {
    let p = (f64::from(x) + 0.5, f64::from(y) + 0.5);
    for (t, tri) in TRIANGLES.iter().enumerate() {
        let edge =
            |a: (f64, f64), b: (f64, f64)| (b.0 - a.0) * (p.1 - a.1) - (b.1 - a.1) * (p.0 - a.0);
        let e = [
            edge(tri[0], tri[1]),
            edge(tri[1], tri[2]),
            edge(tri[2], tri[0]),
        ];
        let (inside, on_or_inside) = (
            e.iter().all(|&v| v > 0.0) || e.iter().all(|&v| v < 0.0),
            e.iter().all(|&v| v >= 0.0) || e.iter().all(|&v| v <= 0.0),
        );
        if inside {
            return Some(ID_BASE + t as u32 + 1);
        }
        if on_or_inside {
            return None;
        }
    }
    Some(ID_CLEAR)
}

#[test]
fn an_r32_uint_target_holds_exact_ids_per_triangle() {
    validated(|ctx| {
        let device = ctx.device();
        let image = Image::new(ctx, "ids", ImageDesc::id_target(16, 16)).unwrap();
        let layout = PipelineLayout::new(ctx, &[], 4).unwrap();
        let shaders = (spirv::GPU_TEST_IDS_VERT, spirv::GPU_TEST_IDS_FRAG);
        let pipe = pipeline(ctx, &layout, shaders, vk::Format::R32_UINT, 0);
        let extent = image.desc().extent;
        let texels = read_layers(ctx, &image, |cmd| {
            let colors = [ColorAttachment::new(
                image.view(),
                ColorLoad::ClearUint([ID_CLEAR, 0, 0, 0]),
            )];
            begin_rendering(device, cmd, &AttachmentSet::new(extent, &colors));
            plain_state(device, cmd, extent);
            // SAFETY: cmd is recording inside a scope matching the pipeline.
            unsafe {
                device.cmd_bind_pipeline(cmd, vk::PipelineBindPoint::GRAPHICS, pipe.handle());
                device.cmd_draw(cmd, 9, 1, 0, 0);
            }
            end_rendering(device, cmd);
        })
        .remove(0);
        let mut seen = [0u32; 4];
        for y in 0..16 {
            for x in 0..16 {
                let got = texels[(y * 16 + x) as usize];
                let Some(want) = expected_id(x, y) else {
                    continue;
                };
                assert_eq!(got, want, "pixel ({x}, {y}): {got:#x}, expected {want:#x}");
                seen[if want == ID_CLEAR {
                    0
                } else {
                    (want - ID_BASE) as usize
                }] += 1;
            }
        }
        // Each triangle and the background were checked at several pixels.
        assert!(
            seen.iter().all(|&n| n >= 10),
            "pixels checked per ID: {seen:?}"
        );
    });
}

#[test]
fn a_dynamic_uniform_buffer_is_read_at_two_offsets_in_one_pass() {
    validated(|ctx| {
        let device = ctx.device();
        let ty = vk::DescriptorType::UNIFORM_BUFFER_DYNAMIC;
        let stride = dynamic_stride(ctx, ty, 16);
        let colors: [[u8; 4]; 2] = [[255, 0, 51, 255], [0, 102, 255, 255]];
        let mut data = vec![0u8; 2 * stride as usize];
        for (i, c) in colors.iter().enumerate() {
            let floats: Vec<u8> = c
                .iter()
                .flat_map(|&v| (f32::from(v) / 255.0).to_le_bytes())
                .collect();
            let at = i * stride as usize;
            data[at..at + 16].copy_from_slice(&floats);
        }
        let buffer =
            Buffer::with_data(ctx, "views", &data, vk::BufferUsageFlags::UNIFORM_BUFFER).unwrap();
        let set_layout = SetLayout::new(ctx, &[(ty, 1)]).unwrap();
        let set = DescriptorSet::new(ctx, &set_layout).unwrap();
        set.write_uniform_dynamic(0, buffer.handle(), 16);
        let layout = PipelineLayout::new(ctx, &[&set_layout], 4).unwrap();
        let format = vk::Format::R8G8B8A8_UNORM;
        let shaders = (
            spirv::BASE_FULLSCREEN_VERT,
            spirv::GPU_TEST_DYNAMIC_UBO_FRAG,
        );
        let pipe = pipeline(ctx, &layout, shaders, format, 0);
        let image = Image::new(ctx, "halves", ImageDesc::output_target(8, 4)).unwrap();
        let extent = image.desc().extent;
        let texels = read_layers(ctx, &image, |cmd| {
            let targets = [ColorAttachment::new(image.view(), ColorLoad::Discard)];
            begin_rendering(device, cmd, &AttachmentSet::new(extent, &targets));
            plain_state(device, cmd, extent);
            // SAFETY: cmd is recording inside a scope matching the pipeline.
            unsafe {
                device.cmd_bind_pipeline(cmd, vk::PipelineBindPoint::GRAPHICS, pipe.handle())
            };
            for half in 0..2u32 {
                let scissor = vk::Rect2D {
                    offset: vk::Offset2D {
                        x: (half * 4) as i32,
                        y: 0,
                    },
                    extent: vk::Extent2D {
                        width: 4,
                        height: 4,
                    },
                };
                set.bind_graphics(
                    cmd,
                    layout.handle(),
                    0,
                    &[(u64::from(half) * stride) as u32],
                );
                // SAFETY: as above; the set is bound.
                unsafe {
                    device.cmd_set_scissor(cmd, 0, &[scissor]);
                    device.cmd_draw(cmd, 3, 1, 0, 0);
                }
            }
            end_rendering(device, cmd);
        })
        .remove(0);
        for y in 0..4 {
            for x in 0..8 {
                let want = u32::from_le_bytes(colors[x / 4]);
                let got = texels[y * 8 + x];
                assert_eq!(
                    got, want,
                    "pixel ({x}, {y}): {got:08x}, expected {want:08x}"
                );
            }
        }
    });
}
