//! `mirage render --compare`: the rasterizer's image next to the ray-traced
//! reference of the same scene, with the FLIP heatmap and the figures that say
//! how far apart they are.

use std::path::{Path, PathBuf};
use std::sync::Arc;

use image::RgbImage;

use crate::compare::{self, Metrics};
use crate::error::Result;
use crate::gpu::Context;
use crate::output::{check_png_path, write_png};
use crate::{reference, Renderer, Scene};

/// The rasterizer's image, the reference, and how they differ.
#[derive(Debug, Clone)]
pub struct Comparison {
    /// What the rasterizer drew.
    pub image: RgbImage,
    /// The ray-traced ground truth.
    pub reference: RgbImage,
    /// The FLIP error map of `image` against `reference`, colour-coded.
    pub heatmap: RgbImage,
    /// `compare::compare(&reference, &image)`.
    pub metrics: Metrics,
}

/// Rasterizes `scene` on `ctx`, ray traces its reference and compares the two.
/// `progress` shows the ray tracer's progress bar. The renderer is dropped
/// before this returns, so the caller's validation counts are complete once it
/// drops its own handles on `ctx`.
pub fn render_and_compare(ctx: Arc<Context>, scene: &Scene, progress: bool) -> Result<Comparison> {
    let image = {
        let mut renderer = Renderer::with_context(ctx, scene)?;
        renderer.render()?
    };
    let reference = reference::render(scene, progress);
    let (metrics, heatmap) = compare::compare_with_heatmap(&reference, &image)?;
    Ok(Comparison {
        image,
        reference,
        heatmap,
        metrics,
    })
}

/// Where a comparison for `OUT.png` goes: `OUT.png`, `OUT-reference.png` and
/// `OUT-flip.png`, side by side.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct ComparisonPaths {
    /// The rasterizer's image (the output asked for).
    pub image: PathBuf,
    /// The reference.
    pub reference: PathBuf,
    /// The FLIP heatmap.
    pub heatmap: PathBuf,
}

impl ComparisonPaths {
    /// The three paths for the output `image`.
    pub fn for_output(image: &Path) -> ComparisonPaths {
        let stem = image.with_extension("");
        let beside = |suffix: &str| {
            let mut name = stem.clone().into_os_string();
            name.push(suffix);
            PathBuf::from(name)
        };
        ComparisonPaths {
            image: image.to_path_buf(),
            reference: beside("-reference.png"),
            heatmap: beside("-flip.png"),
        }
    }

    /// Checks, before any rendering, that all three can be written.
    pub fn check(&self) -> Result<()> {
        for path in [&self.image, &self.reference, &self.heatmap] {
            check_png_path(path)?;
        }
        Ok(())
    }
}

impl Comparison {
    /// Writes the three images, each atomically (see [`write_png`]).
    pub fn write(&self, paths: &ComparisonPaths) -> Result<()> {
        write_png(&self.image, &paths.image)?;
        write_png(&self.reference, &paths.reference)?;
        write_png(&self.heatmap, &paths.heatmap)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_reference_and_heatmap_sit_beside_the_output() {
        let p = ComparisonPaths::for_output(Path::new("out/x.png"));
        assert_eq!(p.image, Path::new("out/x.png"));
        assert_eq!(p.reference, Path::new("out/x-reference.png"));
        assert_eq!(p.heatmap, Path::new("out/x-flip.png"));
        let p = ComparisonPaths::for_output(Path::new("a.b.PNG"));
        assert_eq!(p.reference, Path::new("a.b-reference.png"));
    }
}
