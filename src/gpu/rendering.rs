//! Rendering scopes described as plain data: which attachments, how each
//! starts (kept, discarded or cleared) and ends, how many layers or views,
//! then one call that records `vkCmdBeginRendering` from it.

use ash::vk;

/// What a colour attachment holds when the scope begins.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum ColorLoad {
    /// What is already there (LOAD).
    Keep,
    /// Undefined (DONT_CARE): every texel will be overwritten.
    Discard,
    /// Cleared to a colour, for float, UNORM and sRGB formats.
    Clear([f32; 4]),
    /// Cleared to integers, for UINT formats (ID targets): no conversion
    /// through float, so every 32-bit value is exact.
    ClearUint([u32; 4]),
}

impl ColorLoad {
    fn op_and_value(self) -> (vk::AttachmentLoadOp, vk::ClearValue) {
        let cleared = |color| (vk::AttachmentLoadOp::CLEAR, vk::ClearValue { color });
        match self {
            ColorLoad::Keep => (vk::AttachmentLoadOp::LOAD, vk::ClearValue::default()),
            ColorLoad::Discard => (vk::AttachmentLoadOp::DONT_CARE, vk::ClearValue::default()),
            ColorLoad::Clear(float32) => cleared(vk::ClearColorValue { float32 }),
            ColorLoad::ClearUint(uint32) => cleared(vk::ClearColorValue { uint32 }),
        }
    }
}

/// One colour attachment of a scope.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ColorAttachment {
    /// The view rendered into: one layer, or several for layered or multiview
    /// rendering (a 2D array or cube view).
    pub view: vk::ImageView,
    /// Its layout during the scope.
    pub layout: vk::ImageLayout,
    /// How it starts.
    pub load: ColorLoad,
    /// Whether what was drawn is kept (STORE) or may be dropped (DONT_CARE).
    pub store: bool,
}

impl ColorAttachment {
    /// `view` in COLOR_ATTACHMENT_OPTIMAL, started as `load`, stored.
    pub fn new(view: vk::ImageView, load: ColorLoad) -> ColorAttachment {
        ColorAttachment {
            view,
            layout: vk::ImageLayout::COLOR_ATTACHMENT_OPTIMAL,
            load,
            store: true,
        }
    }
}

/// What a depth-stencil attachment holds when the scope begins.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum DepthLoad {
    /// What is already there.
    Keep,
    /// Undefined.
    Discard,
    /// Cleared to this depth and stencil value.
    Clear {
        /// Depth, 1.0 being the far plane.
        depth: f32,
        /// Stencil value.
        stencil: u32,
    },
}

/// The depth (and stencil) attachment of a scope.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct DepthAttachment {
    /// The view; for multiview, with as many layers as the colour views.
    pub view: vk::ImageView,
    /// Its layout during the scope.
    pub layout: vk::ImageLayout,
    /// How it starts.
    pub load: DepthLoad,
    /// Whether depth and stencil are kept after the scope.
    pub store: bool,
    /// Whether the view is also the stencil attachment (its format has a
    /// stencil aspect and stencil tests are used).
    pub stencil: bool,
}

impl DepthAttachment {
    /// A depth + stencil view cleared to far depth and stencil 0, not kept:
    /// what every pass of the renderer starts from.
    pub fn cleared(view: vk::ImageView) -> DepthAttachment {
        DepthAttachment {
            view,
            layout: vk::ImageLayout::DEPTH_STENCIL_ATTACHMENT_OPTIMAL,
            load: DepthLoad::Clear {
                depth: 1.0,
                stencil: 0,
            },
            store: false,
            stencil: true,
        }
    }
}

/// Everything a dynamic-rendering scope draws into.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct AttachmentSet<'a> {
    /// Where the render area starts (the origin but for [`Self::with_area`]).
    pub offset: vk::Offset2D,
    /// The render area's size.
    pub extent: vk::Extent2D,
    /// Colour attachments, attachment `i` being fragment output location `i`.
    pub colors: &'a [ColorAttachment],
    /// Depth (and stencil), if any.
    pub depth: Option<DepthAttachment>,
    /// Layers drawn into without multiview (1 but for layered rendering);
    /// ignored when `view_mask` is not 0.
    pub layers: u32,
    /// Views rendered at once with multiview (bit `i`: layer `i`, seen by the
    /// shaders as `gl_ViewIndex` = `i`); 0 without. Must equal the bound
    /// pipelines' view mask and needs
    /// [`Context::multiview_feature`](super::Context::multiview_feature).
    pub view_mask: u32,
}

impl<'a> AttachmentSet<'a> {
    /// One layer of `colors`, no depth, no multiview.
    pub fn new(extent: vk::Extent2D, colors: &'a [ColorAttachment]) -> AttachmentSet<'a> {
        AttachmentSet {
            offset: vk::Offset2D::default(),
            extent,
            colors,
            depth: None,
            layers: 1,
            view_mask: 0,
        }
    }

    /// The same set with `depth` as its depth-stencil attachment.
    pub fn with_depth(self, depth: DepthAttachment) -> AttachmentSet<'a> {
        AttachmentSet {
            depth: Some(depth),
            ..self
        }
    }

    /// The same set with its render area (and so its clears) cut to `area`,
    /// which must lie inside the attachments: what lies outside is neither
    /// cleared nor drawn, and keeps whatever it held.
    pub fn with_area(self, area: vk::Rect2D) -> AttachmentSet<'a> {
        AttachmentSet {
            offset: area.offset,
            extent: area.extent,
            ..self
        }
    }

    /// The same set rendering the views of `view_mask` at once.
    pub fn with_view_mask(self, view_mask: u32) -> AttachmentSet<'a> {
        AttachmentSet { view_mask, ..self }
    }
}

fn store_op(store: bool) -> vk::AttachmentStoreOp {
    if store {
        vk::AttachmentStoreOp::STORE
    } else {
        vk::AttachmentStoreOp::DONT_CARE
    }
}

/// Begins dynamic rendering into `set`; the caller has every attachment in
/// the layout it names and ends the scope with `cmd_end_rendering`.
pub fn begin_rendering(device: &ash::Device, cmd: vk::CommandBuffer, set: &AttachmentSet) {
    let colors: Vec<vk::RenderingAttachmentInfo> = set
        .colors
        .iter()
        .map(|c| {
            let (load, clear) = c.load.op_and_value();
            vk::RenderingAttachmentInfo::default()
                .image_view(c.view)
                .image_layout(c.layout)
                .load_op(load)
                .store_op(store_op(c.store))
                .clear_value(clear)
        })
        .collect();
    let depth = set.depth.map(|d| {
        let (load, clear) = match d.load {
            DepthLoad::Keep => (vk::AttachmentLoadOp::LOAD, Default::default()),
            DepthLoad::Discard => (vk::AttachmentLoadOp::DONT_CARE, Default::default()),
            DepthLoad::Clear { depth, stencil } => (
                vk::AttachmentLoadOp::CLEAR,
                vk::ClearDepthStencilValue { depth, stencil },
            ),
        };
        vk::RenderingAttachmentInfo::default()
            .image_view(d.view)
            .image_layout(d.layout)
            .load_op(load)
            .store_op(store_op(d.store))
            .clear_value(vk::ClearValue {
                depth_stencil: clear,
            })
    });
    let mut info = vk::RenderingInfo::default()
        .render_area(vk::Rect2D {
            offset: set.offset,
            extent: set.extent,
        })
        .layer_count(set.layers)
        .view_mask(set.view_mask)
        .color_attachments(&colors);
    if let Some(depth) = &depth {
        info = info.depth_attachment(depth);
        if set.depth.is_some_and(|d| d.stencil) {
            info = info.stencil_attachment(depth);
        }
    }
    // SAFETY: cmd is recording outside a rendering scope; the caller has the
    // attachments in the layouts named; `colors` and `depth` outlive the call.
    unsafe { device.cmd_begin_rendering(cmd, &info) };
}

/// Ends the scope begun by [`begin_rendering`].
pub fn end_rendering(device: &ash::Device, cmd: vk::CommandBuffer) {
    // SAFETY: cmd is recording inside a rendering scope.
    unsafe { device.cmd_end_rendering(cmd) };
}
