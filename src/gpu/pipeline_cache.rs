//! The pipeline cache on disk: one `VkPipelineCache` per context, loaded from
//! the user's cache directory when the context is created and written back
//! (atomically) when it is dropped, if pipelines were added to it.
//!
//! The file is `pipelines-<key>.bin` where the key hashes the mirage version
//! and the device (vendor, device and driver version, pipeline-cache UUID), so
//! another driver or build never reads it. Its content is checked before the
//! driver sees it — a header of our own (magic, format, length, SHA-256 of the
//! payload), then the Vulkan header inside the payload — because drivers are
//! not required to survive corrupt data. Anything wrong with the file (cut
//! short, bit-flipped, another device's, not a regular file, too large) is
//! ignored with a warning and replaced on exit. The cache is an optimisation
//! only: failing to read or write it never fails a command.
//!
//! Where: `$MIRAGE_CACHE_DIR` if set (empty: no disk cache), else
//! `$XDG_CACHE_HOME/mirage`, else `$HOME/.cache/mirage`.

use std::path::{Path, PathBuf};

use ash::vk;
use sha2::{Digest, Sha256};

/// Our file's first bytes.
const MAGIC: &[u8; 8] = b"MIRAGEPC";
/// The layout of our header; bump when it changes.
const FORMAT: u32 = 1;
/// magic + format + payload length + SHA-256.
const HEADER: usize = 8 + 4 + 8 + 32;
/// The largest file read (a pipeline cache is kilobytes to a few megabytes).
pub const MAX_FILE: u64 = 256 << 20;

/// The file of the device `properties` describes, if there is a cache directory.
pub fn path_for(properties: &vk::PhysicalDeviceProperties) -> Option<PathBuf> {
    cache_dir().map(|dir| file_in(&dir, properties))
}

/// The cache file of the device `properties` describes in `dir`.
fn file_in(dir: &Path, properties: &vk::PhysicalDeviceProperties) -> PathBuf {
    let mut key = Sha256::new();
    key.update(env!("CARGO_PKG_VERSION").as_bytes());
    key.update(properties.vendor_id.to_le_bytes());
    key.update(properties.device_id.to_le_bytes());
    key.update(properties.driver_version.to_le_bytes());
    key.update(properties.pipeline_cache_uuid);
    let key = key.finalize();
    let hex: String = key[..8].iter().map(|b| format!("{b:02x}")).collect();
    dir.join(format!("pipelines-{hex}.bin"))
}

fn cache_dir() -> Option<PathBuf> {
    let non_empty = |v: std::ffi::OsString| (!v.is_empty()).then(|| PathBuf::from(v));
    if let Some(dir) = std::env::var_os("MIRAGE_CACHE_DIR") {
        return non_empty(dir);
    }
    // The XDG base-directory spec: a relative path is to be ignored (it
    // would put the cache wherever the command happens to run).
    let absolute = |v: std::ffi::OsString| non_empty(v).filter(|p| p.is_absolute());
    if let Some(dir) = std::env::var_os("XDG_CACHE_HOME").and_then(absolute) {
        return Some(dir.join("mirage"));
    }
    std::env::var_os("HOME")
        .and_then(absolute)
        .map(|home| home.join(".cache").join("mirage"))
}

/// The driver's data stored in `path`, or `None` (with a warning saying why,
/// except for a file that does not exist yet) when it cannot be used.
pub fn load(path: &Path, properties: &vk::PhysicalDeviceProperties) -> Option<Vec<u8>> {
    if !path.exists() {
        return None;
    }
    if !usable(path) {
        log::warn!(
            "the pipeline cache {} is not a regular file; no cache is used (remove it to have one)",
            path.display()
        );
        return None;
    }
    let checked = crate::output::read_limited(path, MAX_FILE)
        .map_err(|e| e.to_string())
        .and_then(|bytes| unwrap_file(&bytes).map(<[u8]>::to_vec))
        .and_then(|payload| check_vulkan_header(&payload, properties).map(|()| payload));
    match checked {
        Ok(payload) => Some(payload),
        Err(why) => {
            log::warn!(
                "ignoring the pipeline cache {}: {why}; it will be replaced",
                path.display()
            );
            None
        }
    }
}

/// Writes `payload` (the driver's data) to `path` in our format, atomically.
pub fn save(path: &Path, payload: &[u8]) {
    if path.exists() && !usable(path) {
        return; // said when it was loaded
    }
    let result = path
        .parent()
        .map_or(Ok(()), |dir| {
            if dir.exists() && !dir.is_dir() {
                return Err(format!("{} is not a directory", dir.display()));
            }
            std::fs::create_dir_all(dir).map_err(|e| e.to_string())
        })
        .and_then(|()| {
            crate::output::write_atomically(path, &wrap_file(payload)).map_err(|e| e.to_string())
        });
    if let Err(why) = result {
        log::warn!(
            "could not write the pipeline cache {}: {why}",
            path.display()
        );
    }
}

/// Whether the cache file at `path` (which exists) is a regular file,
/// through any links: a directory, FIFO or device there is left alone.
fn usable(path: &Path) -> bool {
    std::fs::metadata(path).is_ok_and(|m| m.is_file())
}

/// Our header followed by `payload`.
pub fn wrap_file(payload: &[u8]) -> Vec<u8> {
    let mut out = Vec::with_capacity(HEADER + payload.len());
    out.extend_from_slice(MAGIC);
    out.extend_from_slice(&FORMAT.to_le_bytes());
    out.extend_from_slice(&(payload.len() as u64).to_le_bytes());
    out.extend_from_slice(&Sha256::digest(payload));
    out.extend_from_slice(payload);
    out
}

/// The payload of a file [`wrap_file`] wrote, or what is wrong with it.
pub fn unwrap_file(bytes: &[u8]) -> Result<&[u8], String> {
    if bytes.len() < HEADER || &bytes[..8] != MAGIC {
        return Err("not a mirage pipeline cache".into());
    }
    let format = u32::from_le_bytes(bytes[8..12].try_into().expect("4 bytes"));
    if format != FORMAT {
        return Err(format!("format {format}, expected {FORMAT}"));
    }
    let len = u64::from_le_bytes(bytes[12..20].try_into().expect("8 bytes"));
    let payload = &bytes[HEADER..];
    if payload.len() as u64 != len {
        return Err(format!(
            "{} bytes of data, the header says {len} (cut short?)",
            payload.len()
        ));
    }
    if Sha256::digest(payload)[..] != bytes[20..52] {
        return Err("its checksum does not match (corrupt)".into());
    }
    Ok(payload)
}

/// Checks the header Vulkan puts first in pipeline-cache data against the
/// device (VkPipelineCacheHeaderVersionOne).
pub fn check_vulkan_header(
    data: &[u8],
    properties: &vk::PhysicalDeviceProperties,
) -> Result<(), String> {
    let word = |i: usize| {
        data.get(i * 4..i * 4 + 4)
            .map(|b| u32::from_le_bytes(b.try_into().expect("4 bytes")))
    };
    let (Some(size), Some(version), Some(vendor), Some(device)) =
        (word(0), word(1), word(2), word(3))
    else {
        return Err("the driver's header is cut short".into());
    };
    let uuid = data.get(16..32);
    if (size as usize) < 32 || size as usize > data.len() {
        return Err(format!("the driver's header claims {size} bytes"));
    }
    if version != vk::PipelineCacheHeaderVersion::ONE.as_raw() as u32
        || vendor != properties.vendor_id
        || device != properties.device_id
        || uuid != Some(&properties.pipeline_cache_uuid[..])
    {
        return Err("it was written for another device or driver".into());
    }
    Ok(())
}

/// Creates the context's pipeline cache, seeded from `path` when it holds
/// usable data. Returns the cache and the size of the data it started with.
pub fn create(
    device: &ash::Device,
    properties: &vk::PhysicalDeviceProperties,
    path: Option<&Path>,
) -> (vk::PipelineCache, usize) {
    let initial = path.and_then(|p| load(p, properties)).unwrap_or_default();
    let info = vk::PipelineCacheCreateInfo::default().initial_data(&initial);
    // SAFETY: valid create info; the data was checked against this device.
    match super::fault::create().and_then(|()| unsafe { device.create_pipeline_cache(&info, None) })
    {
        Ok(cache) => (cache, initial.len()),
        Err(e) => {
            log::warn!("could not create a pipeline cache ({e}); pipelines are built uncached");
            (vk::PipelineCache::null(), 0)
        }
    }
}

/// Writes `cache` to `path` if it grew since it was loaded (`loaded` bytes),
/// then destroys it. Call before the device is destroyed.
pub fn save_and_destroy(
    device: &ash::Device,
    cache: vk::PipelineCache,
    path: Option<&Path>,
    loaded: usize,
) {
    if cache == vk::PipelineCache::null() {
        return;
    }
    if let Some(path) = path {
        // SAFETY: the cache is valid; no pipeline is being created.
        match unsafe { device.get_pipeline_cache_data(cache) } {
            Ok(data) if data.len() != loaded && !data.is_empty() => save(path, &data),
            Ok(_) => {}
            Err(e) => log::warn!("could not read the pipeline cache back ({e})"),
        }
    }
    // SAFETY: no pipeline creation uses the cache any more.
    unsafe { device.destroy_pipeline_cache(cache, None) };
}

#[cfg(test)]
mod tests {
    use super::*;

    fn properties() -> vk::PhysicalDeviceProperties {
        vk::PhysicalDeviceProperties {
            vendor_id: 0x10005,
            device_id: 7,
            pipeline_cache_uuid: [3; 16],
            ..Default::default()
        }
    }

    fn vulkan_data(p: &vk::PhysicalDeviceProperties) -> Vec<u8> {
        let mut d = Vec::new();
        for w in [32u32, 1, p.vendor_id, p.device_id] {
            d.extend_from_slice(&w.to_le_bytes());
        }
        d.extend_from_slice(&p.pipeline_cache_uuid);
        d.extend_from_slice(b"driver data");
        d
    }

    #[test]
    fn a_written_file_reads_back() {
        let data = vulkan_data(&properties());
        let file = wrap_file(&data);
        assert_eq!(unwrap_file(&file).unwrap(), &data[..]);
        assert!(check_vulkan_header(&data, &properties()).is_ok());
    }

    #[test]
    fn damaged_files_are_refused() {
        let file = wrap_file(&vulkan_data(&properties()));
        let mut flipped = file.clone();
        *flipped.last_mut().unwrap() ^= 1;
        assert!(unwrap_file(&flipped).unwrap_err().contains("checksum"));
        assert!(unwrap_file(&file[..file.len() - 1])
            .unwrap_err()
            .contains("cut short"));
        assert!(unwrap_file(b"garbage").is_err());
        assert!(unwrap_file(&[]).is_err());
    }

    #[test]
    fn another_devices_data_is_refused() {
        let data = vulkan_data(&properties());
        let mut other = properties();
        other.pipeline_cache_uuid[0] = 9;
        assert!(check_vulkan_header(&data, &other).is_err());
        other = properties();
        other.device_id = 8;
        assert!(check_vulkan_header(&data, &other).is_err());
        assert!(check_vulkan_header(&data[..20], &properties()).is_err());
    }

    #[test]
    fn the_file_name_depends_on_the_driver() {
        let a = properties();
        let mut b = properties();
        b.driver_version = 99;
        let dir = Path::new("/tmp/cache");
        assert_ne!(file_in(dir, &a), file_in(dir, &b));
        assert!(file_in(dir, &a).starts_with(dir));
    }
}
