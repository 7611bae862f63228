//! The `mirage` command line: parse, call the library, map errors to exit codes
//! (0 ok, 1 runtime failure, 2 bad input or usage).

use std::path::PathBuf;
use std::process::ExitCode;

mod cli;
mod commands;
mod run;

use clap::Parser;
use mirage::gpu::{Context, ContextOptions};

use cli::{Cli, Command, RenderJob};
use run::{bench, compare, reference, render, view};

fn main() -> ExitCode {
    // Before anything is allocated: lavapipe's per-frame memory stays mapped.
    let kept = mirage::host::keep_freed_memory();
    // Then, before any thread exists: Ctrl-C must not leave temporary files.
    mirage::interrupt::install();
    let cli = match Cli::try_parse() {
        Ok(cli) => cli,
        Err(e) => return ExitCode::from(usage(e)),
    };
    // `--version -v` asks for the device, not for logs: it prints two lines.
    let level = match cli.verbose {
        _ if cli.version => "warn",
        0 => "warn",
        1 => "info",
        _ => "debug",
    };
    env_logger::Builder::from_env(env_logger::Env::default().default_filter_or(level))
        .format_timestamp(None)
        .init();
    log::debug!("allocator keeps freed memory for reuse: {kept}");
    let result = match cli.command {
        _ if cli.version => version(cli.verbose > 0),
        None => render(
            None,
            RenderJob {
                output: Some(PathBuf::from("showcase.png")),
                ..RenderJob::default()
            },
        ),
        Some(Command::Render { scene, job }) => render(Some(&scene), job),
        Some(Command::Bench {
            scene,
            size,
            bounces,
            frames,
            passes,
            vs_reference,
            in_flight,
        }) => bench(
            &scene,
            size,
            bounces,
            mirage::bench::Options {
                frames: frames as usize,
                passes,
                vs_reference,
                in_flight,
                progress: run::progress_bar(),
            },
        ),
        Some(Command::Reference {
            scene,
            bounces,
            output,
            size,
        }) => reference(&scene, output, size, bounces),
        Some(Command::View {
            scene,
            size,
            validate,
            frames,
            seconds,
            screenshot,
            orbit,
            resize,
            truth,
            keyframes,
            keyframe_at,
            gallery,
        }) => view(mirage::viewer::ViewerOptions {
            scene,
            size,
            validation: validate,
            frames,
            seconds,
            screenshot,
            orbit,
            resize,
            truth,
            keyframes,
            keyframe_at,
            gallery,
        }),
        Some(Command::Compare {
            reference,
            test,
            heatmap,
            max_flip,
        }) => compare(&reference, &test, heatmap.as_deref(), max_flip),
        Some(Command::Capture {
            set,
            output,
            jobs,
            shard,
            validate,
            sheet,
            frames_in_flight,
        }) => {
            let jobs = jobs.map_or_else(
                || std::thread::available_parallelism().map_or(1, |n| n.get()),
                |j| j as usize,
            );
            let frames = frames_in_flight.map(|n| n as usize);
            commands::capture(
                &set,
                &output,
                (jobs, frames),
                shard,
                validate,
                sheet.as_deref(),
            )
        }
        Some(Command::Accuracy {
            scenes,
            size,
            output,
            exclude,
        }) => commands::accuracy(&scenes, size, output.as_deref(), &exclude),
        Some(Command::Diff {
            base,
            new,
            report,
            junit,
            max_flip,
            bless,
            sheet,
        }) => commands::diff(
            &base,
            &new,
            commands::DiffOutputs {
                report: report.as_deref(),
                junit: junit.as_deref(),
                sheet: sheet.as_deref(),
            },
            max_flip,
            bless,
        ),
    };
    let code = match result {
        Ok(()) => 0,
        Err(e) => {
            mirage::tell!("error: {e}");
            e.exit_code()
        }
    };
    let code = code.max(stdout_failure());
    if let Some(line) = mirage::gpu::fault::report() {
        mirage::tell!("{line}");
    }
    if mirage::gpu::context::any_stuck() {
        exit_now(code);
    }
    ExitCode::from(code as u8)
}

/// Ends the process at once, without the exit handlers and static
/// destructors of the libraries loaded: after a GPU timeout the driver's
/// threads may still be running (lavapipe's are), and tearing the driver
/// down under them crashes the process instead of exiting with `code`.
fn exit_now(code: i32) -> ! {
    use std::io::Write;
    let _ = std::io::stdout().flush();
    let _ = std::io::stderr().flush();
    // SAFETY: _exit takes any status and never returns; everything worth
    // keeping was written (and flushed) above, and output files are only
    // ever renamed into place whole.
    unsafe { libc::_exit(code) }
}

/// What clap's parse gives back: help (exit 0) printed through `console`,
/// so that a standard output that cannot be written is an error (clap's
/// own printing ignored it and exited 0), and usage errors (exit 2).
fn usage(e: clap::Error) -> u8 {
    use std::io::IsTerminal;
    // Styled only where someone reads it and has not asked for plain text,
    // as clap does (NO_COLOR, CLICOLOR=0, TERM=dumb; CLICOLOR_FORCE).
    let var = |k: &str| std::env::var_os(k).filter(|v| !v.is_empty());
    let forced = var("CLICOLOR_FORCE").is_some_and(|v| v != "0");
    let plain = var("NO_COLOR").is_some()
        || var("CLICOLOR").is_some_and(|v| v == "0")
        || var("TERM").is_some_and(|v| v == "dumb");
    let styled = |tty: bool| {
        let text = e.render();
        if forced || (tty && !plain) {
            text.ansi().to_string()
        } else {
            text.to_string()
        }
    };
    if e.use_stderr() {
        let text = styled(std::io::stderr().is_terminal());
        mirage::console::err(format_args!("{text}"));
        return e.exit_code().clamp(0, 255) as u8;
    }
    let text = styled(std::io::stdout().is_terminal());
    mirage::console::out(format_args!("{text}"));
    stdout_failure().clamp(0, 255) as u8
}

/// 1 (and an error on standard error) when writing standard output failed,
/// else 0. A closed pipe is not a failure: its reader has stopped reading
/// (`mirage diff … | head`), and the command's own status stands.
fn stdout_failure() -> i32 {
    match mirage::console::stdout_error() {
        None | Some((std::io::ErrorKind::BrokenPipe, _)) => 0,
        Some((_, message)) => {
            mirage::tell!("error: writing to standard output: {message}");
            1
        }
    }
}

/// `mirage --version [-v]`.
fn version(verbose: bool) -> mirage::Result<()> {
    mirage::say!("mirage {}", env!("CARGO_PKG_VERSION"));
    if verbose {
        mirage::say!(
            "Vulkan: {}",
            Context::new(&ContextOptions::default())?.driver()
        );
    }
    Ok(())
}
