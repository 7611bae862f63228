//! `mirage bench`: median frame times of each applicable technique, measured
//! in one run on one device, reported as ratios to the scene with reflections
//! off. Timings are never asserted in tests.

use std::fmt;
use std::time::Duration;

use crate::error::Result;
use crate::render::portal::Kind;
use crate::scene::{ReflectTechnique, RefractTechnique, Scene};
use crate::{RenderOptions, Renderer};

/// Frames rendered before timing starts (pipeline caches, allocations, JIT).
pub const WARM_UP: usize = 5;

/// One row of the table.
#[derive(Debug, Clone)]
pub struct Row {
    /// "off", the technique's name, or the bounce count.
    pub name: String,
    /// Median frame time.
    pub median: Duration,
    /// Fastest frame.
    pub min: Duration,
    /// Mirror paths drawn per depth in the last frame.
    pub paths: Vec<u32>,
}

/// The result of a benchmark run.
#[derive(Debug, Clone)]
pub struct Report {
    /// Device name.
    pub device: String,
    /// Frame size.
    pub size: (u32, u32),
    /// Frames timed per row.
    pub frames: usize,
    /// "off" first, then each technique.
    pub rows: Vec<Row>,
}

/// Times `frames` frames (after [`WARM_UP`]) with every virtual scene off and
/// with each planar refraction, cube-map, curved-reflector and planar mirror
/// technique the scene can use.
pub fn run(scene: &Scene, options: &RenderOptions, frames: usize) -> Result<Report> {
    let mut renderer = Renderer::new(scene, options)?;
    let device = renderer.context().device_name().to_string();
    let mut rows = Vec::new();
    renderer.set_virtual_scenes(false);
    rows.push(time(&mut renderer, "off", frames)?);
    renderer.set_virtual_scenes(true);
    renderer.set_bounces(scene.render.bounces.max(1))?;
    if renderer.has_planar_refractors() {
        for technique in [RefractTechnique::VirtualEye, RefractTechnique::Exact] {
            renderer.set_planar_refraction(technique);
            rows.push(time(&mut renderer, &technique.to_string(), frames)?);
        }
    }
    let probes = renderer.probes();
    let curved = renderer.curved_reflectors();
    if probes.iter().any(|p| matches!(p.1, Kind::Refract(_))) {
        for technique in [
            RefractTechnique::EnvmapVertex,
            RefractTechnique::EnvmapPixel,
        ] {
            for &(object, kind, resolution, ior) in &probes {
                if let Kind::Refract(_) = kind {
                    renderer.set_probe(object, Kind::Refract(technique), resolution, ior);
                }
            }
            rows.push(time(&mut renderer, &technique.to_string(), frames)?);
        }
    } else if !probes.is_empty() && curved.is_empty() {
        rows.push(time(&mut renderer, "envmap", frames)?);
    }
    if !curved.is_empty() {
        for technique in [
            ReflectTechnique::Envmap,
            ReflectTechnique::Facets,
            ReflectTechnique::Interpolated,
            ReflectTechnique::Explosion,
        ] {
            for &(object, _, size) in &curved {
                renderer.set_curved(object, technique, size);
            }
            rows.push(time(&mut renderer, &technique.to_string(), frames)?);
        }
    }
    if renderer.has_planar_mirrors() {
        for technique in [
            ReflectTechnique::Stencil,
            ReflectTechnique::StencilErase,
            ReflectTechnique::Texture,
        ] {
            renderer.set_planar_technique(technique);
            rows.push(time(&mut renderer, &technique.to_string(), frames)?);
        }
    }
    Ok(Report {
        device,
        size: (scene.render.width, scene.render.height),
        frames,
        rows,
    })
}

/// Times the scene's own techniques at each bounce count in `bounces`.
pub fn sweep_bounces(
    scene: &Scene,
    options: &RenderOptions,
    bounces: &[u32],
    frames: usize,
) -> Result<Report> {
    let mut renderer = Renderer::new(scene, options)?;
    let device = renderer.context().device_name().to_string();
    let mut rows = Vec::new();
    for &b in bounces {
        renderer.set_bounces(b)?;
        rows.push(time(&mut renderer, &format!("bounces {b}"), frames)?);
    }
    Ok(Report {
        device,
        size: (scene.render.width, scene.render.height),
        frames,
        rows,
    })
}

fn time(renderer: &mut Renderer, name: &str, frames: usize) -> Result<Row> {
    for _ in 0..WARM_UP {
        renderer.time_frame()?;
    }
    let mut times = (0..frames)
        .map(|_| renderer.time_frame())
        .collect::<Result<Vec<_>>>()?;
    times.sort();
    Ok(Row {
        name: name.to_string(),
        median: times[times.len() / 2],
        min: times[0],
        paths: renderer.last_frame_stats().paths.clone(),
    })
}

impl fmt::Display for Report {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        writeln!(
            f,
            "{}x{} on {}, median of {} frames after {} warm-up (recording to fence)",
            self.size.0, self.size.1, self.device, self.frames, WARM_UP
        )?;
        let base = self.rows.first();
        let base_name = base.map_or("off", |r| r.name.as_str());
        writeln!(
            f,
            "{:<16}{:>12}{:>12}{:>14}   mirror paths per depth",
            "",
            "median ms",
            "min ms",
            format!("vs {base_name}")
        )?;
        let base = base.map_or(1.0, |r| r.median.as_secs_f64());
        for r in &self.rows {
            writeln!(
                f,
                "{:<16}{:>12.3}{:>12.3}{:>13.2}x   {:?}",
                r.name,
                r.median.as_secs_f64() * 1e3,
                r.min.as_secs_f64() * 1e3,
                r.median.as_secs_f64() / base,
                r.paths
            )?;
        }
        Ok(())
    }
}
