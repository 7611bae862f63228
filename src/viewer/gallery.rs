//! The technique gallery: one reflector or refractor drawn by every
//! technique that applies to it, in a grid over the window, each tile
//! labelled with its FLIP against the reference ray tracer's image of the
//! same camera and tile size.
//!
//! The tiles are rendered on the render thread by a renderer of the
//! gallery's own (the window's keeps its settings), once per camera, size or
//! object; the reference and the FLIP of each tile are computed on a
//! background thread and fill in the labels when they are done.

use std::sync::atomic::{AtomicU64, Ordering};
use std::sync::mpsc::{channel, Receiver};
use std::sync::Arc;

use image::RgbImage;

use super::truth::Key;
use super::ui::{Change, CUBE_REFRACTION, CURVED, PLANAR, PLANAR_REFRACTION};
use crate::error::Result;
use crate::gpu::Context;
use crate::render::portal::Kind;
use crate::{Renderer, Scene};

/// One technique of the gallery: its name and the panel change that picks it.
#[derive(Debug, Clone, PartialEq)]
pub struct Entry {
    /// The technique's name, as the scene format spells it.
    pub label: String,
    /// What selects it for the object.
    pub change: Change,
}

/// The techniques that apply to `object`: exactly the choices the panel
/// offers for it, with its current resolution, size and ior.
pub fn techniques(renderer: &Renderer, object: usize) -> Vec<Entry> {
    let mut out: Vec<Entry> = Vec::new();
    let mut add = |label: String, change: Change| {
        if !out.iter().any(|e| e.label == label) {
            out.push(Entry { label, change });
        }
    };
    for (o, _, resolution) in renderer.mirrors() {
        if o == object {
            for t in PLANAR {
                add(t.to_string(), Change::Mirror(object, t, resolution));
            }
        }
    }
    for (o, _, ior) in renderer.refractors() {
        if o == object {
            for t in PLANAR_REFRACTION {
                add(t.to_string(), Change::Refractor(object, t, ior));
            }
        }
    }
    for (o, kind, resolution, ior) in renderer.probes() {
        if o == object && matches!(kind, Kind::Refract(_)) {
            for t in CUBE_REFRACTION {
                add(
                    t.to_string(),
                    Change::Probe(object, Kind::Refract(t), resolution, ior),
                );
            }
        }
    }
    for (o, _, size) in renderer.curved_reflectors() {
        if o == object {
            for t in CURVED {
                add(t.to_string(), Change::Curved(object, t, size));
            }
        }
    }
    out
}

/// Applies a panel change to `renderer`.
pub fn apply(renderer: &mut Renderer, change: &Change) -> Result<()> {
    match *change {
        Change::Bounces(b) => renderer.set_bounces(b)?,
        Change::Mirror(object, t, resolution) => renderer.set_mirror(object, t, resolution),
        Change::Refractor(object, t, ior) => renderer.set_refractor(object, t, ior),
        Change::Probe(object, t, resolution, ior) => renderer.set_probe(object, t, resolution, ior),
        Change::Curved(object, t, size) => renderer.set_curved(object, t, size),
        Change::Truth(_) | Change::SaveKeyframes | Change::Gallery(_) | Change::MaxEdge(_) => {}
    }
    Ok(())
}

/// Every setting of `renderer` that [`apply`] can set, so that applying them
/// to another renderer of the same scene makes it draw the same.
pub fn settings(renderer: &Renderer) -> Vec<Change> {
    let mut all = vec![Change::Bounces(renderer.bounces())];
    all.extend(
        renderer
            .mirrors()
            .into_iter()
            .map(|(o, t, r)| Change::Mirror(o, t, r)),
    );
    all.extend(
        renderer
            .refractors()
            .into_iter()
            .map(|(o, t, ior)| Change::Refractor(o, t, ior)),
    );
    all.extend(
        renderer
            .probes()
            .into_iter()
            .map(|(o, t, size, ior)| Change::Probe(o, t, size, ior)),
    );
    all.extend(
        renderer
            .curved_reflectors()
            .into_iter()
            .map(|(o, t, size)| Change::Curved(o, t, size)),
    );
    all
}

/// Columns and rows of a grid of `n` tiles.
pub fn grid(n: usize) -> (u32, u32) {
    let cols = (n as f64).sqrt().ceil().max(1.0) as u32;
    let rows = (n as u32).div_ceil(cols).max(1);
    (cols, rows)
}

/// The gallery of one object.
pub struct Gallery {
    /// The object shown.
    pub object: usize,
    /// Its techniques, in grid order.
    pub entries: Vec<Entry>,
    /// FLIP mean of each tile against the reference, once computed.
    pub flips: Vec<Option<f32>>,
    /// The grid, the window's size.
    pub image: Option<RgbImage>,
    /// Each tile's place in the window: x, y, width, height.
    pub tiles: Vec<[u32; 4]>,
    key: Option<Key>,
    renderer: Option<Renderer>,
    generation: Arc<AtomicU64>,
    results: Option<Receiver<(u64, Vec<f32>)>>,
    changed: bool,
}

impl Gallery {
    /// A gallery of `object` (nothing rendered yet).
    pub fn new(object: usize) -> Gallery {
        Gallery {
            object,
            entries: Vec::new(),
            flips: Vec::new(),
            image: None,
            tiles: Vec::new(),
            key: None,
            renderer: None,
            generation: Arc::new(AtomicU64::new(0)),
            results: None,
            changed: false,
        }
    }

    /// Renders the tiles again when `key` (camera, bounces, size, scene)
    /// changed, and starts their reference and FLIP in the background.
    pub fn update(
        &mut self,
        ctx: &Arc<Context>,
        scene: &Arc<Scene>,
        key: Key,
        main: &Renderer,
    ) -> Result<()> {
        self.poll();
        if self.key.as_ref() == Some(&key) {
            return Ok(());
        }
        self.entries = techniques(main, self.object);
        if self.entries.is_empty() {
            return Ok(()); // nothing applies (any more): nothing to show
        }
        let renderer = match &mut self.renderer {
            Some(r) => r,
            None => self
                .renderer
                .insert(Renderer::with_context(ctx.clone(), scene)?),
        };
        let (cols, rows) = grid(self.entries.len());
        let (w, h) = key.size;
        let (tw, th) = ((w / cols).max(1), (h / rows).max(1));
        let mut grid_image = RgbImage::from_pixel(w, h, image::Rgb([24, 24, 28]));
        let mut tiles = Vec::new();
        let mut renders = Vec::new();
        renderer.set_size(tw, th);
        renderer.set_camera(key.camera);
        renderer.set_bounces(key.bounces)?;
        for (i, entry) in self.entries.iter().enumerate() {
            apply(renderer, &entry.change)?;
            let tile = renderer.render()?;
            let (x0, y0) = ((i as u32 % cols) * tw, (i as u32 / cols) * th);
            image::imageops::replace(&mut grid_image, &tile, i64::from(x0), i64::from(y0));
            tiles.push([x0, y0, tw, th]);
            renders.push(tile);
        }
        // The reference at the tile's size, and each tile's FLIP, off the
        // render thread; a newer key makes the old result worthless.
        let generation = self.generation.fetch_add(1, Ordering::SeqCst) + 1;
        let tile_key = Key {
            size: (tw, th),
            ..key.clone()
        };
        let base = scene.clone();
        let (outbox, results) = channel();
        let live = self.generation.clone();
        std::thread::Builder::new()
            .name("mirage-gallery".into())
            .spawn(move || {
                let traced = tile_key.scene(&base);
                let cancelled = || live.load(Ordering::SeqCst) != generation;
                let Some(reference) = crate::reference::render_unless(&traced, &cancelled) else {
                    return;
                };
                let flips = renders
                    .iter()
                    .map(|t| {
                        crate::compare::compare(&reference, t).map_or(f32::NAN, |m| m.flip_mean)
                    })
                    .collect();
                let _ = outbox.send((generation, flips));
            })
            .map_err(|e| {
                crate::Error::NoVulkan(format!("cannot start the gallery's thread: {e}"))
            })?;
        self.results = Some(results);
        self.flips = vec![None; self.entries.len()];
        self.tiles = tiles;
        self.image = Some(grid_image);
        self.key = Some(key);
        self.changed = true;
        Ok(())
    }

    /// Takes the FLIP figures if they are in.
    pub fn poll(&mut self) {
        let current = self.generation.load(Ordering::SeqCst);
        if let Some(Ok((g, flips))) = self.results.as_ref().map(|r| r.try_recv()) {
            if g == current {
                self.flips = flips.into_iter().map(Some).collect();
                self.results = None;
            }
        }
    }

    /// Forgets the key, so the next update renders again.
    pub fn invalidate(&mut self) {
        self.key = None;
    }

    /// Whether the grid image changed since the last call.
    pub fn take_changed(&mut self) -> bool {
        std::mem::take(&mut self.changed)
    }

    /// Whether every tile has its FLIP figure.
    pub fn complete(&self) -> bool {
        !self.flips.is_empty() && self.flips.iter().all(Option::is_some)
    }

    /// Each tile's label: technique and FLIP.
    pub fn labels(&self) -> Vec<String> {
        self.entries
            .iter()
            .zip(&self.flips)
            .map(|(e, f)| match f {
                Some(f) => format!("{} · FLIP {f:.5}", e.label),
                None => format!("{} · FLIP …", e.label),
            })
            .collect()
    }
}

impl Drop for Gallery {
    fn drop(&mut self) {
        // Stops a reference still being traced for it.
        self.generation.fetch_add(1, Ordering::SeqCst);
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    use crate::scene::ReflectTechnique;

    /// What the max-edge slider relies on: a rebuilt renderer given the old
    /// one's settings has them all, changed ones included.
    #[test]
    fn settings_carry_over_to_another_renderer() {
        let Some(ctx) = crate::gpu::context::validated_test_context() else {
            return;
        };
        let counts = ctx.validation();
        let path = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("scenes/showcase.toml");
        let scene = Scene::load(&path).unwrap();
        let mut old = Renderer::with_context(ctx.clone(), &scene).unwrap();
        let fresh = settings(&old);
        let (mirror, ..) = old.mirrors()[0];
        let (knot, ..) = old.curved_reflectors()[0];
        apply(&mut old, &Change::Bounces(1)).unwrap();
        apply(
            &mut old,
            &Change::Mirror(mirror, ReflectTechnique::Texture, Some(64)),
        )
        .unwrap();
        apply(
            &mut old,
            &Change::Curved(knot, ReflectTechnique::Facets, 32),
        )
        .unwrap();
        let changed = settings(&old);
        assert_ne!(changed, fresh, "the changes show in the settings");
        let mut rebuilt = Renderer::with_context(ctx, &scene).unwrap();
        for change in &changed {
            apply(&mut rebuilt, change).unwrap();
        }
        assert_eq!(settings(&rebuilt), changed);
        drop((old, rebuilt));
        assert_eq!(counts.total(), 0, "validation messages");
    }

    #[test]
    fn grids_hold_their_tiles() {
        assert_eq!(grid(1), (1, 1));
        assert_eq!(grid(2), (2, 1));
        assert_eq!(grid(3), (2, 2));
        assert_eq!(grid(4), (2, 2));
        assert_eq!(grid(5), (3, 2));
    }
}
