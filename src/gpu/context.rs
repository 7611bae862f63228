//! The Vulkan instance, device, queue and allocator: the root every GPU resource
//! holds an `Arc` to, so nothing outlives the device it was made from.

use std::ffi::{c_char, CStr};
use std::mem::ManuallyDrop;
use std::sync::{Arc, Mutex, MutexGuard};

use ash::{ext, khr, vk};
use gpu_allocator::vulkan::{Allocator, AllocatorCreateDesc};
use raw_window_handle::{RawDisplayHandle, RawWindowHandle};

use super::validation::{messenger_info, ValidationCounts};
use crate::error::{Error, Result, VkContext};

const VALIDATION_LAYER: &CStr = c"VK_LAYER_KHRONOS_validation";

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
            let messenger =
                unsafe { loader.create_debug_utils_messenger(&messenger_info(&validation), None) }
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
            .or_else(|| std::env::var("MIRAGE_DEVICE").ok());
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
        let device = create_device(&instance, physical, queue_family, partial.surface.is_some())?;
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
        }))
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

    /// Human-readable device name.
    pub fn device_name(&self) -> &str {
        &self.device_name
    }
}

impl Drop for Context {
    fn drop(&mut self) {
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
        // SAFETY: dropped exactly once, here, before the device it allocates from.
        unsafe { ManuallyDrop::drop(&mut self.allocator) };
        // SAFETY: children before parents: device, then messenger, then instance.
        unsafe {
            self.device.destroy_device(None);
            destroy_instance(&self.instance, self.debug.take(), self.surface.take());
        }
    }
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

fn create_instance(
    entry: &ash::Entry,
    validation: bool,
    counts: &Arc<ValidationCounts>,
    window_extensions: &[*const c_char],
) -> Result<ash::Instance> {
    // SAFETY: plain query.
    let version =
        unsafe { entry.try_enumerate_instance_version() }.ctx("querying the Vulkan version")?;
    let version = version.unwrap_or(vk::API_VERSION_1_0);
    if version < vk::API_VERSION_1_3 {
        return Err(Error::NoVulkan(format!(
            "the Vulkan loader supports {}.{}, mirage needs 1.3; {DRIVER_HINT}",
            vk::api_version_major(version),
            vk::api_version_minor(version)
        )));
    }
    let app = vk::ApplicationInfo::default()
        .application_name(c"mirage")
        .engine_name(c"mirage")
        .api_version(vk::API_VERSION_1_3);
    let mut layers: Vec<*const c_char> = Vec::new();
    let mut extensions: Vec<*const c_char> = window_extensions.to_vec();
    if validation {
        // SAFETY: plain query.
        let available = unsafe { entry.enumerate_instance_layer_properties() }
            .ctx("listing instance layers")?;
        let present = available.iter().any(|l| {
            l.layer_name_as_c_str()
                .map(|n| n == VALIDATION_LAYER)
                .unwrap_or(false)
        });
        if !present {
            return Err(Error::NoVulkan(
                "validation was requested but VK_LAYER_KHRONOS_validation is not installed; \
                 on Debian/Ubuntu: sudo apt-get install vulkan-validationlayers"
                    .into(),
            ));
        }
        layers.push(VALIDATION_LAYER.as_ptr());
        extensions.push(ext::debug_utils::NAME.as_ptr());
        extensions.push(ext::validation_features::NAME.as_ptr());
    }
    let enables = [vk::ValidationFeatureEnableEXT::SYNCHRONIZATION_VALIDATION];
    let mut features = vk::ValidationFeaturesEXT::default().enabled_validation_features(&enables);
    // Chained so that instance creation and destruction are validated too.
    let mut messenger = messenger_info(counts);
    let mut info = vk::InstanceCreateInfo::default()
        .application_info(&app)
        .enabled_layer_names(&layers)
        .enabled_extension_names(&extensions);
    if validation {
        info = info.push_next(&mut features).push_next(&mut messenger);
    }
    // SAFETY: every pointer in info lives until the call returns.
    unsafe { entry.create_instance(&info, None) }.map_err(|result| match result {
        vk::Result::ERROR_INCOMPATIBLE_DRIVER => {
            Error::NoVulkan(format!("no Vulkan 1.3 driver is installed; {DRIVER_HINT}"))
        }
        result => Error::Vulkan {
            context: "creating the Vulkan instance",
            result,
        },
    })
}

fn device_name(instance: &ash::Instance, physical: vk::PhysicalDevice) -> String {
    // SAFETY: plain query on a valid handle.
    let props = unsafe { instance.get_physical_device_properties(physical) };
    props
        .device_name_as_c_str()
        .map(|s| s.to_string_lossy().into_owned())
        .unwrap_or_default()
}

/// Picks a device: the `selector` (index or name substring) when given, else a
/// discrete GPU, else the first Vulkan 1.3 device with a graphics queue.
fn pick_device(
    instance: &ash::Instance,
    selector: Option<&str>,
) -> Result<(vk::PhysicalDevice, u32)> {
    // SAFETY: plain query.
    let devices = unsafe { instance.enumerate_physical_devices() }.ctx("listing Vulkan devices")?;
    let usable: Vec<(vk::PhysicalDevice, u32)> = devices
        .iter()
        .filter_map(|&pd| {
            // SAFETY: plain queries on valid handles.
            let props = unsafe { instance.get_physical_device_properties(pd) };
            if props.api_version < vk::API_VERSION_1_3 {
                return None;
            }
            let families = unsafe { instance.get_physical_device_queue_family_properties(pd) };
            let family = families
                .iter()
                .position(|f| f.queue_flags.contains(vk::QueueFlags::GRAPHICS))?;
            Some((pd, family as u32))
        })
        .collect();
    if usable.is_empty() {
        return Err(Error::NoVulkan(format!(
            "no Vulkan 1.3 device with a graphics queue was found ({} device(s) listed); {DRIVER_HINT}",
            devices.len()
        )));
    }
    let names: Vec<String> = usable
        .iter()
        .map(|(pd, _)| device_name(instance, *pd))
        .collect();
    if let Some(sel) = selector.filter(|s| !s.is_empty()) {
        let found = match sel.parse::<usize>() {
            Ok(i) => usable.get(i).copied(),
            Err(_) => {
                let lower = sel.to_lowercase();
                names
                    .iter()
                    .position(|n| n.to_lowercase().contains(&lower))
                    .map(|i| usable[i])
            }
        };
        return found.ok_or_else(|| {
            let list: Vec<String> = names
                .iter()
                .enumerate()
                .map(|(i, n)| format!("{i}: {n}"))
                .collect();
            Error::Usage(format!(
                "MIRAGE_DEVICE={sel} matches no device; available: {}",
                list.join(", ")
            ))
        });
    }
    let discrete = usable.iter().position(|(pd, _)| {
        // SAFETY: plain query.
        let props = unsafe { instance.get_physical_device_properties(*pd) };
        props.device_type == vk::PhysicalDeviceType::DISCRETE_GPU
    });
    Ok(usable[discrete.unwrap_or(0)])
}

fn create_device(
    instance: &ash::Instance,
    physical: vk::PhysicalDevice,
    family: u32,
    swapchain: bool,
) -> Result<ash::Device> {
    // SAFETY: plain query.
    let supported = unsafe { instance.get_physical_device_features(physical) };
    if supported.shader_clip_distance == vk::FALSE {
        return Err(Error::NoVulkan(format!(
            "{} lacks shaderClipDistance, which mirror clip planes need",
            device_name(instance, physical)
        )));
    }
    let priorities = [1.0f32];
    let queues = [vk::DeviceQueueCreateInfo::default()
        .queue_family_index(family)
        .queue_priorities(&priorities)];
    let features = vk::PhysicalDeviceFeatures::default()
        .shader_clip_distance(true)
        .shader_sampled_image_array_dynamic_indexing(
            supported.shader_sampled_image_array_dynamic_indexing == vk::TRUE,
        );
    let mut features13 = vk::PhysicalDeviceVulkan13Features::default()
        .dynamic_rendering(true)
        .synchronization2(true);
    let extensions: Vec<*const c_char> = if swapchain {
        vec![khr::swapchain::NAME.as_ptr()]
    } else {
        Vec::new()
    };
    let info = vk::DeviceCreateInfo::default()
        .enabled_extension_names(&extensions)
        .queue_create_infos(&queues)
        .enabled_features(&features)
        .push_next(&mut features13);
    // SAFETY: every pointer in info lives until the call returns.
    unsafe { instance.create_device(physical, &info, None) }.ctx("creating the Vulkan device")
}

fn pick_depth_format(instance: &ash::Instance, physical: vk::PhysicalDevice) -> Option<vk::Format> {
    [
        vk::Format::D32_SFLOAT_S8_UINT,
        vk::Format::D24_UNORM_S8_UINT,
    ]
    .into_iter()
    .find(|&f| {
        // SAFETY: plain query.
        let props = unsafe { instance.get_physical_device_format_properties(physical, f) };
        props
            .optimal_tiling_features
            .contains(vk::FormatFeatureFlags::DEPTH_STENCIL_ATTACHMENT)
    })
}

fn pick_hdr_format(instance: &ash::Instance, physical: vk::PhysicalDevice) -> vk::Format {
    let needed = vk::FormatFeatureFlags::COLOR_ATTACHMENT
        | vk::FormatFeatureFlags::COLOR_ATTACHMENT_BLEND
        | vk::FormatFeatureFlags::SAMPLED_IMAGE;
    // SAFETY: plain query.
    let props = unsafe {
        instance.get_physical_device_format_properties(physical, vk::Format::R32G32B32A32_SFLOAT)
    };
    if props.optimal_tiling_features.contains(needed) {
        vk::Format::R32G32B32A32_SFLOAT
    } else {
        // Every Vulkan device supports this one for colour attachments with blending.
        vk::Format::R16G16B16A16_SFLOAT
    }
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
        let ctx = match Context::new(&ContextOptions::default()) {
            Ok(ctx) => ctx,
            Err(Error::NoVulkan(why)) if std::env::var_os("CI").is_none() => {
                eprintln!("SKIPPED (no Vulkan; under CI this fails): {why}");
                return;
            }
            Err(e) => panic!("{e}"),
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
