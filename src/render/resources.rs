//! GPU resources built once per scene: geometry, materials, lights, textures
//! and the descriptor set every scene draw binds.

use std::sync::Arc;

use ash::vk;

use super::curved::{curved_triangles, triangle_bytes};
use super::gpu_data::{frame_bytes, light_bytes, material_bytes, Std430, LIGHT_BYTES};
use super::shading::{self, Shading};
use super::subdivision;
use crate::error::{Error, Result};
use crate::gpu::descriptors::{DescriptorSet, SetLayout};
use crate::gpu::pipeline::VertexLayout;
use crate::gpu::{upload, Buffer, Context, Image, Sampler, TexelView};
use crate::scene::Scene;

/// Textures one scene may use (`MAX_TEXTURES` in scene_data.glsl): 16 is the
/// smallest `maxPerStageDescriptorSamplers` Vulkan allows. Loading a scene
/// refuses more; the renderer checks again for scenes built in code.
pub use crate::scene::MAX_TEXTURES;

/// Position, normal, uv: 32 bytes per vertex.
pub const SCENE_VERTEX: VertexLayout = VertexLayout {
    stride: 32,
    attributes: &[
        (0, vk::Format::R32G32B32_SFLOAT, 0),
        (1, vk::Format::R32G32B32_SFLOAT, 12),
        (2, vk::Format::R32G32_SFLOAT, 24),
    ],
};

/// A drawable piece of the scene: one object's slice of the shared index
/// buffer (the whole object, or a range of its triangles that a portal took).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Piece {
    /// The object it belongs to (`Scene::objects` index).
    pub object: usize,
    /// First index in the index buffer.
    pub first_index: u32,
    /// Number of indices.
    pub index_count: u32,
    /// Added to each index.
    pub vertex_offset: i32,
    /// Material index.
    pub material: u32,
}

/// Geometry split finer, for passes that move vertices non-linearly.
pub struct FineGeometry {
    /// `vertices` as RGBA32F texels, two a vertex, which the placement
    /// pass reads (dropped before them).
    texels: TexelView,
    /// Vertices of every object, subdivided.
    pub vertices: Buffer,
    /// How many.
    pub vertex_count: u32,
    /// Their indices.
    pub indices: Buffer,
    /// One piece per scene object, in scene order.
    pub objects: Vec<Piece>,
    /// Per object, where each of its triangles' grids starts in its piece
    /// (and, last, the piece's index count).
    starts: Vec<Vec<u32>>,
    /// The longest edge they were split to.
    pub max_edge: f32,
}

impl FineGeometry {
    /// The subdivided vertices of object `object`: `first..end`.
    pub fn vertex_range(&self, object: usize) -> (u32, u32) {
        let first = self.objects[object].vertex_offset as u32;
        let end = self
            .objects
            .get(object + 1)
            .map_or(self.vertex_count, |next| next.vertex_offset as u32);
        (first, end)
    }

    /// The subdivided copy of `piece`, a run of whole triangles of an
    /// object whose unsplit piece is `whole`.
    pub fn piece(&self, whole: &Piece, piece: &Piece) -> Piece {
        let object = self.objects[piece.object];
        let starts = &self.starts[piece.object];
        let first = ((piece.first_index - whole.first_index) / 3) as usize;
        let end = first + (piece.index_count / 3) as usize;
        Piece {
            first_index: object.first_index + starts[first],
            index_count: starts[end] - starts[first],
            ..object
        }
    }
}

/// Everything a scene needs on the GPU.
pub struct SceneResources {
    /// World-space bounds of each scene object, for culling draws.
    pub bounds: Vec<(glam::Vec3, glam::Vec3)>,
    /// All objects' vertices.
    pub vertices: Buffer,
    /// All objects' indices.
    pub indices: Buffer,
    /// One piece per scene object, in scene order (whole objects).
    pub objects: Vec<Piece>,
    /// The scene subdivided to `render.max_edge`, when it has planar
    /// refractors or curved reflectors (whose `exact`, `interpolated` and
    /// `explosion` techniques move every vertex on its own, so a long
    /// straight edge must become many short ones to bend).
    pub fine: Option<FineGeometry>,
    /// Set 0 of every scene pipeline.
    pub set: DescriptorSet,
    /// Its layout.
    pub set_layout: SetLayout,
    /// The specialization constants of every shader that shades the scene
    /// (`include/shading.glsl`), per shading variant: the number of lights,
    /// then the variant's terms ([`Shading::constants`]).
    shading_constants: [[u32; 3]; Shading::COUNT],
    /// Per scene material, its shading variant.
    pub material_shading: Vec<Shading>,
    /// The variants the scene's materials use, by index.
    pub used_shadings: [bool; Shading::COUNT],
    // Kept alive for the descriptor set.
    _frame: Buffer,
    _materials: Buffer,
    _lights: Buffer,
    _curved_texels: TexelView,
    _curved: Buffer,
    _textures: Vec<Image>,
    _sampler: Sampler,
}

impl SceneResources {
    /// The specialization constants of a pipeline that shades with `variant`.
    pub fn shading_constants(&self, variant: Shading) -> &[u32] {
        &self.shading_constants[variant.index()]
    }

    /// How many vertices the subdivided scene has (0 without one).
    pub fn fine_vertices(&self) -> u32 {
        self.fine.as_ref().map_or(0, |f| f.vertex_count)
    }

    /// Uploads `scene`.
    pub fn new(ctx: &Arc<Context>, scene: &Scene) -> Result<SceneResources> {
        let bounds = scene.objects.iter().map(|o| o.mesh.bounds()).collect();
        check_lights(ctx, scene)?;
        check_textures(ctx, scene)?;
        let Geometry {
            vertices,
            indices,
            pieces: objects,
            ..
        } = geometry(ctx, scene, None)?;
        // Planar refractors (`exact`) and curved reflectors (`interpolated`,
        // `explosion`; any of them, as the viewer can switch) bend edges.
        let bends = scene.objects.iter().any(|o| {
            o.refract.is_some_and(|r| r.technique.is_planar())
                || o.reflect.is_some_and(|r| !r.technique.is_planar())
        });
        let fine = if bends {
            let max_edge = subdivision::max_edge(scene)?;
            let g = geometry(ctx, scene, Some(max_edge))?;
            let vertex_count = (g.vertices.size() / u64::from(SCENE_VERTEX.stride)) as u32;
            log::info!(
                "subdivided scene (max_edge {max_edge:.3}): {vertex_count} vertices, {} triangles",
                g.indices.size() / 12
            );
            Some(FineGeometry {
                texels: TexelView::new(ctx, &g.vertices, vk::Format::R32G32B32A32_SFLOAT)?,
                vertices: g.vertices,
                vertex_count,
                indices: g.indices,
                objects: g.pieces,
                starts: g.starts,
                max_edge,
            })
        } else {
            None
        };
        let fine_vertices = fine.as_ref().map_or(0, |f| f.vertex_count);
        let frame = Buffer::with_data(
            ctx,
            "frame",
            &frame_bytes(fine_vertices),
            vk::BufferUsageFlags::STORAGE_BUFFER,
        )?;
        let lights = Buffer::with_data(
            ctx,
            "lights",
            &light_bytes(scene),
            vk::BufferUsageFlags::UNIFORM_BUFFER,
        )?;
        let materials = Buffer::with_data(
            ctx,
            "materials",
            &material_bytes(scene),
            vk::BufferUsageFlags::STORAGE_BUFFER,
        )?;
        let mut textures = Vec::with_capacity(scene.textures.len() + 1);
        // Slots no material uses still need a valid image: a 1×1 white one.
        textures.push(upload::texture_rgba8(ctx, "white", 1, 1, &[255; 4])?);
        for t in &scene.textures {
            textures.push(upload::texture_rgba8(
                ctx,
                &t.path.to_string_lossy(),
                t.width,
                t.height,
                &t.rgba,
            )?);
        }
        let curved = Buffer::with_data(
            ctx,
            "curved reflector triangles",
            &triangle_bytes(&curved_triangles(scene)),
            vk::BufferUsageFlags::UNIFORM_TEXEL_BUFFER,
        )?;
        let curved_texels = TexelView::new(ctx, &curved, vk::Format::R32G32B32A32_SFLOAT)?;
        let sampler = Sampler::bilinear_repeat(ctx)?;
        let set_layout = SetLayout::new(
            ctx,
            &[
                (vk::DescriptorType::STORAGE_BUFFER, 1),
                (vk::DescriptorType::STORAGE_BUFFER, 1),
                (
                    vk::DescriptorType::COMBINED_IMAGE_SAMPLER,
                    MAX_TEXTURES as u32,
                ),
                (vk::DescriptorType::UNIFORM_TEXEL_BUFFER, 1),
                (vk::DescriptorType::UNIFORM_TEXEL_BUFFER, 1),
                (vk::DescriptorType::UNIFORM_BUFFER, 1),
            ],
        )?;
        let set = DescriptorSet::new(ctx, &set_layout)?;
        set.write_storage_buffer(0, frame.handle());
        set.write_storage_buffer(1, materials.handle());
        // Scene texture i sits in slot i; the white image fills the rest.
        let views: Vec<vk::ImageView> = (0..MAX_TEXTURES)
            .map(|i| textures.get(i + 1).unwrap_or(&textures[0]).view())
            .collect();
        set.write_textures(2, sampler.handle(), &views);
        set.write_texel_buffer(3, curved_texels.handle());
        // The subdivided vertices, which the placement pass reads (any
        // texel buffer where there are none: a binding must be valid).
        let fine_texels = fine
            .as_ref()
            .map_or(curved_texels.handle(), |f| f.texels.handle());
        set.write_texel_buffer(4, fine_texels);
        set.write_buffer(
            5,
            vk::DescriptorType::UNIFORM_BUFFER,
            lights.handle(),
            0,
            vk::WHOLE_SIZE,
        );
        let material_shading: Vec<Shading> = scene.materials.iter().map(Shading::of).collect();
        Ok(SceneResources {
            vertices,
            indices,
            objects,
            bounds,
            fine,
            set,
            set_layout,
            shading_constants: std::array::from_fn(|i| {
                let [textured, specular] = Shading::from_index(i).constants();
                [scene.lights.len() as u32, textured, specular]
            }),
            used_shadings: shading::used(&material_shading),
            material_shading,
            _frame: frame,
            _materials: materials,
            _lights: lights,
            _curved_texels: curved_texels,
            _curved: curved,
            _textures: textures,
            _sampler: sampler,
        })
    }
}

/// Limits only known once there is a device.
fn check_textures(ctx: &Context, scene: &Scene) -> Result<()> {
    if scene.textures.len() > MAX_TEXTURES {
        return Err(Error::input(
            &scene.source,
            "materials",
            format!(
                "the scene uses {} textures; at most {MAX_TEXTURES} are supported",
                scene.textures.len()
            ),
        ));
    }
    let max = ctx.limits().max_image_dimension2_d;
    for t in &scene.textures {
        if t.width > max || t.height > max {
            return Err(Error::input(
                &t.path,
                "size",
                format!(
                    "{}x{} is larger than this device's maximum texture size {max}",
                    t.width, t.height
                ),
            ));
        }
    }
    Ok(())
}

/// Refuses more lights than one uniform buffer of at most 64 KiB holds
/// (16 bytes of ambient, then [`LIGHT_BYTES`] a light and one unused):
/// 2046, whatever the device allows beyond, since the light loop is
/// unrolled into every shading pipeline.
fn check_lights(ctx: &Context, scene: &Scene) -> Result<()> {
    let range = (ctx.limits().max_uniform_buffer_range as usize).min(64 << 10);
    let most = (range - 16) / LIGHT_BYTES - 1;
    if scene.lights.len() > most {
        return Err(Error::input(
            &scene.source,
            "light",
            format!(
                "the scene has {} lights; the rasterizer shades at most {most}",
                scene.lights.len()
            ),
        ));
    }
    Ok(())
}

/// What [`geometry`] uploads.
struct Geometry {
    vertices: Buffer,
    indices: Buffer,
    /// One per object.
    pieces: Vec<Piece>,
    /// Per object, where each triangle's grid starts (empty when not split).
    starts: Vec<Vec<u32>>,
}

/// Vertex and index buffers of every object, each mesh split to
/// `max_edge` when given.
fn geometry(ctx: &Arc<Context>, scene: &Scene, max_edge: Option<f32>) -> Result<Geometry> {
    let mut starts = Vec::new();
    let (mut vertex_bytes, mut index_bytes) = (Std430::default(), Std430::default());
    let mut draws = Vec::with_capacity(scene.objects.len());
    let (mut base_vertex, mut first_index) = (0u32, 0u32);
    for (index, object) in scene.objects.iter().enumerate() {
        let split;
        let mesh = match max_edge {
            Some(e) => {
                let (mesh, first) = object.mesh.subdivided_with_starts(e);
                split = mesh;
                starts.push(first);
                &split
            }
            None => &object.mesh,
        };
        for v in mesh.vertices() {
            vertex_bytes.f32s(&v.position).f32s(&v.normal).f32s(&v.uv);
        }
        index_bytes.u32s(&mesh.indices);
        let index_count = mesh.indices.len() as u32;
        draws.push(Piece {
            object: index,
            first_index,
            index_count,
            vertex_offset: base_vertex as i32,
            material: object.material as u32,
        });
        base_vertex += mesh.positions.len() as u32;
        first_index += index_count;
    }
    let vertices = Buffer::with_data(
        ctx,
        "vertices",
        &vertex_bytes.0,
        // Texels too: the curved placement pass reads the subdivided ones.
        vk::BufferUsageFlags::VERTEX_BUFFER | vk::BufferUsageFlags::UNIFORM_TEXEL_BUFFER,
    )?;
    let indices = Buffer::with_data(
        ctx,
        "indices",
        &index_bytes.0,
        vk::BufferUsageFlags::INDEX_BUFFER,
    )?;
    Ok(Geometry {
        vertices,
        indices,
        pieces: draws,
        starts,
    })
}
