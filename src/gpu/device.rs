//! Creating the instance and the device: layers and extensions, device
//! choice, features, and the formats mirage renders in.

use std::ffi::{c_char, CStr};
use std::sync::Arc;

use ash::{ext, khr, vk};

use super::context::DRIVER_HINT;
use super::validation::{messenger_info, ValidationCounts};
use crate::error::{Error, Result, VkContext};

const VALIDATION_LAYER: &CStr = c"VK_LAYER_KHRONOS_validation";

pub(super) fn create_instance(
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
    super::fault::create()
        .and_then(|()| unsafe { entry.create_instance(&info, None) })
        .map_err(|result| match result {
            vk::Result::ERROR_INCOMPATIBLE_DRIVER => {
                Error::NoVulkan(format!("no Vulkan 1.3 driver is installed; {DRIVER_HINT}"))
            }
            result => Error::Vulkan {
                context: "creating the Vulkan instance",
                result,
            },
        })
}

pub(super) fn device_name(instance: &ash::Instance, physical: vk::PhysicalDevice) -> String {
    // SAFETY: plain query on a valid handle.
    let props = unsafe { instance.get_physical_device_properties(physical) };
    props
        .device_name_as_c_str()
        .map(|s| s.to_string_lossy().into_owned())
        .unwrap_or_default()
}

/// The device, its driver and the Vulkan version it offers, in one line,
/// e.g. `llvmpipe (LLVM 15.0.6, 256 bits); llvmpipe Mesa 22.3.6; Vulkan 1.3.230`
/// (what a capture records, since the driver decides the pixels).
pub(super) fn driver_description(instance: &ash::Instance, physical: vk::PhysicalDevice) -> String {
    let mut driver = vk::PhysicalDeviceDriverProperties::default();
    let mut props = vk::PhysicalDeviceProperties2::default().push_next(&mut driver);
    // SAFETY: plain query on a valid handle of a Vulkan 1.3 instance, with a
    // chain of one struct that lives across the call.
    unsafe { instance.get_physical_device_properties2(physical, &mut props) };
    let p = props.properties;
    let text = |s: Result<&std::ffi::CStr, _>| {
        s.map(|s| s.to_string_lossy().into_owned())
            .unwrap_or_default()
    };
    let name = text(p.device_name_as_c_str());
    let (driver_name, info) = (
        text(driver.driver_name_as_c_str()),
        text(driver.driver_info_as_c_str()),
    );
    format!(
        "{name}; {driver_name} {info}; Vulkan {}.{}.{}",
        vk::api_version_major(p.api_version),
        vk::api_version_minor(p.api_version),
        vk::api_version_patch(p.api_version)
    )
}

/// Picks a device: the `selector` (index or name substring) when given, else a
/// discrete GPU, else the first Vulkan 1.3 device with a graphics queue.
pub(super) fn pick_device(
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

/// The device and the optional features that were enabled on it.
pub(super) struct CreatedDevice {
    pub(super) device: ash::Device,
    /// `multiview` (Vulkan 1.1) is on: rendering with a non-zero view mask.
    pub(super) multiview: bool,
    /// The driver offers multiview but is known to render it wrongly.
    pub(super) multiview_misrenders: bool,
    /// `pipelineStatisticsQuery` is on (`mirage bench --passes` counts
    /// the main pass's fragments and triangles).
    pub(super) pipeline_statistics: bool,
    /// `VK_EXT_extended_dynamic_state3` is on with colour blend enable,
    /// blend equation and write mask: one pipeline can draw shaded,
    /// blended and stencil-only passes.
    pub(super) dynamic_output: bool,
}

/// Whether the device offers `VK_EXT_extended_dynamic_state3` with the
/// three colour-output states set per draw.
fn offers_dynamic_output(instance: &ash::Instance, physical: vk::PhysicalDevice) -> bool {
    // SAFETY: plain query.
    let listed = unsafe { instance.enumerate_device_extension_properties(physical) }
        .unwrap_or_default()
        .iter()
        .any(|e| e.extension_name_as_c_str() == Ok(ext::extended_dynamic_state3::NAME));
    if !listed {
        return false;
    }
    let mut eds3 = vk::PhysicalDeviceExtendedDynamicState3FeaturesEXT::default();
    let mut query = vk::PhysicalDeviceFeatures2::default().push_next(&mut eds3);
    // SAFETY: plain query into a chain that lives until it returns (the
    // extension is listed, so the structure is understood).
    unsafe { instance.get_physical_device_features2(physical, &mut query) };
    eds3.extended_dynamic_state3_color_blend_enable == vk::TRUE
        && eds3.extended_dynamic_state3_color_blend_equation == vk::TRUE
        && eds3.extended_dynamic_state3_color_write_mask == vk::TRUE
}

pub(super) fn create_device(
    instance: &ash::Instance,
    physical: vk::PhysicalDevice,
    family: u32,
    swapchain: bool,
    statistics: bool,
    dynamic_output_allowed: bool,
) -> Result<CreatedDevice> {
    // SAFETY: plain query.
    let supported = unsafe { instance.get_physical_device_features(physical) };
    let mut supported11 = vk::PhysicalDeviceVulkan11Features::default();
    let mut query = vk::PhysicalDeviceFeatures2::default().push_next(&mut supported11);
    // SAFETY: plain query into a chain that lives until it returns (the
    // device is 1.3, so the core 1.1 structure is understood).
    unsafe { instance.get_physical_device_features2(physical, &mut query) };
    let multiview = supported11.multiview == vk::TRUE;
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
    let pipeline_statistics = statistics && supported.pipeline_statistics_query == vk::TRUE;
    let features = vk::PhysicalDeviceFeatures::default()
        .shader_clip_distance(true)
        .pipeline_statistics_query(pipeline_statistics)
        .shader_sampled_image_array_dynamic_indexing(
            supported.shader_sampled_image_array_dynamic_indexing == vk::TRUE,
        );
    // Optional: cube maps in one pass where it is there, six passes where not.
    let mut features11 = vk::PhysicalDeviceVulkan11Features::default().multiview(multiview);
    let mut features13 = vk::PhysicalDeviceVulkan13Features::default()
        .dynamic_rendering(true)
        .synchronization2(true);
    let mut extensions: Vec<*const c_char> = if swapchain {
        vec![khr::swapchain::NAME.as_ptr()]
    } else {
        Vec::new()
    };
    // Optional: fewer pipelines to make where the output state is dynamic.
    let dynamic_output = dynamic_output_allowed && offers_dynamic_output(instance, physical);
    let mut eds3 = vk::PhysicalDeviceExtendedDynamicState3FeaturesEXT::default()
        .extended_dynamic_state3_color_blend_enable(true)
        .extended_dynamic_state3_color_blend_equation(true)
        .extended_dynamic_state3_color_write_mask(true);
    if dynamic_output {
        extensions.push(ext::extended_dynamic_state3::NAME.as_ptr());
    }
    let mut info = vk::DeviceCreateInfo::default()
        .enabled_extension_names(&extensions)
        .queue_create_infos(&queues)
        .enabled_features(&features)
        .push_next(&mut features11)
        .push_next(&mut features13);
    if dynamic_output {
        info = info.push_next(&mut eds3);
    }
    // SAFETY: every pointer in info lives until the call returns.
    let device = super::fault::create()
        .and_then(|()| unsafe { instance.create_device(physical, &info, None) })
        .ctx("creating the Vulkan device")?;
    Ok(CreatedDevice {
        device,
        multiview,
        multiview_misrenders: multiview && multiview_misrenders(instance, physical),
        pipeline_statistics,
        dynamic_output,
    })
}

/// Whether a pipeline-statistics query active over `interpolated` curved
/// views crashes the driver ([`super::Context::statistics_crash_interpolated`]).
pub(super) fn statistics_crash_interpolated(
    instance: &ash::Instance,
    physical: vk::PhysicalDevice,
) -> bool {
    mesa_llvmpipe_major(instance, physical).is_some_and(|major| major <= 22)
}

/// The Mesa major version of an llvmpipe (lavapipe) device; `None` for
/// any other driver.
fn mesa_llvmpipe_major(instance: &ash::Instance, physical: vk::PhysicalDevice) -> Option<u32> {
    let mut driver = vk::PhysicalDeviceDriverProperties::default();
    let mut props = vk::PhysicalDeviceProperties2::default().push_next(&mut driver);
    // SAFETY: plain query into a chain that lives until it returns (core in 1.2).
    unsafe { instance.get_physical_device_properties2(physical, &mut props) };
    // Mesa encodes its own version as VK_MAKE_VERSION(major, minor, patch).
    let major = vk::api_version_major(props.properties.driver_version);
    (driver.driver_id == vk::DriverId::MESA_LLVMPIPE).then_some(major)
}

/// Whether the driver is known to misrender multiview although it offers
/// the feature. Lavapipe of Mesa 22 (seen with 22.3.6) draws only view 0:
/// the other layers of the attachment keep their clear colour, and
/// fragment shaders read `gl_ViewIndex` as 0. Later Mesa versions are
/// trusted until shown otherwise (tests/gpu_targets.rs checks it).
pub(super) fn multiview_misrenders(instance: &ash::Instance, physical: vk::PhysicalDevice) -> bool {
    mesa_llvmpipe_major(instance, physical).is_some_and(|major| major <= 22)
}

pub(super) fn pick_depth_format(
    instance: &ash::Instance,
    physical: vk::PhysicalDevice,
) -> Option<vk::Format> {
    let preferred = match format_override("MIRAGE_DEPTH_FORMAT", &["d32s8", "d24s8"]) {
        Some("d24s8") => [
            vk::Format::D24_UNORM_S8_UINT,
            vk::Format::D32_SFLOAT_S8_UINT,
        ],
        _ => [
            vk::Format::D32_SFLOAT_S8_UINT,
            vk::Format::D24_UNORM_S8_UINT,
        ],
    };
    preferred.into_iter().find(|&f| {
        // SAFETY: plain query.
        let props = unsafe { instance.get_physical_device_format_properties(physical, f) };
        props
            .optimal_tiling_features
            .contains(vk::FormatFeatureFlags::DEPTH_STENCIL_ATTACHMENT)
    })
}

/// The value of the format override `var` when it is one of `known` (for
/// measuring what each format costs, docs/performance.md); anything else is
/// ignored with a warning.
fn format_override(var: &str, known: &[&'static str]) -> Option<&'static str> {
    // Read as an OsString: a value that is not UTF-8 is a typo to warn of,
    // not a variable that is unset.
    let value = std::env::var_os(var)?;
    let value = value.to_string_lossy();
    let found = known.iter().copied().find(|k| *k == value);
    if found.is_none() {
        log::warn!(
            "ignoring {var}={value}: expected one of {}",
            known.join(", ")
        );
    }
    found
}

pub(super) fn pick_hdr_format(
    instance: &ash::Instance,
    physical: vk::PhysicalDevice,
) -> vk::Format {
    let needed = vk::FormatFeatureFlags::COLOR_ATTACHMENT
        | vk::FormatFeatureFlags::COLOR_ATTACHMENT_BLEND
        | vk::FormatFeatureFlags::SAMPLED_IMAGE;
    if format_override("MIRAGE_HDR_FORMAT", &["rgba32f", "rgba16f"]) == Some("rgba16f") {
        return vk::Format::R16G16B16A16_SFLOAT;
    }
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
