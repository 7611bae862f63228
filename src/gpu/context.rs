//! The Vulkan instance, device, queue and allocator: the root every GPU resource
//! holds an `Arc` to, so nothing outlives the device it was made from.

use std::mem::ManuallyDrop;
use std::sync::{Arc, Mutex, MutexGuard};

use ash::{ext, khr, vk};
use gpu_allocator::vulkan::{Allocator, AllocatorCreateDesc};
use raw_window_handle::{RawDisplayHandle, RawWindowHandle};

use super::device::{
    create_device, create_instance, device_name, driver_description, pick_depth_format,
    pick_device, pick_hdr_format, statistics_crash_interpolated,
};
use super::pipeline_cache;
use super::validation::{messenger_info, ValidationCounts};
use crate::error::{Error, Result, VkContext};

/// The install line printed whenever Vulkan itself is missing.
pub const DRIVER_HINT: &str =
    "install a Vulkan driver, e.g. on Debian/Ubuntu: sudo apt-get install mesa-vulkan-drivers";

/// How to create a [`Context`].
#[derive(Debug, Clone, Default)]
pub struct ContextOptions {
    /// Enable the Khronos validation layer with synchronization validation.
    pub validation: bool,
    /// Device selection: an index into the device list or a substring of the
    /// device name. `None` reads `MIRAGE_DEVICE`, then prefers a discrete GPU.
    pub device: Option<String>,
    /// Present to this window: creates its surface and enables swapchains. The
    /// window must outlive the context.
    pub window: Option<(RawDisplayHandle, RawWindowHandle)>,
    /// Enable `pipelineStatisticsQuery` where the device offers it, so that
    /// frames count the main pass's triangles and fragments (`mirage bench
    /// --passes`). Off by default: nothing else needs it, and lavapipe of
    /// Mesa 22 crashes drawing some scenes while a statistics query is
    /// active ([`Context::statistics_crash_interpolated`]).
    pub pipeline_statistics: bool,
    /// Make every colour-output state (blend, write mask) part of its
    /// pipeline, even where the device can set it per draw: one scene
    /// pipeline per pass instead of one for all three (tests compare the
    /// two ways).
    pub static_output: bool,
}

/// A window surface and the loader for its queries.
pub struct Surface {
    /// `VK_KHR_surface` functions.
    pub loader: khr::surface::Instance,
    /// The surface.
    pub surface: vk::SurfaceKHR,
}

/// Instance, device, queue and memory allocator.
pub struct Context {
    // Field order does not matter: Drop tears down explicitly.
    entry: ash::Entry,
    instance: ash::Instance,
    debug: Option<(ext::debug_utils::Instance, vk::DebugUtilsMessengerEXT)>,
    surface: Option<Surface>,
    physical: vk::PhysicalDevice,
    device: ash::Device,
    queue: Mutex<vk::Queue>,
    queue_family: u32,
    allocator: ManuallyDrop<Mutex<Allocator>>,
    validation: Arc<ValidationCounts>,
    properties: vk::PhysicalDeviceProperties,
    depth_format: vk::Format,
    hdr_format: vk::Format,
    device_name: String,
    driver: String,
    /// Set when submitted work did not finish in time (see [`Context::is_stuck`]).
    stuck: std::sync::atomic::AtomicBool,
    multiview_feature: bool,
    /// `pipelineStatisticsQuery` is enabled.
    pipeline_statistics: bool,
    statistics_crash_interpolated: bool,
    /// Every pipeline is built through it; saved to `cache_file` on drop.
    pipeline_cache: vk::PipelineCache,
    cache_file: Option<std::path::PathBuf>,
    /// Bytes of driver data the cache started with.
    cache_loaded: usize,
    multiview_trusted: bool,
    multiview: bool,
    /// `VK_EXT_extended_dynamic_state3`'s commands, where the colour
    /// output is set per draw ([`Context::dynamic_output`]).
    dynamic_output: Option<ext::extended_dynamic_state3::Device>,
}

impl Context {
    /// Loads Vulkan, picks a device and creates it with the Vulkan 1.3 features
    /// mirage needs.
    pub fn new(options: &ContextOptions) -> Result<Arc<Context>> {
        // SAFETY: loading the system Vulkan loader; its symbols are used through ash.
        let entry = unsafe { ash::Entry::load() }.map_err(|e| {
            Error::NoVulkan(format!(
                "cannot load the Vulkan loader ({e}); {DRIVER_HINT}"
            ))
        })?;
        let validation = Arc::new(ValidationCounts::default());
        let window_extensions = match options.window {
            Some((display, _)) => ash_window::enumerate_required_extensions(display)
                .map_err(|e| {
                    Error::NoVulkan(format!(
                        "this Vulkan driver cannot present to windows here: {e}"
                    ))
                })?
                .to_vec(),
            None => Vec::new(),
        };
        let instance =
            create_instance(&entry, options.validation, &validation, &window_extensions)?;
        let mut partial = Partial {
            instance: instance.clone(),
            debug: None,
            surface: None,
            armed: true,
        };
        if options.validation {
            let loader = ext::debug_utils::Instance::new(&entry, &instance);
            // SAFETY: the counts Arc outlives the messenger (destroyed in Drop before it).
            let messenger = super::fault::create()
                .and_then(|()| unsafe {
                    loader.create_debug_utils_messenger(&messenger_info(&validation), None)
                })
                .ctx("creating the debug messenger")?;
            partial.debug = Some((loader, messenger));
        }
        if let Some((display, window)) = options.window {
            // SAFETY: the caller keeps the window alive for the context's lifetime.
            let surface =
                unsafe { ash_window::create_surface(&entry, &instance, display, window, None) }
                    .ctx("creating a window surface")?;
            partial.surface = Some(Surface {
                loader: khr::surface::Instance::new(&entry, &instance),
                surface,
            });
        }
        let selector = options
            .device
            .clone()
            // Not UTF-8: matched as written (lossily), so that it is refused
            // as naming no device rather than ignored.
            .or_else(|| {
                std::env::var_os("MIRAGE_DEVICE").map(|v| v.to_string_lossy().into_owned())
            });
        let (physical, queue_family) = pick_device(&instance, selector.as_deref())?;
        if let Some(s) = &partial.surface {
            // SAFETY: valid handles; plain query.
            let ok = unsafe {
                s.loader
                    .get_physical_device_surface_support(physical, queue_family, s.surface)
            }
            .ctx("querying presentation support")?;
            if !ok {
                return Err(Error::NoVulkan(format!(
                    "{} cannot present to this window from its graphics queue",
                    device_name(&instance, physical)
                )));
            }
        }
        let created = create_device(
            &instance,
            physical,
            queue_family,
            partial.surface.is_some(),
            options.pipeline_statistics,
            !options.static_output,
        )?;
        let device = created.device;
        let statistics_crash_interpolated =
            created.pipeline_statistics && statistics_crash_interpolated(&instance, physical);
        let multiview_trusted = created.multiview && !created.multiview_misrenders;
        if created.multiview_misrenders {
            log::info!(
                "multiview is offered but known to render wrongly on this driver; \
                 rendering one view per pass"
            );
        }
        let multiview = multiview_trusted && !multiview_disabled_by_env();
        // SAFETY: the family was checked to exist; queue 0 was requested.
        let queue = unsafe { device.get_device_queue(queue_family, 0) };
        let allocator = Allocator::new(&AllocatorCreateDesc {
            instance: instance.clone(),
            device: device.clone(),
            physical_device: physical,
            debug_settings: Default::default(),
            buffer_device_address: false,
            allocation_sizes: Default::default(),
        });
        let allocator = match allocator {
            Ok(a) => a,
            Err(e) => {
                // SAFETY: nothing was created from the device yet.
                unsafe { device.destroy_device(None) };
                return Err(e.into());
            }
        };
        // SAFETY: physical is a valid handle from enumerate_physical_devices.
        let properties = unsafe { instance.get_physical_device_properties(physical) };
        let depth_format = pick_depth_format(&instance, physical);
        let hdr_format = pick_hdr_format(&instance, physical);
        let device_name = properties
            .device_name_as_c_str()
            .map(|s| s.to_string_lossy().into_owned())
            .unwrap_or_default();
        let driver = driver_description(&instance, physical);
        let (instance, debug, surface) = partial.take();
        let Some(depth_format) = depth_format else {
            // SAFETY: tearing down what was created above, children first.
            unsafe {
                drop(allocator);
                device.destroy_device(None);
                destroy_instance(&instance, debug, surface);
            }
            return Err(Error::NoVulkan(format!(
                "{device_name} supports neither D32_SFLOAT_S8_UINT nor D24_UNORM_S8_UINT as a depth-stencil attachment"
            )));
        };
        log::info!("Vulkan device: {device_name} (depth-stencil {depth_format:?})");
        let cache_file = pipeline_cache::path_for(&properties);
        let (pipeline_cache, cache_loaded) =
            pipeline_cache::create(&device, &properties, cache_file.as_deref());
        let dynamic_output = created
            .dynamic_output
            .then(|| ext::extended_dynamic_state3::Device::new(&instance, &device));
        Ok(Arc::new(Context {
            entry,
            instance,
            debug,
            surface,
            physical,
            device,
            queue: Mutex::new(queue),
            queue_family,
            allocator: ManuallyDrop::new(Mutex::new(allocator)),
            validation,
            properties,
            depth_format,
            hdr_format,
            device_name,
            driver,
            stuck: std::sync::atomic::AtomicBool::new(false),
            multiview_feature: created.multiview,
            pipeline_statistics: created.pipeline_statistics,
            statistics_crash_interpolated,
            multiview_trusted,
            multiview,
            dynamic_output,
            pipeline_cache,
            cache_file,
            cache_loaded,
        }))
    }

    /// The commands that set a draw's colour blending and write mask, where
    /// the device has `VK_EXT_extended_dynamic_state3` with them and the
    /// context was not asked for static output
    /// ([`ContextOptions::static_output`]): the scene pipelines then make one
    /// pipeline serve shaded, blended and stencil-only passes, which on
    /// lavapipe saves about a fifth of the time spent making the showcase's
    /// pipelines (docs/performance.md, change 35).
    pub fn dynamic_output(&self) -> Option<&ext::extended_dynamic_state3::Device> {
        self.dynamic_output.as_ref()
    }

    /// The logical device.
    pub fn device(&self) -> &ash::Device {
        &self.device
    }

    /// The instance.
    pub fn instance(&self) -> &ash::Instance {
        &self.instance
    }

    /// The loader entry points.
    pub fn entry(&self) -> &ash::Entry {
        &self.entry
    }

    /// The window surface, when the context was made for one.
    pub fn surface(&self) -> Option<&Surface> {
        self.surface.as_ref()
    }

    /// The physical device in use.
    pub fn physical_device(&self) -> vk::PhysicalDevice {
        self.physical
    }

    /// The graphics queue, locked for submission.
    pub(crate) fn queue(&self) -> MutexGuard<'_, vk::Queue> {
        self.queue.lock().unwrap_or_else(|p| p.into_inner())
    }

    /// Family of the graphics queue.
    pub fn queue_family(&self) -> u32 {
        self.queue_family
    }

    /// The memory allocator.
    pub(crate) fn allocator(&self) -> MutexGuard<'_, Allocator> {
        self.allocator.lock().unwrap_or_else(|p| p.into_inner())
    }

    /// Validation message counts (all zero when validation is off).
    pub fn validation(&self) -> Arc<ValidationCounts> {
        self.validation.clone()
    }

    /// Device limits.
    pub fn limits(&self) -> &vk::PhysicalDeviceLimits {
        &self.properties.limits
    }

    /// The depth-stencil format chosen for this device.
    pub fn depth_format(&self) -> vk::Format {
        self.depth_format
    }

    /// The linear colour format passes render and blend in: 32-bit float where
    /// the device can blend it, else 16-bit (whose rounding moves about one in
    /// two thousand values by one 8-bit step).
    pub fn hdr_format(&self) -> vk::Format {
        self.hdr_format
    }

    /// Whether techniques should render several views in one pass with
    /// multiview (a non-zero view mask): the device has the feature, its
    /// driver is not known to misrender it (see [`Context::multiview_trusted`])
    /// and `MIRAGE_NO_MULTIVIEW` (`1`, `true`, `yes`, `on`) was not set when
    /// the context was made. The variable lets the one-view-per-pass fallback
    /// be tested on devices that have multiview.
    pub fn has_multiview(&self) -> bool {
        self.multiview
    }

    /// Whether pipeline-statistics queries are enabled on the device.
    pub fn pipeline_statistics(&self) -> bool {
        self.pipeline_statistics
    }

    /// Whether a pipeline-statistics query must not be active while
    /// `interpolated` curved views are drawn: lavapipe of Mesa 22 (seen with
    /// 22.3.6) crashes in its rasterizer threads there (a segmentation
    /// fault in `mirage render --reflect interpolated` on chrome_sphere
    /// with any statistic counted; `facets` and `explosion` are unharmed).
    /// Such frames are not counted.
    pub fn statistics_crash_interpolated(&self) -> bool {
        self.statistics_crash_interpolated
    }

    /// Whether the `multiview` feature is enabled on the device, whatever
    /// `MIRAGE_NO_MULTIVIEW` says: view masks are valid exactly when this is true.
    pub fn multiview_feature(&self) -> bool {
        self.multiview_feature
    }

    /// Whether the feature is enabled and the driver is not known to
    /// render it wrongly (lavapipe of Mesa 22 draws view 0 only), whatever
    /// `MIRAGE_NO_MULTIVIEW` says.
    pub fn multiview_trusted(&self) -> bool {
        self.multiview_trusted
    }

    /// The pipeline cache every pipeline is created through (may be null).
    pub fn pipeline_cache(&self) -> vk::PipelineCache {
        self.pipeline_cache
    }

    /// Bytes of the device's largest device-local memory heap (for lavapipe,
    /// the host's memory).
    pub fn device_memory(&self) -> u64 {
        // SAFETY: plain query on a valid physical device.
        let props = unsafe {
            self.instance
                .get_physical_device_memory_properties(self.physical)
        };
        props.memory_heaps[..props.memory_heap_count as usize]
            .iter()
            .filter(|h| h.flags.contains(vk::MemoryHeapFlags::DEVICE_LOCAL))
            .map(|h| h.size)
            .max()
            .unwrap_or(u64::MAX)
    }

    /// The most bytes one memory allocation may hold (Vulkan 1.1's
    /// `maxMemoryAllocationSize`; 2 GiB on lavapipe), so one image too.
    pub fn max_allocation(&self) -> u64 {
        let mut m3 = vk::PhysicalDeviceMaintenance3Properties::default();
        let mut props = vk::PhysicalDeviceProperties2::default().push_next(&mut m3);
        // SAFETY: plain query on a valid physical device of a 1.1+ instance.
        unsafe {
            self.instance
                .get_physical_device_properties2(self.physical, &mut props)
        };
        match m3.max_memory_allocation_size {
            0 => u64::MAX,
            n => n,
        }
    }

    /// Whether the device is the CPU (lavapipe): its "GPU" work runs on the
    /// cores the host's work needs too.
    pub fn is_cpu(&self) -> bool {
        self.properties.device_type == vk::PhysicalDeviceType::CPU
    }

    /// Human-readable device name.
    pub fn device_name(&self) -> &str {
        &self.device_name
    }

    /// The device, driver and Vulkan version in one line (see
    /// `device::driver_description`).
    pub fn driver(&self) -> &str {
        &self.driver
    }

    /// Whether submitted work never finished (a wait timed out). The GPU may
    /// still be using anything, so from then on every RAII type leaks what
    /// it owns instead of destroying it, and the context leaks the device:
    /// freeing memory a running GPU reads crashes the process, and waiting
    /// for it could hang for ever. The error that timed out reaches the user.
    pub fn is_stuck(&self) -> bool {
        self.stuck.load(std::sync::atomic::Ordering::Acquire)
    }

    /// Marks the context stuck (see [`Context::is_stuck`]).
    pub fn mark_stuck(&self) {
        self.stuck.store(true, std::sync::atomic::Ordering::Release);
        ANY_STUCK.store(true, std::sync::atomic::Ordering::Release);
    }
}

impl Drop for Context {
    fn drop(&mut self) {
        if self.is_stuck() {
            log::error!("leaving the Vulkan device alive: submitted work never finished");
            return;
        }
        // SAFETY: every resource holds an Arc<Context>, so all of them are gone;
        // waiting idle makes sure no submitted work still uses them.
        unsafe {
            let _ = self.device.device_wait_idle();
        }
        let leaks = self.allocator().generate_report().allocations;
        for leak in &leaks {
            log::error!(
                "GPU allocation leaked at shutdown: {} ({} bytes)",
                leak.name,
                leak.size
            );
            self.validation.record_error();
        }
        pipeline_cache::save_and_destroy(
            &self.device,
            self.pipeline_cache,
            self.cache_file.as_deref(),
            self.cache_loaded,
        );
        // SAFETY: dropped exactly once, here, before the device it allocates from.
        unsafe { ManuallyDrop::drop(&mut self.allocator) };
        // SAFETY: children before parents: device, then messenger, then instance.
        unsafe {
            self.device.destroy_device(None);
            destroy_instance(&self.instance, self.debug.take(), self.surface.take());
        }
    }
}

static ANY_STUCK: std::sync::atomic::AtomicBool = std::sync::atomic::AtomicBool::new(false);

/// Whether any context of this process got stuck: its driver may still be
/// running work, so a program should then end without running the
/// libraries' exit handlers (the driver's teardown would crash under it).
pub fn any_stuck() -> bool {
    ANY_STUCK.load(std::sync::atomic::Ordering::Acquire)
}

/// Environment switch that makes [`Context::has_multiview`] report false.
pub const NO_MULTIVIEW_ENV: &str = "MIRAGE_NO_MULTIVIEW";

fn multiview_disabled_by_env() -> bool {
    std::env::var(NO_MULTIVIEW_ENV)
        .map(|v| matches!(v.to_ascii_lowercase().as_str(), "1" | "true" | "yes" | "on"))
        .unwrap_or(false)
}

/// Instance plus messenger created so far, destroyed if `Context::new` fails
/// before the `Context` exists to own them.
struct Partial {
    instance: ash::Instance,
    debug: Option<(ext::debug_utils::Instance, vk::DebugUtilsMessengerEXT)>,
    surface: Option<Surface>,
    armed: bool,
}

type Handles = (
    ash::Instance,
    Option<(ext::debug_utils::Instance, vk::DebugUtilsMessengerEXT)>,
    Option<Surface>,
);

impl Partial {
    /// Hands the handles over to the caller, who destroys them from now on.
    fn take(&mut self) -> Handles {
        self.armed = false;
        (
            self.instance.clone(),
            self.debug.take(),
            self.surface.take(),
        )
    }
}

impl Drop for Partial {
    fn drop(&mut self) {
        if self.armed {
            // SAFETY: nothing else owns these handles while Partial is armed.
            unsafe { destroy_instance(&self.instance, self.debug.take(), self.surface.take()) };
        }
    }
}

unsafe fn destroy_instance(
    instance: &ash::Instance,
    debug: Option<(ext::debug_utils::Instance, vk::DebugUtilsMessengerEXT)>,
    surface: Option<Surface>,
) {
    if let Some(s) = surface {
        // SAFETY: every swapchain of the surface is already destroyed.
        unsafe { s.loader.destroy_surface(s.surface, None) };
    }
    if let Some((loader, messenger)) = debug {
        // SAFETY: the messenger was created from this loader and is destroyed once.
        unsafe { loader.destroy_debug_utils_messenger(messenger, None) };
    }
    // SAFETY: the caller guarantees every child object is already destroyed.
    unsafe { instance.destroy_instance(None) };
}

/// A context for the crate's unit tests: None (the test is skipped) without
/// Vulkan locally; under `CI` that fails instead.
#[cfg(test)]
pub(crate) fn test_context(options: &ContextOptions) -> Option<Arc<Context>> {
    match Context::new(options) {
        Ok(ctx) => Some(ctx),
        Err(Error::NoVulkan(why)) if std::env::var_os("CI").is_none() => {
            crate::tell!("SKIPPED (no Vulkan; under CI this fails): {why}");
            None
        }
        Err(e) => panic!("{e}"),
    }
}

/// [`test_context`] with the validation layer on, as every GPU test runs
/// (its owner checks `validation()` once the context is gone).
#[cfg(test)]
pub(crate) fn validated_test_context() -> Option<Arc<Context>> {
    test_context(&ContextOptions {
        validation: true,
        ..ContextOptions::default()
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use gpu_allocator::vulkan::{AllocationCreateDesc, AllocationScheme};
    use gpu_allocator::MemoryLocation;

    /// mirage's own leak check: an allocation never freed is counted as an
    /// error when the context shuts down.
    #[test]
    fn a_leaked_allocation_is_reported_at_shutdown() {
        let Some(ctx) = test_context(&ContextOptions::default()) else {
            return;
        };
        let counts = ctx.validation();
        let requirements = vk::MemoryRequirements {
            size: 256,
            alignment: 16,
            memory_type_bits: u32::MAX,
        };
        let leaked = ctx.allocator().allocate(&AllocationCreateDesc {
            name: "deliberately leaked",
            requirements,
            location: MemoryLocation::CpuToGpu,
            linear: true,
            allocation_scheme: AllocationScheme::GpuAllocatorManaged,
        });
        assert!(leaked.is_ok());
        std::mem::forget(leaked);
        assert_eq!(counts.errors(), 0);
        drop(ctx);
        assert_eq!(counts.errors(), 1, "the leaked allocation was not reported");
    }
}
