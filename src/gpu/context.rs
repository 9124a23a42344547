//! The Vulkan context: instance, debug messenger, the chosen physical device, the logical device
//! with its one queue, and the memory allocator. Everything else in the gpu layer holds an
//! `Arc<Context>`, so the context is destroyed last, after every object made from it.

use std::ffi::{CStr, CString, c_char, c_void};
use std::mem::ManuallyDrop;
use std::sync::{Arc, Mutex, MutexGuard};

use ash::vk;
use gpu_allocator::MemoryLocation;
use gpu_allocator::vulkan::{
    Allocation, AllocationCreateDesc, AllocationScheme, Allocator, AllocatorCreateDesc,
};

use super::error::{GpuError, GpuResult, VkCall};
use super::submit::Semaphores;
use super::surface::{self, SurfaceParts, WindowHandles};
use super::validation::{self, Validation, ValidationCounter};

const VALIDATION_LAYER: &CStr = c"VK_LAYER_KHRONOS_validation";

/// What the caller asks of the context.
#[derive(Clone, Debug, Default)]
pub struct ContextOptions {
    pub validation: Validation,
    /// Pick the first device whose name contains this (case-insensitive), instead of the ranking.
    pub device: Option<String>,
}

/// Facts about the chosen device that the rest of the program reads.
#[derive(Clone, Debug)]
pub struct DeviceInfo {
    pub name: String,
    pub device_type: vk::PhysicalDeviceType,
    pub api_version: u32,
    pub driver_version: u32,
    pub driver_name: String,
    pub driver_info: String,
    pub limits: vk::PhysicalDeviceLimits,
    pub memory: vk::PhysicalDeviceMemoryProperties,
    /// Valid timestamp bits of the queue family in use (0: no timestamps).
    pub timestamp_valid_bits: u32,
    pub push_descriptor: bool,
    /// `vertexPipelineStoresAndAtomics`: the vertex shader may write storage buffers.
    pub vertex_stores: bool,
    /// `largePoints`: points wider than one pixel (enabled when offered; the skeleton overlay's
    /// joints, clamped to `limits.point_size_range`).
    pub large_points: bool,
}

impl DeviceInfo {
    /// "1.3.230" from a packed Vulkan version.
    pub fn api_version_string(&self) -> String {
        version_string(self.api_version)
    }

    pub fn memory_types(&self) -> &[vk::MemoryType] {
        let count = (self.memory.memory_type_count as usize).min(vk::MAX_MEMORY_TYPES);
        &self.memory.memory_types[..count]
    }

    pub fn memory_heaps(&self) -> &[vk::MemoryHeap] {
        let count = (self.memory.memory_heap_count as usize).min(vk::MAX_MEMORY_HEAPS);
        &self.memory.memory_heaps[..count]
    }
}

pub fn version_string(v: u32) -> String {
    format!(
        "{}.{}.{}",
        vk::api_version_major(v),
        vk::api_version_minor(v),
        vk::api_version_patch(v)
    )
}

pub struct Context {
    // Field order is not destruction order: `Drop` below destroys explicitly, in reverse.
    _entry: ash::Entry,
    instance: ash::Instance,
    debug_instance: Option<ash::ext::debug_utils::Instance>,
    messenger: vk::DebugUtilsMessengerEXT,
    debug_device: Option<ash::ext::debug_utils::Device>,
    push_descriptor: Option<ash::khr::push_descriptor::Device>,
    /// The window's surface (destroyed after the device, before the instance) and the
    /// swapchain functions, with `ContextOptions::window` only.
    surface: Option<SurfaceParts>,
    swapchain: Option<ash::khr::swapchain::Device>,
    physical_device: vk::PhysicalDevice,
    info: DeviceInfo,
    device: ash::Device,
    queue: Mutex<vk::Queue>,
    queue_family: u32,
    allocator: ManuallyDrop<Mutex<Allocator>>,
    validation: Validation,
    counter: Arc<ValidationCounter>,
    // Keeps the counter the messenger's user-data pointer refers to alive until the messenger dies.
    _counter_for_messenger: Arc<ValidationCounter>,
}

impl Context {
    /// Creates the instance, picks a device and creates it with Vulkan 1.3 dynamic rendering and
    /// synchronization2.
    pub fn new(options: &ContextOptions) -> GpuResult<Arc<Context>> {
        Context::create(options, None)
    }

    /// A context that can present to `window` (`marionette view`): it also creates the
    /// window's surface, picks a queue family that can present to it and enables
    /// `VK_KHR_swapchain` (docs/viewer.md, "The queue").
    pub fn for_window(options: &ContextOptions, window: &WindowHandles) -> GpuResult<Arc<Context>> {
        Context::create(options, Some(window))
    }

    fn create(options: &ContextOptions, window: Option<&WindowHandles>) -> GpuResult<Arc<Context>> {
        let entry = load_entry()?;
        let has_debug_utils = check_instance_support(&entry, options.validation)?;
        let counter = Arc::new(ValidationCounter::default());
        // From here on, a failure must destroy what was created: `PartialInstance` does it.
        let mut partial = create_instance(
            &entry,
            options.validation,
            has_debug_utils,
            &counter,
            window,
        )?;
        let instance = partial.instance.as_ref().expect("just set").clone();
        if let Some(window) = window {
            partial.surface = Some(surface::create_surface(&entry, &instance, window)?);
        }
        let chosen = choose_device(
            &instance,
            options.device.as_deref(),
            partial.surface.as_ref(),
        )?;
        let (device, queue) = create_device(&instance, &chosen, partial.surface.is_some())?;
        let allocator = create_allocator(&instance, &device, chosen.physical_device)?;

        let debug_device =
            has_debug_utils.then(|| ash::ext::debug_utils::Device::new(&instance, &device));
        let push_descriptor = chosen
            .info
            .push_descriptor
            .then(|| ash::khr::push_descriptor::Device::new(&instance, &device));
        let swapchain = partial
            .surface
            .is_some()
            .then(|| ash::khr::swapchain::Device::new(&instance, &device));
        let (instance, debug_instance, messenger, surface) = partial.release();
        let context = Context {
            _entry: entry,
            instance,
            debug_instance,
            messenger,
            debug_device,
            push_descriptor,
            surface,
            swapchain,
            physical_device: chosen.physical_device,
            info: chosen.info,
            device,
            queue: Mutex::new(queue),
            queue_family: chosen.queue_family,
            allocator: ManuallyDrop::new(Mutex::new(allocator)),
            validation: options.validation,
            _counter_for_messenger: counter.clone(),
            counter,
        };
        context.name(context.device.handle(), "marionette device");
        context.name(queue, "graphics queue");
        Ok(Arc::new(context))
    }

    pub fn device(&self) -> &ash::Device {
        &self.device
    }

    pub fn instance(&self) -> &ash::Instance {
        &self.instance
    }

    pub fn physical_device(&self) -> vk::PhysicalDevice {
        self.physical_device
    }

    pub fn info(&self) -> &DeviceInfo {
        &self.info
    }

    pub fn limits(&self) -> &vk::PhysicalDeviceLimits {
        &self.info.limits
    }

    pub fn queue_family(&self) -> u32 {
        self.queue_family
    }

    pub fn validation(&self) -> Validation {
        self.validation
    }

    /// The message counter; it outlives the context when the caller keeps the `Arc`.
    pub fn validation_counter(&self) -> Arc<ValidationCounter> {
        self.counter.clone()
    }

    pub fn push_descriptor(&self) -> Option<&ash::khr::push_descriptor::Device> {
        self.push_descriptor.as_ref()
    }

    /// The window's surface, with `ContextOptions::window`.
    pub fn surface(&self) -> Option<&SurfaceParts> {
        self.surface.as_ref()
    }

    /// The swapchain functions, with `ContextOptions::window`.
    pub fn swapchain_loader(&self) -> Option<&ash::khr::swapchain::Device> {
        self.swapchain.as_ref()
    }

    /// The queue, locked, for presentation (which must not overlap a submission on it).
    pub(crate) fn queue(&self) -> MutexGuard<'_, vk::Queue> {
        self.queue.lock().unwrap_or_else(|p| p.into_inner())
    }

    pub(crate) fn allocator(&self) -> MutexGuard<'_, Allocator> {
        // A poisoned lock only means another thread panicked mid-allocation; the allocator's
        // own state is still consistent, so carry on rather than cascade the panic.
        self.allocator
            .lock()
            .unwrap_or_else(|poisoned| poisoned.into_inner())
    }

    /// Memory in `location` for a fresh buffer (`linear`) or optimal-tiling image, named `name`
    /// in the allocator's reports; on failure the error names the object as `what` gives it.
    pub(crate) fn allocate(
        &self,
        name: &str,
        requirements: vk::MemoryRequirements,
        location: MemoryLocation,
        linear: bool,
        what: impl FnOnce() -> String,
    ) -> GpuResult<Allocation> {
        self.allocator()
            .allocate(&AllocationCreateDesc {
                name,
                requirements,
                location,
                linear,
                allocation_scheme: AllocationScheme::GpuAllocatorManaged,
            })
            .map_err(|source| GpuError::Allocation {
                what: what(),
                source,
            })
    }

    /// Gives a Vulkan object a debug name, so validation messages and RenderDoc captures read like
    /// the code. A no-op without `VK_EXT_debug_utils`.
    pub fn name<H: vk::Handle>(&self, handle: H, name: &str) {
        let Some(debug) = &self.debug_device else {
            return;
        };
        let Ok(name) = CString::new(name.replace('\0', " ")) else {
            return;
        };
        let info = vk::DebugUtilsObjectNameInfoEXT::default()
            .object_handle(handle)
            .object_name(&name);
        // SAFETY: the handle belongs to this device; naming has no other precondition. A failure
        // to name is not worth failing the program for.
        let _ = unsafe { debug.set_debug_utils_object_name(&info) };
    }

    /// Opens a labelled region in a command buffer (a pass, as RenderDoc shows it).
    pub fn begin_label(&self, cmd: vk::CommandBuffer, label: &str) {
        let Some(debug) = &self.debug_device else {
            return;
        };
        let Ok(label) = CString::new(label.replace('\0', " ")) else {
            return;
        };
        let info = vk::DebugUtilsLabelEXT::default().label_name(&label);
        // SAFETY: cmd is in the recording state (callers label only while recording).
        unsafe { debug.cmd_begin_debug_utils_label(cmd, &info) };
    }

    pub fn end_label(&self, cmd: vk::CommandBuffer) {
        let Some(debug) = &self.debug_device else {
            return;
        };
        // SAFETY: pairs with begin_label on the same recording command buffer.
        unsafe { debug.cmd_end_debug_utils_label(cmd) };
    }

    /// Submits one command buffer with no semaphores; `fence` signals when it completes.
    pub fn submit(&self, cmd: vk::CommandBuffer, fence: vk::Fence) -> GpuResult<()> {
        self.submit_with(cmd, &Semaphores::default(), fence)
    }

    /// Submits one command buffer that waits on and signals `semaphores`; `fence` signals when
    /// it completes.
    pub fn submit_with(
        &self,
        cmd: vk::CommandBuffer,
        semaphores: &Semaphores<'_>,
        fence: vk::Fence,
    ) -> GpuResult<()> {
        let cmd_infos = [vk::CommandBufferSubmitInfo::default().command_buffer(cmd)];
        let waits: Vec<vk::SemaphoreSubmitInfo<'_>> = semaphores
            .wait
            .iter()
            .map(|&(semaphore, stages)| {
                vk::SemaphoreSubmitInfo::default()
                    .semaphore(semaphore)
                    .stage_mask(stages)
            })
            .collect();
        let signals: Vec<vk::SemaphoreSubmitInfo<'_>> = semaphores
            .signal
            .iter()
            .map(|&semaphore| {
                vk::SemaphoreSubmitInfo::default()
                    .semaphore(semaphore)
                    .stage_mask(vk::PipelineStageFlags2::ALL_COMMANDS)
            })
            .collect();
        let submit = vk::SubmitInfo2::default()
            .wait_semaphore_infos(&waits)
            .command_buffer_infos(&cmd_infos)
            .signal_semaphore_infos(&signals);
        let queue = self.queue.lock().unwrap_or_else(|p| p.into_inner());
        // SAFETY: the queue is externally synchronised by the mutex; cmd is executable, the
        // fence unsignalled (the callers reset it before reuse), each wait semaphore has a
        // pending signal and each signal semaphore no pending one (the callers' frame rotation
        // guarantees both).
        unsafe { self.device.queue_submit2(*queue, &[submit], fence) }.call("vkQueueSubmit2")
    }

    /// Waits until the queue is idle (before destroying objects it may still use).
    pub fn wait_idle(&self) -> GpuResult<()> {
        // SAFETY: waiting has no precondition beyond a live device.
        unsafe { self.device.device_wait_idle() }.call("vkDeviceWaitIdle")
    }
}

impl Drop for Context {
    fn drop(&mut self) {
        // SAFETY: every object made from this device holds an Arc<Context>, so when this runs they
        // are all destroyed. Destruction is in reverse order of creation: allocator (frees its
        // memory blocks), device, surface (its swapchains, which hold an Arc<Context>, are gone),
        // messenger, instance.
        unsafe {
            let _ = self.device.device_wait_idle();
            ManuallyDrop::drop(&mut self.allocator);
            self.device.destroy_device(None);
            if let Some(surface) = &self.surface {
                surface.loader.destroy_surface(surface.raw, None);
            }
            if let Some(debug) = &self.debug_instance {
                debug.destroy_debug_utils_messenger(self.messenger, None);
            }
            self.instance.destroy_instance(None);
        }
    }
}

/// Loads the Vulkan loader, `libvulkan.so.1`.
fn load_entry() -> GpuResult<ash::Entry> {
    // SAFETY: loading libvulkan.so.1 runs its initialisers; the loader is a well-behaved
    // library, and a failure is returned as an error.
    unsafe { ash::Entry::load() }.map_err(|e| GpuError::NoLoader(e.to_string()))
}

/// Whether the loader offers `VK_EXT_debug_utils`; refuses validation when the layer or that
/// extension is missing.
fn check_instance_support(entry: &ash::Entry, validation: Validation) -> GpuResult<bool> {
    // SAFETY: `entry` holds a loaded loader; these enumerations have no other preconditions.
    let layers = unsafe { entry.enumerate_instance_layer_properties() }
        .call("vkEnumerateInstanceLayerProperties")?;
    let has_layer = layers
        .iter()
        .any(|l| l.layer_name_as_c_str().ok() == Some(VALIDATION_LAYER));
    if validation.enabled() && !has_layer {
        return Err(GpuError::NoValidationLayer);
    }
    // SAFETY: as above.
    let extensions = unsafe { entry.enumerate_instance_extension_properties(None) }
        .call("vkEnumerateInstanceExtensionProperties")?;
    let has_debug_utils = extensions
        .iter()
        .any(|e| e.extension_name_as_c_str().ok() == Some(ash::ext::debug_utils::NAME));
    if validation.enabled() && !has_debug_utils {
        return Err(GpuError::Unsupported(
            "validation needs VK_EXT_debug_utils, which this loader does not offer".into(),
        ));
    }
    Ok(has_debug_utils)
}

/// The instance, with the validation layer (and synchronization validation) when asked for,
/// and the messenger that counts into `counter` whenever the loader has debug utils.
fn create_instance(
    entry: &ash::Entry,
    validation: Validation,
    has_debug_utils: bool,
    counter: &Arc<ValidationCounter>,
    window: Option<&WindowHandles>,
) -> GpuResult<PartialInstance> {
    let app_name = c"marionette";
    let app_info = vk::ApplicationInfo::default()
        .application_name(app_name)
        .application_version(vk::make_api_version(0, 0, 1, 0))
        .engine_name(app_name)
        .api_version(vk::API_VERSION_1_3);

    let mut layer_names: Vec<*const c_char> = Vec::new();
    if validation.enabled() {
        layer_names.push(VALIDATION_LAYER.as_ptr());
    }
    let mut extension_names: Vec<*const c_char> = Vec::new();
    if has_debug_utils {
        extension_names.push(ash::ext::debug_utils::NAME.as_ptr());
    }
    if validation == Validation::Synchronization {
        extension_names.push(ash::ext::validation_features::NAME.as_ptr());
    }
    if let Some(window) = window {
        extension_names.extend_from_slice(surface::required_extensions(window)?);
    }

    let counter_ptr = Arc::as_ptr(counter) as *mut c_void;
    // The same messenger description goes into the instance's pNext chain, so messages
    // from vkCreateInstance and vkDestroyInstance are counted too.
    let mut messenger_info = vk::DebugUtilsMessengerCreateInfoEXT::default()
        .message_severity(validation::subscribed_severities())
        .message_type(validation::subscribed_types())
        .pfn_user_callback(Some(validation::messenger_callback))
        .user_data(counter_ptr);
    let sync_features = [vk::ValidationFeatureEnableEXT::SYNCHRONIZATION_VALIDATION];
    let mut validation_features =
        vk::ValidationFeaturesEXT::default().enabled_validation_features(&sync_features);

    let mut instance_info = vk::InstanceCreateInfo::default()
        .application_info(&app_info)
        .enabled_layer_names(&layer_names)
        .enabled_extension_names(&extension_names);
    if has_debug_utils {
        instance_info = instance_info.push_next(&mut messenger_info);
    }
    if validation == Validation::Synchronization {
        instance_info = instance_info.push_next(&mut validation_features);
    }

    // SAFETY: every pointer in instance_info refers to locals that outlive this call.
    let instance = match unsafe { entry.create_instance(&instance_info, None) } {
        Ok(instance) => instance,
        Err(vk::Result::ERROR_INCOMPATIBLE_DRIVER) => return Err(GpuError::NoDriver),
        Err(vk::Result::ERROR_LAYER_NOT_PRESENT) => return Err(GpuError::NoValidationLayer),
        Err(result) => {
            return Err(GpuError::Vulkan {
                call: "vkCreateInstance",
                result,
            });
        }
    };

    let mut partial = PartialInstance {
        instance: Some(instance),
        debug_instance: None,
        messenger: vk::DebugUtilsMessengerEXT::null(),
        surface: None,
    };
    if has_debug_utils {
        let instance = partial.instance.as_ref().expect("just set");
        let debug_instance = ash::ext::debug_utils::Instance::new(entry, instance);
        // SAFETY: the instance is live; messenger_info's user data (the counter) outlives the
        // messenger: the context keeps it until the messenger is destroyed.
        partial.messenger =
            unsafe { debug_instance.create_debug_utils_messenger(&messenger_info, None) }
                .call("vkCreateDebugUtilsMessengerEXT")?;
        partial.debug_instance = Some(debug_instance);
    }
    Ok(partial)
}

/// The logical device with one graphics queue, dynamic rendering, synchronization2, the
/// optional features the chosen device offers, and `VK_KHR_swapchain` when it will `present`.
fn create_device(
    instance: &ash::Instance,
    chosen: &ChosenDevice,
    present: bool,
) -> GpuResult<(ash::Device, vk::Queue)> {
    let queue_priorities = [1.0f32];
    let queue_infos = [vk::DeviceQueueCreateInfo::default()
        .queue_family_index(chosen.queue_family)
        .queue_priorities(&queue_priorities)];
    let mut device_extensions: Vec<*const c_char> = Vec::new();
    if chosen.info.push_descriptor {
        device_extensions.push(ash::khr::push_descriptor::NAME.as_ptr());
    }
    if present {
        device_extensions.push(ash::khr::swapchain::NAME.as_ptr());
    }
    // maintenance4 (which Vulkan 1.3 requires every device to offer) lets a vertex shader write
    // outputs that a fragment shader does not read (the skinning shaders' world position, which
    // only the shadow-receiving fragment shaders read: docs/architecture.md, "Shadows"), and
    // glslang writes a compute shader's workgroup size as LocalSizeId for SPIR-V 1.6, which
    // needs it too (shaders/skin.comp).
    let mut features13 = vk::PhysicalDeviceVulkan13Features::default()
        .dynamic_rendering(true)
        .synchronization2(true)
        .maintenance4(true);
    // Vertex-stage storage writes let the skinning shader capture its own output
    // (`skin --gpu`); every desktop driver and lavapipe offer them.
    let core_features = vk::PhysicalDeviceFeatures::default()
        .vertex_pipeline_stores_and_atomics(chosen.info.vertex_stores)
        .large_points(chosen.info.large_points);
    let device_info = vk::DeviceCreateInfo::default()
        .queue_create_infos(&queue_infos)
        .enabled_extension_names(&device_extensions)
        .enabled_features(&core_features)
        .push_next(&mut features13);
    // SAFETY: the physical device belongs to `instance`; the create info points at locals.
    let device = unsafe { instance.create_device(chosen.physical_device, &device_info, None) }
        .call("vkCreateDevice")?;
    // SAFETY: family and index 0 were requested in queue_infos above.
    let queue = unsafe { device.get_device_queue(chosen.queue_family, 0) };
    Ok((device, queue))
}

/// The memory allocator; on failure the device is destroyed, as nothing else owns it yet.
fn create_allocator(
    instance: &ash::Instance,
    device: &ash::Device,
    physical_device: vk::PhysicalDevice,
) -> GpuResult<Allocator> {
    Allocator::new(&AllocatorCreateDesc {
        instance: instance.clone(),
        device: device.clone(),
        physical_device,
        debug_settings: Default::default(),
        buffer_device_address: false,
        allocation_sizes: Default::default(),
    })
    .map_err(|source| {
        // SAFETY: nothing was created from the device yet.
        unsafe { device.destroy_device(None) };
        GpuError::Allocation {
            what: "the allocator".into(),
            source,
        }
    })
}

/// Destroys a half-built instance when context creation fails part-way.
struct PartialInstance {
    instance: Option<ash::Instance>,
    debug_instance: Option<ash::ext::debug_utils::Instance>,
    messenger: vk::DebugUtilsMessengerEXT,
    surface: Option<SurfaceParts>,
}

impl PartialInstance {
    fn release(
        mut self,
    ) -> (
        ash::Instance,
        Option<ash::ext::debug_utils::Instance>,
        vk::DebugUtilsMessengerEXT,
        Option<SurfaceParts>,
    ) {
        let instance = self.instance.take().expect("release is called once");
        (
            instance,
            self.debug_instance.take(),
            self.messenger,
            self.surface.take(),
        )
    }
}

impl Drop for PartialInstance {
    fn drop(&mut self) {
        if let Some(instance) = self.instance.take() {
            // SAFETY: nothing else was created from the instance besides the messenger and the
            // surface.
            unsafe {
                if let Some(surface) = self.surface.take() {
                    surface.loader.destroy_surface(surface.raw, None);
                }
                if let Some(debug) = &self.debug_instance {
                    debug.destroy_debug_utils_messenger(self.messenger, None);
                }
                instance.destroy_instance(None);
            }
        }
    }
}

struct ChosenDevice {
    physical_device: vk::PhysicalDevice,
    queue_family: u32,
    info: DeviceInfo,
}

/// Ranking: discrete, then integrated, then virtual, then CPU (lavapipe), then anything else.
fn type_rank(t: vk::PhysicalDeviceType) -> u32 {
    match t {
        vk::PhysicalDeviceType::DISCRETE_GPU => 0,
        vk::PhysicalDeviceType::INTEGRATED_GPU => 1,
        vk::PhysicalDeviceType::VIRTUAL_GPU => 2,
        vk::PhysicalDeviceType::CPU => 3,
        _ => 4,
    }
}

fn choose_device(
    instance: &ash::Instance,
    filter: Option<&str>,
    surface: Option<&SurfaceParts>,
) -> GpuResult<ChosenDevice> {
    // SAFETY: the instance is live.
    let devices =
        unsafe { instance.enumerate_physical_devices() }.call("vkEnumeratePhysicalDevices")?;
    if devices.is_empty() {
        return Err(GpuError::NoDevice(
            "the Vulkan loader found no physical device".into(),
        ));
    }
    let mut candidates = Vec::new();
    let mut rejected = Vec::new();
    for physical_device in devices {
        let present = |family: u32| {
            surface.is_some_and(|surface| surface::can_present(surface, physical_device, family))
        };
        let can_present: Option<&dyn Fn(u32) -> bool> = surface.map(|_| &present as _);
        match describe_device(instance, physical_device, can_present) {
            Ok(chosen) => candidates.push(chosen),
            Err(reason) => rejected.push(reason),
        }
    }
    if let Some(filter) = filter {
        let needle = filter.to_lowercase();
        candidates.retain(|c| c.info.name.to_lowercase().contains(&needle));
        if candidates.is_empty() {
            return Err(GpuError::NoDevice(format!(
                "no usable device's name contains {filter:?}{}",
                rejected_suffix(&rejected)
            )));
        }
    }
    candidates.sort_by_key(|c| type_rank(c.info.device_type));
    candidates.into_iter().next().ok_or_else(|| {
        GpuError::NoDevice(format!("no device qualifies{}", rejected_suffix(&rejected)))
    })
}

fn rejected_suffix(rejected: &[String]) -> String {
    if rejected.is_empty() {
        String::new()
    } else {
        format!(" ({})", rejected.join("; "))
    }
}

/// The first queue family with graphics, and with presentation to the window's surface when
/// `can_present` asks (docs/viewer.md, "The queue"): one queue then draws, copies and presents,
/// so no ownership transfer between families is ever needed.
fn graphics_family<'a>(
    families: &'a [vk::QueueFamilyProperties],
    can_present: Option<&dyn Fn(u32) -> bool>,
) -> Option<(usize, &'a vk::QueueFamilyProperties)> {
    families.iter().enumerate().find(|(index, family)| {
        family.queue_flags.contains(vk::QueueFlags::GRAPHICS)
            && can_present.is_none_or(|present| present(*index as u32))
    })
}

/// Whether the device qualifies, and what the rest of the program needs to know of it.
/// `can_present(family)`, when given, must hold for the chosen queue family.
fn describe_device(
    instance: &ash::Instance,
    pd: vk::PhysicalDevice,
    can_present: Option<&dyn Fn(u32) -> bool>,
) -> Result<ChosenDevice, String> {
    let mut driver = vk::PhysicalDeviceDriverProperties::default();
    let mut props2 = vk::PhysicalDeviceProperties2::default().push_next(&mut driver);
    // SAFETY: pd comes from this instance; props2 chains a struct that lives across the call.
    unsafe { instance.get_physical_device_properties2(pd, &mut props2) };
    let props = props2.properties;
    let name = props
        .device_name_as_c_str()
        .map(|n| n.to_string_lossy().into_owned())
        .unwrap_or_else(|_| "(unnamed device)".into());
    if props.api_version < vk::API_VERSION_1_3 {
        return Err(format!(
            "{name} offers Vulkan {} only",
            version_string(props.api_version)
        ));
    }
    let mut features13 = vk::PhysicalDeviceVulkan13Features::default();
    let mut features2 = vk::PhysicalDeviceFeatures2::default().push_next(&mut features13);
    // SAFETY: as above.
    unsafe { instance.get_physical_device_features2(pd, &mut features2) };
    let vertex_stores = features2.features.vertex_pipeline_stores_and_atomics == vk::TRUE;
    let large_points = features2.features.large_points == vk::TRUE;
    if features13.dynamic_rendering == vk::FALSE
        || features13.synchronization2 == vk::FALSE
        || features13.maintenance4 == vk::FALSE
    {
        return Err(format!(
            "{name} lacks dynamic rendering, synchronization2 or maintenance4"
        ));
    }
    // SAFETY: as above.
    let families = unsafe { instance.get_physical_device_queue_family_properties(pd) };
    let Some((family, family_props)) = graphics_family(&families, can_present) else {
        return Err(if can_present.is_some() {
            format!("{name} has no graphics queue that can present to the window")
        } else {
            format!("{name} has no graphics queue")
        });
    };
    // SAFETY: as above.
    let extensions =
        unsafe { instance.enumerate_device_extension_properties(pd) }.unwrap_or_default();
    let push_descriptor = extensions
        .iter()
        .any(|e| e.extension_name_as_c_str().ok() == Some(ash::khr::push_descriptor::NAME));
    // SAFETY: as above.
    let memory = unsafe { instance.get_physical_device_memory_properties(pd) };
    let c_str = |bytes: &[c_char]| {
        // SAFETY: the driver fills these fixed arrays with NUL-terminated strings.
        unsafe { CStr::from_ptr(bytes.as_ptr()) }
            .to_string_lossy()
            .into_owned()
    };
    Ok(ChosenDevice {
        physical_device: pd,
        queue_family: family as u32,
        info: DeviceInfo {
            name,
            device_type: props.device_type,
            api_version: props.api_version,
            driver_version: props.driver_version,
            driver_name: c_str(&driver.driver_name),
            driver_info: c_str(&driver.driver_info),
            limits: props.limits,
            memory,
            timestamp_valid_bits: family_props.timestamp_valid_bits,
            push_descriptor,
            vertex_stores,
            large_points,
        },
    })
}
