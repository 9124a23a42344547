//! The `VK_EXT_debug_utils` messenger: every message the loader or the validation layer sends
//! is logged to stderr and counted, so a test can assert that a run produced none.

use std::ffi::{CStr, c_void};
use std::sync::Mutex;
use std::sync::atomic::{AtomicU64, Ordering};

use ash::vk;

/// How much validation to ask the layer for.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default)]
pub enum Validation {
    /// No layer: the fast path for users.
    #[default]
    Off,
    /// `VK_LAYER_KHRONOS_validation` with its default checks.
    On,
    /// The default checks plus synchronization validation (hazards between commands).
    Synchronization,
}

impl Validation {
    pub fn enabled(self) -> bool {
        self != Validation::Off
    }
}

/// Counts of warning- and error-severity messages, plus the first few texts for reports.
///
/// Shared between the messenger callback and the context's users through an `Arc`, so a test
/// can still read it after the device (whose destruction reports leaks) is gone.
#[derive(Debug, Default)]
pub struct ValidationCounter {
    errors: AtomicU64,
    warnings: AtomicU64,
    first_messages: Mutex<Vec<String>>,
}

/// How many message texts are kept for reports; the count is always exact.
const KEPT_MESSAGES: usize = 16;

impl ValidationCounter {
    /// Warning and error messages seen so far (info and verbose ones are not counted).
    pub fn count(&self) -> u64 {
        self.errors.load(Ordering::SeqCst) + self.warnings.load(Ordering::SeqCst)
    }

    pub fn errors(&self) -> u64 {
        self.errors.load(Ordering::SeqCst)
    }

    /// The first messages, for a failure report.
    pub fn messages(&self) -> Vec<String> {
        self.first_messages
            .lock()
            .map(|m| m.clone())
            .unwrap_or_default()
    }

    fn record(&self, severity: vk::DebugUtilsMessageSeverityFlagsEXT, text: String) {
        if severity.contains(vk::DebugUtilsMessageSeverityFlagsEXT::ERROR) {
            self.errors.fetch_add(1, Ordering::SeqCst);
        } else {
            self.warnings.fetch_add(1, Ordering::SeqCst);
        }
        if let Ok(mut kept) = self.first_messages.lock()
            && kept.len() < KEPT_MESSAGES
        {
            kept.push(text);
        }
    }
}

/// The severities the messenger subscribes to. Info and verbose messages are the loader's chatter,
/// not findings, so only warnings and errors are delivered (and all of those are counted).
pub(crate) fn subscribed_severities() -> vk::DebugUtilsMessageSeverityFlagsEXT {
    vk::DebugUtilsMessageSeverityFlagsEXT::WARNING | vk::DebugUtilsMessageSeverityFlagsEXT::ERROR
}

pub(crate) fn subscribed_types() -> vk::DebugUtilsMessageTypeFlagsEXT {
    vk::DebugUtilsMessageTypeFlagsEXT::GENERAL
        | vk::DebugUtilsMessageTypeFlagsEXT::VALIDATION
        | vk::DebugUtilsMessageTypeFlagsEXT::PERFORMANCE
}

/// The messenger callback. `user_data` is a `*const ValidationCounter` that outlives the
/// messenger (the context holds an `Arc` to it until after the messenger is destroyed).
pub(crate) unsafe extern "system" fn messenger_callback(
    severity: vk::DebugUtilsMessageSeverityFlagsEXT,
    types: vk::DebugUtilsMessageTypeFlagsEXT,
    data: *const vk::DebugUtilsMessengerCallbackDataEXT<'_>,
    user_data: *mut c_void,
) -> vk::Bool32 {
    // SAFETY: the layer passes a valid callback-data pointer (or null, checked) for the duration
    // of the call; its message is a NUL-terminated string when non-null.
    let text = unsafe {
        match data.as_ref() {
            Some(d) if !d.p_message.is_null() => {
                CStr::from_ptr(d.p_message).to_string_lossy().into_owned()
            }
            _ => String::from("(no message text)"),
        }
    };
    let level = if severity.contains(vk::DebugUtilsMessageSeverityFlagsEXT::ERROR) {
        "error"
    } else {
        "warning"
    };
    eprintln!("[vulkan {level} {types:?}] {text}");
    // SAFETY: user_data is the pointer the context registered: a live ValidationCounter (see above).
    if let Some(counter) = unsafe { (user_data as *const ValidationCounter).as_ref() } {
        counter.record(severity, text);
    }
    vk::FALSE
}
