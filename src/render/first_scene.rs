//! The first scene: a lit torus from a project-authored OBJ, drawn through a real vertex and
//! fragment shader with a uniform buffer. It proves the whole path (OBJ, upload, pipeline,
//! dynamic rendering, readback) before any skeleton is involved.

use std::path::Path;
use std::sync::Arc;

use ash::vk;
use bytemuck::{Pod, Zeroable};
use glam::{Mat4, Vec3};
use gpu_allocator::MemoryLocation;

use crate::formats::obj::ObjMesh;
use crate::gpu::Context;
use crate::gpu::buffer::Buffer;
use crate::gpu::command::CommandPool;
use crate::gpu::descriptor::{self, DescriptorPool, DescriptorSetLayout};
use crate::gpu::image::RenderTarget;
use crate::gpu::pass;
use crate::gpu::pipeline::{
    GraphicsPipelineDesc, Pipeline, PipelineLayout, VertexStage, vertex_attribute, vertex_binding,
};
use crate::gpu::readback::Readback;
use crate::gpu::shaders::{self, ShaderModule};
use crate::gpu::upload::{StaticUse, as_bytes, upload_static};

use super::camera::Camera;
use super::error::RenderResult;
use super::scene::{BACKGROUND, SceneUniforms};

/// The torus, authored for this scene (see the header of the file).
pub const TORUS_OBJ: &str = include_str!("assets/torus.obj");

/// Position and normal, as `mesh.vert` reads them.
#[repr(C)]
#[derive(Clone, Copy, Debug, Pod, Zeroable)]
pub struct StaticVertex {
    pub position: [f32; 3],
    pub normal: [f32; 3],
}

/// Renders the first scene at `width` x `height` and reads it back.
pub fn render_first_scene(
    ctx: &Arc<Context>,
    width: u32,
    height: u32,
) -> RenderResult<image::RgbaImage> {
    let mesh = ObjMesh::parse(TORUS_OBJ, Path::new("src/render/assets/torus.obj"))?;
    let vertices: Vec<StaticVertex> = mesh
        .vertices
        .iter()
        .map(|v| StaticVertex {
            position: mesh.positions[v.position_index as usize]
                .as_vec3()
                .to_array(),
            normal: v.normal.as_vec3().to_array(),
        })
        .collect();

    let pool = CommandPool::new(ctx, "first scene commands")?;
    let upload = |name: &str, bytes: &[u8], used| upload_static(ctx, &pool, name, bytes, used);
    let vertex_buffer = upload("torus vertices", as_bytes(&vertices), StaticUse::VERTICES)?;
    let index_buffer = upload("torus indices", as_bytes(&mesh.indices), StaticUse::INDICES)?;

    // The torus tilted towards the camera so that its hole and both sides of the tube show.
    let model = Mat4::from_rotation_x(1.1) * Mat4::from_rotation_z(0.35);
    let camera = Camera::three_quarter(
        Vec3::splat(-1.05),
        Vec3::splat(1.05),
        width as f32 / height as f32,
    );
    let uniforms = SceneUniforms::lit(camera.view_proj(width as f32 / height as f32), model);
    let mut uniform_buffer = Buffer::new(
        ctx,
        "first scene uniforms",
        std::mem::size_of::<SceneUniforms>() as u64,
        vk::BufferUsageFlags::UNIFORM_BUFFER,
        MemoryLocation::CpuToGpu,
    )?;
    uniform_buffer.write(0, bytemuck::bytes_of(&uniforms))?;

    let set_layout = DescriptorSetLayout::new(
        ctx,
        "scene set layout",
        &[descriptor::layout_binding(
            0,
            vk::DescriptorType::UNIFORM_BUFFER,
            vk::ShaderStageFlags::VERTEX | vk::ShaderStageFlags::FRAGMENT,
        )],
        vk::DescriptorSetLayoutCreateFlags::empty(),
    )?;
    let descriptor_pool = DescriptorPool::new(
        ctx,
        "first scene descriptors",
        1,
        &[descriptor::pool_size(vk::DescriptorType::UNIFORM_BUFFER, 1)],
    )?;
    let set = descriptor_pool.allocate("scene set", &set_layout)?;
    descriptor::write_buffer(
        ctx,
        set,
        0,
        vk::DescriptorType::UNIFORM_BUFFER,
        uniform_buffer.raw(),
        0,
        uniform_buffer.size(),
    );

    let layout = PipelineLayout::new(ctx, "first scene layout", &[set_layout.raw()], &[])?;
    let vert = ShaderModule::new(ctx, "mesh.vert", shaders::MESH_VERT)?;
    let frag = ShaderModule::new(ctx, "shade.frag", shaders::SHADE_FRAG)?;
    let target = RenderTarget::offscreen(ctx, "first scene target", width, height)?;
    let pipeline = Pipeline::graphics(
        ctx,
        &GraphicsPipelineDesc {
            name: "first scene pipeline",
            layout: &layout,
            vertex: VertexStage {
                shader: &vert,
                specialization: None,
                bindings: &[vertex_binding(0, std::mem::size_of::<StaticVertex>())],
                attributes: &[
                    vertex_attribute(0, 0, vk::Format::R32G32B32_SFLOAT, 0),
                    vertex_attribute(1, 0, vk::Format::R32G32B32_SFLOAT, 12),
                ],
            },
            fragment: &frag,
            topology: vk::PrimitiveTopology::TRIANGLE_LIST,
            cull_mode: vk::CullModeFlags::BACK,
            depth_test: true,
            depth_write: true,
            color_format: target.formats().color,
            depth_format: target.formats().depth,
            rasterizer_discard: false,
        },
    )?;
    let mut readback = Readback::new(ctx, "first scene readback", target.extent())?;

    // run_once waits for the fence, so every bound object outlives the submission.
    pool.run_once_with("first scene frame", |rec| {
        rec.begin_label("first scene pass");
        pass::begin_pass(rec, &target, BACKGROUND);
        rec.bind_graphics_pipeline(&pipeline);
        rec.bind_descriptor_sets(&layout, 0, &[set], &[]);
        rec.bind_vertex_buffers(0, &[(&vertex_buffer, 0)]);
        rec.bind_index_buffer(&index_buffer, 0, vk::IndexType::UINT32);
        rec.draw_indexed(mesh.indices.len() as u32, 1);
        pass::end_pass(rec);
        rec.end_label();
        rec.begin_label("readback");
        readback.record_copy(rec, &target);
        rec.end_label();
        Ok(())
    })?;
    Ok(readback.to_image()?)
}
