//! Writing PNGs without ever leaving a half-written file behind.

use std::path::Path;

use image::RgbImage;

use crate::error::{Error, Result};

/// A number no other temporary file of this process has used, so that two
/// threads writing the same name never share a temporary file.
fn next_tmp() -> u64 {
    static NEXT: std::sync::atomic::AtomicU64 = std::sync::atomic::AtomicU64::new(0);
    NEXT.fetch_add(1, std::sync::atomic::Ordering::Relaxed)
}

/// Checks, before any rendering, that `path` can be written as a PNG.
pub fn check_png_path(path: &Path) -> Result<()> {
    check_png_name(path, "output")?;
    check_output_path(path)
}

/// Refuses a `what` path (the output, the contact sheet) not named `.png`.
pub fn check_png_name(path: &Path, what: &str) -> Result<()> {
    let is_png = path
        .extension()
        .is_some_and(|e| e.eq_ignore_ascii_case("png"));
    if !is_png {
        return Err(Error::Usage(format!(
            "{}: the {what} must be a .png file",
            path.display()
        )));
    }
    Ok(())
}

/// Checks, before any work, that the file `path` can be written: its
/// directory exists, and it is not a directory, device, FIFO or socket.
pub fn check_output_path(path: &Path) -> Result<()> {
    // Through a link, the file it names is what is written.
    let target = through_links(path);
    let dir = match target.parent() {
        Some(d) if !d.as_os_str().is_empty() => d,
        _ => Path::new("."),
    };
    if !dir.is_dir() {
        return Err(Error::Usage(format!(
            "{}: the directory {} does not exist",
            path.display(),
            dir.display()
        )));
    }
    if path.is_dir() {
        return Err(Error::Usage(format!("{}: is a directory", path.display())));
    }
    check_replaceable(path)
}

/// Refuses an output `path` that is one of the command's `inputs` (the same
/// file, by any name): writing it would replace what the command reads, as
/// `compare a.png b.png --heatmap a.png` did, or another of its outputs.
/// `what` says which output.
pub fn check_not_input(path: &Path, what: &str, inputs: &[&Path]) -> Result<()> {
    match inputs.iter().find(|input| same_file(path, input)) {
        Some(input) => Err(Error::Usage(format!(
            "{}: the {what} would replace {}, which this command reads or writes; name another file",
            path.display(),
            input.display()
        ))),
        None => Ok(()),
    }
}

/// Refuses two outputs of one command, (flag, path), that name one file
/// (`./x` and `x`, a `..` path, a link): the second written would silently
/// replace the first. Their directories must exist (checked first).
pub fn check_distinct_outputs(outputs: &[(&str, &Path)]) -> Result<()> {
    for (i, (flag_a, a)) in outputs.iter().enumerate() {
        for (flag_b, b) in &outputs[i + 1..] {
            let same_place = matches!((resolved(a), resolved(b)), (Some(x), Some(y)) if x == y);
            if same_place || same_file(a, b) {
                return Err(Error::Usage(format!(
                    "{flag_a} {} and {flag_b} {} name the same file: one would overwrite the other; give each its own",
                    a.display(),
                    b.display()
                )));
            }
        }
    }
    Ok(())
}

/// Where output `path` goes, as one absolute name: its directory (through
/// links and `..`) resolved, and the file name the last link names. None
/// when that directory does not exist.
fn resolved(path: &Path) -> Option<std::path::PathBuf> {
    let target = through_links(path);
    let name = target.file_name()?;
    let dir = match target.parent() {
        Some(d) if !d.as_os_str().is_empty() => d,
        _ => Path::new("."),
    };
    Some(std::fs::canonicalize(dir).ok()?.join(name))
}

/// Whether `a` and `b` name one existing file (through links, `..` or
/// hard links).
pub fn same_file(a: &Path, b: &Path) -> bool {
    let (Ok(ma), Ok(mb)) = (std::fs::metadata(a), std::fs::metadata(b)) else {
        return false;
    };
    use std::os::unix::fs::MetadataExt;
    ma.dev() == mb.dev() && ma.ino() == mb.ino()
}

/// Refuses a `path` that exists and is not a regular file (through any
/// links): output is renamed into place, which would replace a device,
/// FIFO or socket (as root, `/dev/null` itself) with a regular file.
pub fn check_replaceable(path: &Path) -> Result<()> {
    // The kernel follows every link, /proc's too: `/dev/stdout` leads to
    // `/proc/self/fd/1`, which on a pipe names `pipe:[N]`, no path that
    // `through_links` could follow (it failed after all the work).
    if let Ok(m) = std::fs::metadata(path) {
        if !m.is_file() {
            return Err(not_a_file(path, m.file_type()));
        }
    }
    match std::fs::symlink_metadata(through_links(path)) {
        Ok(m) if m.file_type().is_symlink() => Err(Error::Usage(format!(
            "{}: its symbolic links go round in a loop (or more than 40 deep)",
            path.display()
        ))),
        Ok(m) if !m.is_file() => Err(not_a_file(path, m.file_type())),
        _ => Ok(()),
    }
}

/// The error for an output `path` that is of type `kind`, not a file.
fn not_a_file(path: &Path, kind: std::fs::FileType) -> Error {
    use std::os::unix::fs::FileTypeExt;
    let what = if kind.is_dir() {
        "a directory"
    } else if kind.is_fifo() {
        "a pipe (a FIFO, or a standard output piped to a command)"
    } else if kind.is_char_device() {
        "a terminal or other device"
    } else if kind.is_socket() {
        "a socket"
    } else {
        "a device"
    };
    Error::Usage(format!(
        "{}: is not a regular file but {what}; mirage writes only regular files (name a file)",
        path.display()
    ))
}

/// Where `path` leads through its symbolic links (the file a link names,
/// even one not made yet), so that an output written through a link
/// replaces the file, not the link. At most 40 links, as the kernel allows.
fn through_links(path: &Path) -> std::path::PathBuf {
    let mut p = path.to_path_buf();
    for _ in 0..40 {
        let is_link = std::fs::symlink_metadata(&p).is_ok_and(|m| m.file_type().is_symlink());
        let Some(target) = is_link.then(|| std::fs::read_link(&p).ok()).flatten() else {
            break;
        };
        p = match p.parent() {
            Some(dir) if target.is_relative() => dir.join(target),
            _ => target,
        };
    }
    p
}

/// Encodes `image` as an 8-bit sRGB PNG next to `path`, then renames it into
/// place, so readers see either the old file or the whole new one.
pub fn write_png(image: &RgbImage, path: &Path) -> Result<()> {
    write_with(path, |w| {
        image
            .write_to(w, image::ImageFormat::Png)
            .map_err(|e| match e {
                image::ImageError::IoError(e) => Error::Io {
                    path: path.to_path_buf(),
                    source: e,
                },
                e => Error::Encode {
                    path: path.to_path_buf(),
                    message: e.to_string(),
                },
            })
    })
}

/// Writes `bytes` to a temporary file next to `path`, flushes it to disk and
/// renames it into place: readers see the old file or the whole new one, and
/// a full disk is an error, not a truncated file.
pub fn write_atomically(path: &Path, bytes: &[u8]) -> Result<()> {
    stage_bytes(path, bytes)?.commit()
}

/// The one way mirage writes a file: [`stage`] it, then [`Staged::commit`].
fn write_with(
    path: &Path,
    write: impl FnOnce(&mut std::io::BufWriter<std::fs::File>) -> Result<()>,
) -> Result<()> {
    stage(path, write)?.commit()
}

/// A file written whole to a temporary file next to its path, waiting to be
/// renamed into place. Dropped uncommitted, the temporary file is removed
/// and whatever is at the path stays as it was: several files can be
/// staged first and committed only when all of them were written.
#[must_use = "a staged file is removed unless committed"]
pub struct Staged {
    tmp: std::path::PathBuf,
    /// Where it goes (through any links).
    path: std::path::PathBuf,
    /// The path as given, for messages.
    shown: std::path::PathBuf,
    done: bool,
}

/// Stages `bytes` for `path` (see [`Staged`]).
pub fn stage_bytes(path: &Path, bytes: &[u8]) -> Result<Staged> {
    use std::io::Write;
    stage(path, |w| {
        w.write_all(bytes).map_err(|source| Error::Io {
            path: path.to_path_buf(),
            source,
        })
    })
}

/// `write` fills a temporary file next to `path`; its buffer is flushed
/// (that error is not lost) and the file synced. On any failure, or when the
/// process is interrupted (`interrupt`), the temporary file is removed.
fn stage(
    path: &Path,
    write: impl FnOnce(&mut std::io::BufWriter<std::fs::File>) -> Result<()>,
) -> Result<Staged> {
    check_replaceable(path)?;
    // Through a link, the file it names is replaced (beside it, so that the
    // rename stays on one file system), and the link kept.
    let target = through_links(path);
    let name = target
        .file_name()
        .map(|n| n.to_string_lossy().into_owned())
        .unwrap_or_default();
    // A name near the 255-byte limit leaves no room for the temporary's
    // affixes: only its first 180 bytes go into the temporary's name.
    let mut cut = name.len().min(180);
    while !name.is_char_boundary(cut) {
        cut -= 1;
    }
    let tmp = target.with_file_name(format!(
        ".{}.{}.{}.tmp",
        &name[..cut],
        std::process::id(),
        next_tmp()
    ));
    let io = |source| Error::Io {
        path: path.to_path_buf(),
        source,
    };
    crate::interrupt::track(&tmp);
    // From here on, dropping it removes the temporary file.
    let staged = Staged {
        tmp,
        path: target.clone(),
        shown: path.to_path_buf(),
        done: false,
    };
    let file = std::fs::File::create(&staged.tmp).map_err(io)?;
    // A file replaced keeps its permissions (a private 600 stays private).
    // Best effort: some file systems (FUSE, CIFS) refuse a chmod.
    if let Ok(old) = std::fs::metadata(&target) {
        keep_owner(&file, &old, path);
        if let Err(e) = file.set_permissions(old.permissions()) {
            log::debug!("could not keep the permissions of {}: {e}", path.display());
        }
    }
    let mut w = std::io::BufWriter::new(file);
    write(&mut w)?;
    let file = w.into_inner().map_err(|e| io(e.into_error()))?;
    file.sync_all().map_err(io)?;
    Ok(staged)
}

/// Gives the new file the owner and group of the one it replaces, where
/// they differ: root rewriting a user's capture must not leave it owned by
/// root. Best effort, like the permissions: only root may give a file away,
/// and a user may change its group only to one of their own.
fn keep_owner(file: &std::fs::File, old: &std::fs::Metadata, path: &Path) {
    use std::os::unix::fs::MetadataExt;
    let Ok(new) = file.metadata() else { return };
    if (new.uid(), new.gid()) == (old.uid(), old.gid()) {
        return;
    }
    if let Err(e) = std::os::unix::fs::fchown(file, Some(old.uid()), Some(old.gid())) {
        log::debug!("could not keep the owner of {}: {e}", path.display());
    }
}

impl Staged {
    /// Renames the file into place (readers see the old file or the whole
    /// new one) and syncs its directory.
    pub fn commit(mut self) -> Result<()> {
        test_delay();
        std::fs::rename(&self.tmp, &self.path).map_err(|source| Error::Io {
            path: self.shown.clone(),
            source,
        })?;
        self.done = true;
        crate::interrupt::untrack(&self.tmp);
        sync_parent(&self.path);
        Ok(())
    }
}

impl Drop for Staged {
    fn drop(&mut self) {
        if !self.done {
            let _ = std::fs::remove_file(&self.tmp);
            crate::interrupt::untrack(&self.tmp);
        }
    }
}

/// For the tests of interrupted writes only: `MIRAGE_TEST_WRITE_DELAY_MS`
/// holds each written file as a temporary this long before its rename.
fn test_delay() {
    if let Some(ms) = std::env::var("MIRAGE_TEST_WRITE_DELAY_MS")
        .ok()
        .and_then(|v| v.parse::<u64>().ok())
    {
        std::thread::sleep(std::time::Duration::from_millis(ms.min(60_000)));
    }
}

/// Flushes the directory entry of a file just renamed into place, so that
/// the rename survives a crash. Best effort: some file systems cannot sync a
/// directory, and the file itself is already whole on disk.
fn sync_parent(path: &Path) {
    let dir = match path.parent() {
        Some(d) if !d.as_os_str().is_empty() => d,
        _ => Path::new("."),
    };
    if let Err(e) = std::fs::File::open(dir).and_then(|d| d.sync_all()) {
        log::debug!("could not sync the directory {}: {e}", dir.display());
    }
}

/// The most bytes read from a scene or capture-set file.
pub const MAX_SCENE_BYTES: u64 = 16 << 20;
/// The most bytes read from an OBJ or MTL file.
pub const MAX_MESH_BYTES: u64 = 1 << 30;
/// The most bytes read from a texture file (encoded).
pub const MAX_TEXTURE_BYTES: u64 = 256 << 20;
/// The most bytes read from an image given to `compare` or `diff` (encoded).
pub const MAX_IMAGE_BYTES: u64 = 1 << 30;

/// Reads the regular file `path`, refusing anything larger than `max` bytes
/// (and anything that is not a regular file, such as a FIFO, which could
/// block for ever, or a device such as /dev/zero, which never ends). The
/// check comes before the file is opened: opening a FIFO blocks.
pub fn read_bounded(path: &Path, max: u64) -> Result<Vec<u8>> {
    read_limited(path, max).map_err(|e| match e.kind() {
        std::io::ErrorKind::InvalidInput | std::io::ErrorKind::FileTooLarge => {
            Error::input(path, "file", e.to_string())
        }
        _ => Error::Io {
            path: path.to_path_buf(),
            source: e,
        },
    })
}

/// [`read_bounded`] as an I/O result: a non-regular file is
/// `InvalidInput`, one over `max` bytes `FileTooLarge`, each with a message.
pub fn read_limited(path: &Path, max: u64) -> std::io::Result<Vec<u8>> {
    use std::io::{Error as IoError, ErrorKind, Read};
    let meta = std::fs::metadata(path)?;
    if !meta.is_file() {
        return Err(IoError::new(
            ErrorKind::InvalidInput,
            "not a regular file (a directory, FIFO or device cannot be read as input)",
        ));
    }
    let too_large = || {
        IoError::new(
            ErrorKind::FileTooLarge,
            format!("larger than the {} MiB such a file may be", max >> 20),
        )
    };
    if meta.len() > max {
        return Err(too_large());
    }
    let mut bytes = Vec::with_capacity(meta.len() as usize);
    // Bounded again while reading: the file may grow after the check.
    std::fs::File::open(path)?
        .take(max + 1)
        .read_to_end(&mut bytes)?;
    if bytes.len() as u64 > max {
        return Err(too_large());
    }
    Ok(bytes)
}
