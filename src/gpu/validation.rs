//! The debug-utils messenger: logs every validation message and counts warnings
//! and errors, so tests can fail on any of them (including the leak reports the
//! layer prints at `vkDestroyDevice`).

use std::ffi::{c_void, CStr};
use std::sync::atomic::{AtomicU32, Ordering};
use std::sync::Arc;

use ash::vk;

/// Running totals of validation messages, shared with whoever wants to check them.
/// It outlives the device, so messages emitted while the device is destroyed count.
#[derive(Debug, Default)]
pub struct ValidationCounts {
    warnings: AtomicU32,
    errors: AtomicU32,
}

impl ValidationCounts {
    /// Validation warnings seen so far.
    pub fn warnings(&self) -> u32 {
        self.warnings.load(Ordering::SeqCst)
    }

    /// Validation errors seen so far (mirage's own leak checks count here too).
    pub fn errors(&self) -> u32 {
        self.errors.load(Ordering::SeqCst)
    }

    /// Warnings plus errors.
    pub fn total(&self) -> u32 {
        self.warnings() + self.errors()
    }

    pub(crate) fn record_error(&self) {
        self.errors.fetch_add(1, Ordering::SeqCst);
    }
}

/// Environment switch that turns validation on, as `--validate` does.
pub const VALIDATION_ENV: &str = "MIRAGE_VALIDATION";

/// True when `MIRAGE_VALIDATION` asks for validation (`1`, `true`, `yes`, `on`).
pub fn validation_requested_by_env() -> bool {
    let Some(v) = std::env::var_os(VALIDATION_ENV) else {
        return false;
    };
    let v = v.to_string_lossy().to_ascii_lowercase();
    match v.as_str() {
        "1" | "true" | "yes" | "on" => true,
        "" | "0" | "false" | "no" | "off" => false,
        _ => {
            // A typo should not silently leave the layer off (said once).
            static SAID: std::sync::Once = std::sync::Once::new();
            SAID.call_once(|| log::warn!(
                "{VALIDATION_ENV}={v:?} is neither on (1, true, yes, on) nor off (0, false, no, off); validation stays off"
            ));
            false
        }
    }
}

/// Messenger create info that routes into `counts`. The pointer stays valid
/// because the owning `Context` keeps the `Arc` alive until after the messenger
/// and instance are destroyed.
pub(crate) fn messenger_info(
    counts: &Arc<ValidationCounts>,
) -> vk::DebugUtilsMessengerCreateInfoEXT<'static> {
    vk::DebugUtilsMessengerCreateInfoEXT::default()
        .message_severity(
            vk::DebugUtilsMessageSeverityFlagsEXT::WARNING
                | vk::DebugUtilsMessageSeverityFlagsEXT::ERROR,
        )
        .message_type(
            vk::DebugUtilsMessageTypeFlagsEXT::GENERAL
                | vk::DebugUtilsMessageTypeFlagsEXT::VALIDATION
                | vk::DebugUtilsMessageTypeFlagsEXT::PERFORMANCE,
        )
        .pfn_user_callback(Some(callback))
        .user_data(Arc::as_ptr(counts) as *mut c_void)
}

unsafe extern "system" fn callback(
    severity: vk::DebugUtilsMessageSeverityFlagsEXT,
    kind: vk::DebugUtilsMessageTypeFlagsEXT,
    data: *const vk::DebugUtilsMessengerCallbackDataEXT<'_>,
    user: *mut c_void,
) -> vk::Bool32 {
    // SAFETY: the layer passes valid callback data for the duration of the call;
    // `user` is the `ValidationCounts` the context keeps alive (see messenger_info).
    let message = unsafe {
        data.as_ref()
            .and_then(|d| (!d.p_message.is_null()).then(|| CStr::from_ptr(d.p_message)))
            .map(|m| m.to_string_lossy().into_owned())
            .unwrap_or_default()
    };
    // SAFETY: see above.
    let counts = unsafe { (user as *const ValidationCounts).as_ref() };
    let is_error = severity.contains(vk::DebugUtilsMessageSeverityFlagsEXT::ERROR);
    if let Some(counts) = counts {
        let counter = if is_error {
            &counts.errors
        } else {
            &counts.warnings
        };
        counter.fetch_add(1, Ordering::SeqCst);
    }
    if is_error {
        log::error!("validation {kind:?}: {message}");
    } else {
        log::warn!("validation {kind:?}: {message}");
    }
    vk::FALSE
}
