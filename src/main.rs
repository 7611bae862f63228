//! The `mirage` command line: parse, call the library, map errors to exit codes
//! (0 ok, 1 runtime failure, 2 bad input or usage).

use std::path::{Path, PathBuf};
use std::process::ExitCode;
use std::time::Instant;

use clap::{Parser, Subcommand};
use mirage::output::{check_png_path, write_png};
use mirage::{Error, RenderOptions, Renderer, Scene};

/// Classic real-time reflection and refraction on Vulkan, measured against a
/// ray-traced ground truth. With no command, renders the built-in showcase to
/// showcase.png.
#[derive(Parser)]
#[command(name = "mirage", version, about)]
struct Cli {
    #[command(subcommand)]
    command: Option<Command>,
    /// Log more (-v: info, -vv: debug). RUST_LOG overrides.
    #[arg(short, long, action = clap::ArgAction::Count, global = true)]
    verbose: u8,
}

#[derive(Subcommand)]
enum Command {
    /// Render a scene file to a PNG with the rasterizer.
    Render {
        /// The scene file (TOML, see docs/scene-format.md).
        scene: PathBuf,
        /// Output PNG [default: the scene's name with .png, in the current directory].
        #[arg(short, long)]
        output: Option<PathBuf>,
        /// Image size WxH, overriding [render] width and height.
        #[arg(long, value_parser = parse_size)]
        size: Option<(u32, u32)>,
        /// Turn on the Vulkan validation layer (as MIRAGE_VALIDATION=1 does).
        #[arg(long)]
        validate: bool,
    },
}

fn parse_size(s: &str) -> Result<(u32, u32), String> {
    let (w, h) = s
        .split_once(['x', 'X'])
        .ok_or_else(|| format!("`{s}` is not WxH, e.g. 320x180"))?;
    let parse = |v: &str| {
        v.trim()
            .parse::<u32>()
            .map_err(|_| format!("`{s}` is not WxH, e.g. 320x180"))
    };
    Ok((parse(w)?, parse(h)?))
}

fn main() -> ExitCode {
    let cli = Cli::parse();
    let level = match cli.verbose {
        0 => "warn",
        1 => "info",
        _ => "debug",
    };
    env_logger::Builder::from_env(env_logger::Env::default().default_filter_or(level))
        .format_timestamp(None)
        .init();
    let result = match cli.command {
        None => render(None, Some(PathBuf::from("showcase.png")), None, false),
        Some(Command::Render {
            scene,
            output,
            size,
            validate,
        }) => render(Some(&scene), output, size, validate),
    };
    match result {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("error: {e}");
            ExitCode::from(e.exit_code() as u8)
        }
    }
}

fn render(
    scene_path: Option<&Path>,
    output: Option<PathBuf>,
    size: Option<(u32, u32)>,
    validate: bool,
) -> Result<(), Error> {
    let start = Instant::now();
    let mut scene = match scene_path {
        Some(path) => Scene::load(path)?,
        None => Scene::showcase()?,
    };
    if let Some((w, h)) = size {
        scene.set_size(w, h)?;
    }
    let output = output.unwrap_or_else(|| {
        let stem = scene_path
            .and_then(Path::file_stem)
            .map(|s| s.to_os_string())
            .unwrap_or_else(|| "showcase".into());
        PathBuf::from(stem).with_extension("png")
    });
    check_png_path(&output)?;
    let mut renderer = Renderer::new(
        &scene,
        &RenderOptions {
            validation: validate,
            device: None,
        },
    )?;
    let image = renderer.render()?;
    let counts = renderer.validation();
    drop(renderer);
    write_png(&image, &output)?;
    let shown = std::fs::canonicalize(&output).unwrap_or(output);
    println!(
        "wrote {} ({}x{}) in {:.2} s",
        shown.display(),
        image.width(),
        image.height(),
        start.elapsed().as_secs_f64()
    );
    if counts.total() > 0 {
        eprintln!(
            "validation: {} error(s), {} warning(s)",
            counts.errors(),
            counts.warnings()
        );
        return Err(Error::NoVulkan(
            "the Vulkan validation layer reported problems (see above)".into(),
        ));
    }
    Ok(())
}
