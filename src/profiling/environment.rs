//! The environment block of a report: what the figures were measured on.

use super::plan::{MeshKind, Plan};
use crate::gpu::Context;
use crate::gpu::context::version_string;

#[derive(Clone, Debug, Default)]
pub struct Environment {
    pub device: String,
    pub device_type: String,
    pub driver: String,
    pub api_version: String,
    /// Every memory type of the device, as property flags.
    pub memory_types: Vec<String>,
    /// The memory type the host writes each frame (the palette ring of ubo-dynamic).
    pub upload_memory: String,
    pub min_uniform_offset_alignment: u64,
    pub min_storage_offset_alignment: u64,
    pub non_coherent_atom_size: u64,
    pub max_uniform_buffer_range: u32,
    pub timestamp_period_ns: f32,
    pub timestamp_valid_bits: u32,
    pub push_descriptor: bool,
    /// `LP_NUM_THREADS` (lavapipe's rasterizer threads), when set.
    pub lp_num_threads: Option<String>,
    pub cpu_threads: usize,
    pub cpu_model: String,
    /// Frame size of the character cells (sveta's and the glTF mesh's), and of the tiny mesh's.
    pub frame_width: u32,
    pub frame_height: u32,
    pub tiny_frame: (u32, u32),
    /// The glTF mesh's file, palette, mesh and clip, when the plan draws it.
    pub gltf_mesh: Option<String>,
    /// `/proc/loadavg`'s 1, 5 and 15-minute averages at the start and at the end of the run.
    pub load_before: String,
    pub load_after: String,
}

impl Environment {
    pub fn new(ctx: &Context, plan: &Plan) -> Environment {
        let (width, height) = plan.frame_size(MeshKind::Character);
        let info = ctx.info();
        let limits = ctx.limits();
        Environment {
            device: info.name.clone(),
            device_type: format!("{:?}", info.device_type),
            driver: format!("{} ({})", info.driver_name, info.driver_info),
            api_version: version_string(info.api_version),
            memory_types: info
                .memory_types()
                .iter()
                .map(|t| format!("{:?} (heap {})", t.property_flags, t.heap_index))
                .collect(),
            upload_memory: String::new(),
            min_uniform_offset_alignment: limits.min_uniform_buffer_offset_alignment,
            min_storage_offset_alignment: limits.min_storage_buffer_offset_alignment,
            non_coherent_atom_size: limits.non_coherent_atom_size,
            max_uniform_buffer_range: limits.max_uniform_buffer_range,
            timestamp_period_ns: limits.timestamp_period,
            timestamp_valid_bits: info.timestamp_valid_bits,
            push_descriptor: info.push_descriptor,
            lp_num_threads: std::env::var("LP_NUM_THREADS").ok(),
            cpu_threads: std::thread::available_parallelism()
                .map(|n| n.get())
                .unwrap_or(1),
            cpu_model: cpu_model(),
            frame_width: width,
            frame_height: height,
            tiny_frame: plan.frame_size(MeshKind::Tiny),
            gltf_mesh: None,
            load_before: load_average(),
            load_after: String::new(),
        }
    }
}

/// The three load averages of `/proc/loadavg` ("unknown" where there is none).
pub fn load_average() -> String {
    std::fs::read_to_string("/proc/loadavg")
        .ok()
        .map(|s| s.split_whitespace().take(3).collect::<Vec<_>>().join(" "))
        .unwrap_or_else(|| "unknown".into())
}

/// The host CPU's model name, as `/proc/cpuinfo` gives it ("unknown" where it cannot be read).
pub fn cpu_model() -> String {
    std::fs::read_to_string("/proc/cpuinfo")
        .ok()
        .and_then(|s| {
            s.lines()
                .find(|l| l.starts_with("model name"))
                .and_then(|l| l.split_once(':'))
                .map(|(_, v)| v.trim().to_owned())
        })
        .unwrap_or_else(|| "unknown".into())
}
