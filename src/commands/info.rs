//! `marionette info`: the device, its driver, the limits this project depends on, memory types.

use anyhow::Context as _;
use ash::vk;

use marionette::gpu::{Context, context::version_string};

use super::{GpuArgs, finish_validation};

#[derive(clap::Args)]
pub struct Args {
    #[command(flatten)]
    gpu: GpuArgs,
}

pub fn run(args: Args, _globals: &super::Globals) -> anyhow::Result<()> {
    let ctx = Context::new(&args.gpu.options()).context("cannot set up Vulkan")?;
    let counter = ctx.validation_counter();
    let info = ctx.info();
    let limits = ctx.limits();
    println!("device:    {} ({:?})", info.name, info.device_type);
    println!("driver:    {} - {}", info.driver_name, info.driver_info);
    println!("api:       Vulkan {}", info.api_version_string());
    println!(
        "driver version: {} (raw 0x{:x})",
        version_string(info.driver_version),
        info.driver_version
    );
    println!();
    println!("limits marionette depends on:");
    println!(
        "  maxUniformBufferRange           {:>12} bytes ({} mat4)",
        limits.max_uniform_buffer_range,
        limits.max_uniform_buffer_range / 64
    );
    println!(
        "  minUniformBufferOffsetAlignment {:>12} bytes",
        limits.min_uniform_buffer_offset_alignment
    );
    println!(
        "  maxPushConstantsSize            {:>12} bytes",
        limits.max_push_constants_size
    );
    println!(
        "  maxStorageBufferRange           {:>12} bytes",
        limits.max_storage_buffer_range
    );
    println!(
        "  minStorageBufferOffsetAlignment {:>12} bytes",
        limits.min_storage_buffer_offset_alignment
    );
    println!(
        "  nonCoherentAtomSize             {:>12} bytes",
        limits.non_coherent_atom_size
    );
    println!(
        "  timestampPeriod                 {:>12} ns per tick",
        limits.timestamp_period
    );
    println!(
        "  timestamps                      {:>12} (timestampComputeAndGraphics {}, {} valid bits on the queue)",
        if limits.timestamp_compute_and_graphics == vk::TRUE && info.timestamp_valid_bits > 0 {
            "yes"
        } else {
            "no"
        },
        limits.timestamp_compute_and_graphics == vk::TRUE,
        info.timestamp_valid_bits
    );
    println!(
        "  VK_KHR_push_descriptor          {:>12}",
        if info.push_descriptor { "yes" } else { "no" }
    );
    println!();
    println!("memory heaps:");
    for (i, heap) in info.memory_heaps().iter().enumerate() {
        println!("  heap {i}: {:>8} MiB {:?}", heap.size >> 20, heap.flags);
    }
    println!("memory types:");
    for (i, ty) in info.memory_types().iter().enumerate() {
        println!("  type {i}: heap {} {:?}", ty.heap_index, ty.property_flags);
    }
    drop(ctx);
    finish_validation(&counter, &args.gpu)
}
