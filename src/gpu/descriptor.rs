//! Descriptor set layouts, pools and sets: how shaders find their buffers.

use std::sync::Arc;

use ash::vk;

use super::context::Context;
use super::error::{GpuResult, VkCall};
use super::owned::Owned;

/// Room in a pool for `count` descriptors of type `kind`.
pub fn pool_size(kind: vk::DescriptorType, count: u32) -> vk::DescriptorPoolSize {
    vk::DescriptorPoolSize {
        ty: kind,
        descriptor_count: count,
    }
}

/// Binding `binding` of a set layout: one descriptor of type `kind`, seen by `stages`.
pub fn layout_binding(
    binding: u32,
    kind: vk::DescriptorType,
    stages: vk::ShaderStageFlags,
) -> vk::DescriptorSetLayoutBinding<'static> {
    vk::DescriptorSetLayoutBinding::default()
        .binding(binding)
        .descriptor_type(kind)
        .descriptor_count(1)
        .stage_flags(stages)
}

pub type DescriptorSetLayout = Owned<vk::DescriptorSetLayout>;

impl DescriptorSetLayout {
    pub fn new(
        ctx: &Arc<Context>,
        name: &str,
        bindings: &[vk::DescriptorSetLayoutBinding<'_>],
        flags: vk::DescriptorSetLayoutCreateFlags,
    ) -> GpuResult<DescriptorSetLayout> {
        let info = vk::DescriptorSetLayoutCreateInfo::default()
            .flags(flags)
            .bindings(bindings);
        // SAFETY: valid create info; destroyed in Drop.
        let raw = unsafe { ctx.device().create_descriptor_set_layout(&info, None) }
            .call("vkCreateDescriptorSetLayout")?;
        Ok(Owned::created(ctx, name, raw))
    }
}

/// A pool sized for a known set of descriptors; its sets are freed with it.
pub type DescriptorPool = Owned<vk::DescriptorPool>;

impl DescriptorPool {
    pub fn new(
        ctx: &Arc<Context>,
        name: &str,
        max_sets: u32,
        sizes: &[vk::DescriptorPoolSize],
    ) -> GpuResult<DescriptorPool> {
        let info = vk::DescriptorPoolCreateInfo::default()
            .max_sets(max_sets)
            .pool_sizes(sizes);
        // SAFETY: valid create info; destroyed in Drop.
        let raw = unsafe { ctx.device().create_descriptor_pool(&info, None) }
            .call("vkCreateDescriptorPool")?;
        Ok(Owned::created(ctx, name, raw))
    }

    pub fn allocate(
        &self,
        name: &str,
        layout: &DescriptorSetLayout,
    ) -> GpuResult<vk::DescriptorSet> {
        let layouts = [layout.raw()];
        let info = vk::DescriptorSetAllocateInfo::default()
            .descriptor_pool(self.raw)
            .set_layouts(&layouts);
        // SAFETY: pool and layout are live; the pool was sized by its creator for its sets.
        let sets = unsafe { self.ctx.device().allocate_descriptor_sets(&info) }
            .call("vkAllocateDescriptorSets")?;
        self.ctx.name(sets[0], name);
        Ok(sets[0])
    }
}

/// One set of `bindings` with its layout and a pool sized for it alone (each binding's
/// descriptors, summed by type), named `{name} set layout`, `{name} descriptors` and
/// `{name} set`. The pool frees the set: drop it before the layout.
pub fn single_set(
    ctx: &Arc<Context>,
    name: &str,
    bindings: &[vk::DescriptorSetLayoutBinding<'_>],
) -> GpuResult<(vk::DescriptorSet, DescriptorPool, DescriptorSetLayout)> {
    let layout = DescriptorSetLayout::new(
        ctx,
        &format!("{name} set layout"),
        bindings,
        vk::DescriptorSetLayoutCreateFlags::empty(),
    )?;
    let mut sizes: Vec<vk::DescriptorPoolSize> = Vec::new();
    for binding in bindings {
        match sizes.iter_mut().find(|s| s.ty == binding.descriptor_type) {
            Some(size) => size.descriptor_count += binding.descriptor_count,
            None => sizes.push(pool_size(binding.descriptor_type, binding.descriptor_count)),
        }
    }
    let pool = DescriptorPool::new(ctx, &format!("{name} descriptors"), 1, &sizes)?;
    let set = pool.allocate(&format!("{name} set"), &layout)?;
    Ok((set, pool, layout))
}

/// A descriptor set with one buffer binding, the pool it was allocated from and its layout: each
/// palette strategy's set 1 (a uniform or storage buffer, usually dynamic).
pub struct BufferSet {
    set: vk::DescriptorSet,
    // The pool (which frees the set) drops before the layout the set was allocated with.
    _pool: DescriptorPool,
    layout: DescriptorSetLayout,
}

impl BufferSet {
    /// A set whose `binding`, of type `kind` and visible to `stages`, covers `range` bytes of
    /// `buffer` from its start (for a dynamic descriptor, the dynamic offset moves the range).
    pub fn new(
        ctx: &Arc<Context>,
        name: &str,
        binding: u32,
        kind: vk::DescriptorType,
        stages: vk::ShaderStageFlags,
        buffer: vk::Buffer,
        range: u64,
    ) -> GpuResult<BufferSet> {
        let (set, pool, layout) = single_set(ctx, name, &[layout_binding(binding, kind, stages)])?;
        write_buffer(ctx, set, binding, kind, buffer, 0, range);
        Ok(BufferSet {
            set,
            _pool: pool,
            layout,
        })
    }

    pub fn set(&self) -> vk::DescriptorSet {
        self.set
    }

    pub fn layout(&self) -> vk::DescriptorSetLayout {
        self.layout.raw()
    }
}

/// Points `binding` of `set` at a buffer range.
pub fn write_buffer(
    ctx: &Context,
    set: vk::DescriptorSet,
    binding: u32,
    kind: vk::DescriptorType,
    buffer: vk::Buffer,
    offset: u64,
    range: u64,
) {
    let buffer_info = [vk::DescriptorBufferInfo::default()
        .buffer(buffer)
        .offset(offset)
        .range(range)];
    let write = vk::WriteDescriptorSet::default()
        .dst_set(set)
        .dst_binding(binding)
        .descriptor_type(kind)
        .buffer_info(&buffer_info);
    // SAFETY: the set is not in use by a pending command buffer (sets are written at set-up).
    unsafe { ctx.device().update_descriptor_sets(&[write], &[]) };
}

/// Points `binding` of `set` at an image sampled through `sampler` (a combined image sampler),
/// in the layout the image will be in when it is read.
pub fn write_sampled_image(
    ctx: &Context,
    set: vk::DescriptorSet,
    binding: u32,
    view: vk::ImageView,
    sampler: vk::Sampler,
    layout: vk::ImageLayout,
) {
    let image_info = [vk::DescriptorImageInfo::default()
        .image_view(view)
        .sampler(sampler)
        .image_layout(layout)];
    let write = vk::WriteDescriptorSet::default()
        .dst_set(set)
        .dst_binding(binding)
        .descriptor_type(vk::DescriptorType::COMBINED_IMAGE_SAMPLER)
        .image_info(&image_info);
    // SAFETY: the set is not in use by a pending command buffer (sets are written at set-up).
    unsafe { ctx.device().update_descriptor_sets(&[write], &[]) };
}
