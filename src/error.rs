//! The one error type of mirage. Every variant says what went wrong in terms the
//! user can act on; `main` maps [`Error::exit_code`] to the process status.

use std::path::PathBuf;

use ash::vk;

/// Everything that can go wrong in mirage.
#[derive(Debug, thiserror::Error)]
pub enum Error {
    /// A scene, mesh or texture file is wrong. `key` names the scene key (or the
    /// OBJ element) at fault; `file` the file that holds it.
    #[error("{}: {key}: {message}", file.display())]
    Input {
        /// File that holds the bad input.
        file: PathBuf,
        /// Scene key (e.g. `object[2].mesh`) or file element at fault.
        key: String,
        /// What is wrong and, where it helps, what would be right.
        message: String,
    },
    /// A command-line flag or argument is wrong.
    #[error("{0}")]
    Usage(String),
    /// No usable Vulkan: missing loader, no driver, no device, missing layer.
    #[error("{0}")]
    NoVulkan(String),
    /// A Vulkan call failed.
    #[error("Vulkan error {result:?} in {context}{}", vulkan_hint(*result))]
    Vulkan {
        /// What mirage was doing.
        context: &'static str,
        /// The raw result code.
        result: vk::Result,
    },
    /// GPU memory allocation failed.
    #[error("GPU memory allocation failed: {0}")]
    Alloc(#[from] gpu_allocator::AllocationError),
    /// The GPU did not finish in the allowed time.
    #[error("the GPU did not finish {what} within {seconds} s (stuck or lost device; a slow CPU driver may need a longer MIRAGE_GPU_TIMEOUT)")]
    Timeout {
        /// The work that was waited for.
        what: &'static str,
        /// The bound that was exceeded.
        seconds: f64,
    },
    /// A measured difference is over the bound the user set.
    #[error("{0}")]
    Threshold(String),
    /// A run ended before it did what it was asked (a scripted viewer's
    /// window closed before its last frame).
    #[error("{0}")]
    Unfinished(String),
    /// Reading or writing a file failed.
    #[error("{}: {source}", path.display())]
    Io {
        /// The file.
        path: PathBuf,
        /// The underlying error.
        source: std::io::Error,
    },
    /// Encoding an image failed.
    #[error("{}: cannot write image: {message}", path.display())]
    Encode {
        /// The file being written.
        path: PathBuf,
        /// What the encoder said.
        message: String,
    },
}

impl From<vk::Result> for Error {
    fn from(result: vk::Result) -> Self {
        Error::Vulkan {
            context: "a Vulkan call",
            result,
        }
    }
}

impl Error {
    /// An I/O error with `note` (what the failure left behind) added to its
    /// message, its exit status unchanged; any other error as it is.
    pub fn noting(self, note: impl std::fmt::Display) -> Error {
        match self {
            Error::Io { path, source } => Error::Io {
                path,
                source: std::io::Error::new(source.kind(), format!("{source}; {note}")),
            },
            e => e,
        }
    }

    /// A bad-input error naming the file and key.
    pub fn input(
        file: impl Into<PathBuf>,
        key: impl Into<String>,
        message: impl Into<String>,
    ) -> Self {
        // A key or value of megabytes (a name, an unknown key) is cut, so
        // that no message floods the terminal; the key first, where the
        // name of what is wrong usually is.
        Error::Input {
            file: file.into(),
            key: clip(key.into(), 200),
            message: clip(message.into(), 2000),
        }
    }

    /// Process exit status: 2 for bad input or usage, 1 for runtime failures.
    pub fn exit_code(&self) -> i32 {
        match self {
            Error::Input { .. } | Error::Usage(_) => 2,
            _ => 1,
        }
    }
}

/// What a user can do about the Vulkan results that a bad day brings.
fn vulkan_hint(result: vk::Result) -> &'static str {
    match result {
        vk::Result::ERROR_OUT_OF_DEVICE_MEMORY | vk::Result::ERROR_OUT_OF_HOST_MEMORY => {
            " (out of memory: try a smaller --size or lower map resolutions)"
        }
        vk::Result::ERROR_DEVICE_LOST => {
            " (the GPU device was lost: a driver crash or reset; files already written are kept)"
        }
        _ => "",
    }
}

/// Attaches a description of what was being done to a raw Vulkan result.
pub(crate) trait VkContext<T> {
    fn ctx(self, context: &'static str) -> Result<T>;
}

impl<T> VkContext<T> for std::result::Result<T, vk::Result> {
    fn ctx(self, context: &'static str) -> Result<T> {
        self.map_err(|result| Error::Vulkan { context, result })
    }
}

/// Result with mirage's [`Error`].
pub type Result<T, E = Error> = std::result::Result<T, E>;

/// `text` whole when it has at most `max` characters, else its first
/// `max` and how long it was.
fn clip(text: String, max: usize) -> String {
    match text.char_indices().nth(max) {
        None => text,
        Some((end, _)) => format!("{}… ({} bytes in all)", &text[..end], text.len()),
    }
}

/// `text` for a message: whole when short, else its first 60 characters and
/// its length, so that a megabyte-long name does not flood the terminal.
pub fn shorten(text: &str) -> String {
    clip(text.to_string(), 60)
}
