//! The offscreen images a frame's techniques make, checked against the
//! device before any is made: a texture mirror of `reflect.resolution`
//! 16384 is 4 GiB of RGBA32F, twice what lavapipe allocates at once, and a
//! cube map's six faces lie side by side, three `resolution`s wide. Each is
//! refused naming the file, the key and the object, instead of failing
//! later as "GPU memory allocation failed".

use super::portal::{Kind, PortalTransform};
use super::Renderer;
use crate::error::{Error, Result};
use crate::scene::{ReflectTechnique, RefractTechnique};

/// One image a technique will make: which object's and key's, what it is
/// in words, its size, and bytes per texel of its colour and its depth.
struct Planned {
    object: usize,
    key: &'static str,
    what: &'static str,
    /// The image's size, and the side its key sets (its `resolution`).
    size: (u64, u64),
    /// How many `resolution`s wide and high it is (1 × 1, or 3 × 2 for a
    /// cube map's faces); None where the frame's size sets it.
    per_resolution: Option<(u64, u64)>,
    colour: u64,
    depth: u64,
}

impl Renderer {
    /// Refuses, before anything is allocated, portal and probe images of
    /// frames of `width` × `height` that this device cannot make.
    pub(super) fn check_images(&self, (width, height): (u32, u32)) -> Result<()> {
        let ctx = &self.ctx;
        let max_side = u64::from(ctx.limits().max_image_dimension2_d);
        let max_alloc = ctx.max_allocation();
        let hdr = if ctx.hdr_format() == ash::vk::Format::R16G16B16A16_SFLOAT {
            8
        } else {
            16
        };
        let frame = (u64::from(width), u64::from(height));
        let mut total = frame.0 * frame.1 * (hdr + 8 + 4 + 4);
        let images = self.planned_images(frame, hdr);
        for image in &images {
            let (w, h) = image.size;
            let bytes = w * h * image.colour;
            // The largest resolution that fits both limits, where one sets it.
            let most = image.per_resolution.map_or(String::new(), |(a, b)| {
                let by_bytes = ((max_alloc / image.colour) as f64 / (a * b) as f64).sqrt() as u64;
                format!("; at most {} here", (max_side / a).min(by_bytes))
            });
            let refuse = |why: String| {
                Err(Error::input(
                    &self.source,
                    image.key,
                    format!("{}{why}{most}", self.object_label(image.object)),
                ))
            };
            if w > max_side || h > max_side {
                return refuse(format!(
                    "its {} would be {w}x{h} texels, more than this device's largest image side ({max_side})",
                    image.what
                ));
            }
            if bytes > max_alloc {
                return refuse(format!(
                    "its {} ({w}x{h}) would need {} MiB in one allocation, more than the {} MiB this device allocates at once",
                    image.what,
                    bytes >> 20,
                    max_alloc >> 20
                ));
            }
            total += w * h * (image.colour + image.depth);
        }
        // Each frame in flight has targets of its own.
        let total = total * self.slots.len().max(1) as u64;
        let memory = ctx.device_memory();
        if total <= memory {
            return Ok(());
        }
        // Named after the largest image, the one most worth lowering.
        let largest = images
            .iter()
            .max_by_key(|i| i.size.0 * i.size.1 * (i.colour + i.depth));
        let (key, object, what) = largest.map_or(("render.width", String::new(), ""), |i| {
            (i.key, self.object_label(i.object), i.what)
        });
        Err(Error::input(
            &self.source,
            key,
            format!(
                "{object}the frame and the images of its reflectors and refractors would need {} MiB{} \
                 (the largest: this {what}), more than the {} MiB of memory this device has; lower \
                 reflect.resolution or refract.resolution, or the size",
                total >> 20,
                match self.slots.len() {
                    n if n > 1 => format!(" for its {n} frames in flight"),
                    _ => String::new(),
                },
                memory >> 20
            ),
        ))
    }

    /// "object `name`: " for messages.
    fn object_label(&self, object: usize) -> String {
        format!(
            "object `{}`: ",
            self.names.get(object).map_or("?", String::as_str)
        )
    }

    /// Every image the techniques make for frames of size `frame`, as
    /// their `targets` make them.
    fn planned_images(&self, frame: (u64, u64), hdr: u64) -> Vec<Planned> {
        let mut out = Vec::new();
        for p in &self.portals {
            let res = p.resolution.map(u64::from);
            match (p.technique, p.transform) {
                (Kind::Reflect(ReflectTechnique::Texture), _) => out.push(Planned {
                    object: p.object,
                    key: "reflect.resolution",
                    what: "mirror texture",
                    size: res.map_or(frame, |r| (r, r)),
                    per_resolution: res.map(|_| (1, 1)),
                    colour: hdr,
                    depth: 8,
                }),
                (Kind::Refract(_), PortalTransform::Refract { .. }) => {
                    let internal = self
                        .portals
                        .iter()
                        .any(|q| q.internal.is_some() && q.piece == p.piece);
                    let images = [
                        "refracted scene",
                        "reflected scene",
                        "internally reflected scene",
                    ];
                    for what in &images[..2 + usize::from(internal)] {
                        out.push(Planned {
                            object: p.object,
                            // Frame-sized: only the size makes them smaller.
                            key: "render.width",
                            what,
                            size: frame,
                            per_resolution: None,
                            colour: hdr,
                            depth: 8,
                        });
                    }
                }
                _ => {}
            }
        }
        // One target for every explosion map, at the largest size
        // (`techniques/curved.rs`).
        let explosion = self
            .portals
            .iter()
            .filter_map(|p| match (p.technique, p.transform) {
                (Kind::Reflect(ReflectTechnique::Explosion), PortalTransform::Curved(c)) => {
                    Some((c.map_size.max(1), p.object))
                }
                _ => None,
            });
        if let Some((s, object)) = explosion.max() {
            let s = u64::from(s);
            out.push(Planned {
                object,
                key: "reflect.resolution",
                what: "pair of explosion maps",
                size: (2 * s, s),
                per_resolution: Some((2, 1)),
                colour: 4,
                depth: 8,
            });
        }
        for probe in &self.probes {
            let r = u64::from(probe.resolution);
            let key = match probe.technique {
                Kind::Reflect(_) => "reflect.resolution",
                Kind::Refract(_) => "refract.resolution",
            };
            out.push(Planned {
                object: probe.object,
                key,
                what: "cube map (six faces side by side)",
                size: (3 * r, 2 * r),
                per_resolution: Some((3, 2)),
                colour: hdr,
                depth: 8,
            });
            if probe.technique == Kind::Refract(RefractTechnique::EnvmapPixel) {
                for what in ["back-face positions", "back-face normals"] {
                    out.push(Planned {
                        object: probe.object,
                        key,
                        what,
                        size: frame,
                        per_resolution: None,
                        colour: hdr,
                        depth: 4,
                    });
                }
            }
        }
        out
    }
}
