//! What each palette is, as data: one row per upload strategy and one for dual quaternions, read
//! by the strategies (entry encoding, descriptor type, shader), by `create` (the support check)
//! and by the command line (the name). A new strategy is a new row here and a file that reads it.

use ash::vk;

use super::encoding::Encoding;
use crate::gpu::context::Context;
use crate::gpu::shaders;

/// The eight ways of uploading a palette of skinning matrices that `bench` compares. Every one
/// renders the same pixels; they differ in where the bytes live and how a draw finds its palette
/// (docs/profiling.md).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, Default, PartialOrd, Ord)]
pub enum UploadStrategy {
    #[default]
    UboDynamic,
    SsboDynamic,
    SsboIndexed,
    PushDescriptor,
    StagingCopy,
    UpdateBuffer,
    UboMat3x4,
    Instanced,
}

/// What a palette holds, which decides the blend the vertex shader computes: linear blend
/// skinning's matrices, uploaded by any strategy, or dual quaternion skinning's unit dual
/// quaternions, which have one way up (a dynamic uniform buffer, as `ubo-dynamic` does with
/// matrices; docs/math.md §9).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum Palette {
    Matrices(UploadStrategy),
    DualQuats,
}

impl Default for Palette {
    fn default() -> Self {
        Palette::Matrices(UploadStrategy::default())
    }
}

/// What the device must offer for a palette to be uploaded its way.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Requirement {
    /// Core Vulkan 1.3, which every device marionette runs on has.
    Core,
    /// `VK_KHR_push_descriptor`.
    PushDescriptor,
}

impl Requirement {
    /// Why `ctx`'s device falls short, if it does.
    pub fn unmet(self, ctx: &Context) -> Option<String> {
        match self {
            Requirement::Core => None,
            Requirement::PushDescriptor if ctx.push_descriptor().is_none() => Some(format!(
                "{} does not offer VK_KHR_push_descriptor",
                ctx.info().name
            )),
            Requirement::PushDescriptor => None,
        }
    }
}

/// The fixed facts of one palette's way to the shader.
#[derive(Clone, Copy, Debug)]
pub struct PaletteProperties {
    /// The command-line name (`render --upload`, `bench --strategies`, the report's rows).
    pub name: &'static str,
    /// Where the bytes live and how a draw finds its palette.
    pub description: &'static str,
    /// The byte layout of one entry (and so its size).
    pub encoding: Encoding,
    /// The descriptor type the shader reads the palette through.
    pub descriptor: vk::DescriptorType,
    /// The SPIR-V of the skinning vertex shader that reads the palette in this form.
    pub shader: &'static [u8],
    /// The same shader reading 8 influences a vertex (a second weights/joints set at vertex
    /// locations 5 and 7, docs/gltf.md "Import"), drawn only for meshes that have a vertex with
    /// more than 4; `None` where the palette keeps 4, the largest, renormalised.
    pub shader8: Option<&'static [u8]>,
    pub requires: Requirement,
}

/// `staging-copy` and `update-buffer`: the palette read as `ubo-dynamic` reads it (skin.vert,
/// a dynamic uniform buffer), from device-local memory that a transfer command fills; no
/// 8-influence shader.
const fn device_local_ubo(name: &'static str, description: &'static str) -> PaletteProperties {
    PaletteProperties {
        name,
        description,
        encoding: Encoding::Mat4,
        descriptor: vk::DescriptorType::UNIFORM_BUFFER_DYNAMIC,
        shader: shaders::SKIN_VERT,
        shader8: None,
        requires: Requirement::Core,
    }
}

/// Indexed by `UploadStrategy as usize`, in the order of `UploadStrategy::ALL`.
const STRATEGIES: [PaletteProperties; 8] = [
    PaletteProperties {
        name: "ubo-dynamic",
        description: "each instance's palette in its own slice of a persistently mapped ring, read as a uniform buffer (mat4 bones[MAX_BONES], shaders/skin.vert) and selected by a dynamic offset; no copy, the host writes where the shader reads",
        encoding: Encoding::Mat4,
        descriptor: vk::DescriptorType::UNIFORM_BUFFER_DYNAMIC,
        shader: shaders::SKIN_VERT,
        shader8: Some(shaders::SKIN8_VERT),
        requires: Requirement::Core,
    },
    PaletteProperties {
        name: "ssbo-dynamic",
        description: "ubo-dynamic with a storage buffer (readonly buffer Bones { mat4 bones[]; }, std430, shaders/skin_ssbo.vert): no 64 KiB range limit, and on many GPUs a different (often slower) read path",
        encoding: Encoding::Mat4,
        descriptor: vk::DescriptorType::STORAGE_BUFFER_DYNAMIC,
        shader: shaders::SKIN_SSBO_VERT,
        shader8: Some(shaders::SKIN_SSBO8_VERT),
        requires: Requirement::Core,
    },
    PaletteProperties {
        name: "ssbo-indexed",
        description: "every instance's palette back to back in one storage range per frame slot, bound once per frame; each draw pushes the index of its first bone (shaders/skin_ssbo_indexed.vert)",
        encoding: Encoding::Mat4,
        descriptor: vk::DescriptorType::STORAGE_BUFFER_DYNAMIC,
        shader: shaders::SKIN_SSBO_INDEXED_VERT,
        shader8: None,
        requires: Requirement::Core,
    },
    PaletteProperties {
        name: "push-descriptor",
        description: "the ring of ubo-dynamic without a descriptor set: vkCmdPushDescriptorSetKHR writes each draw's buffer range into the command buffer",
        encoding: Encoding::Mat4,
        descriptor: vk::DescriptorType::UNIFORM_BUFFER,
        shader: shaders::SKIN_VERT,
        shader8: None,
        requires: Requirement::PushDescriptor,
    },
    device_local_ubo(
        "staging-copy",
        "a host-visible staging ring copied by vkCmdCopyBuffer into a device-local uniform buffer before the pass, selected by a dynamic offset",
    ),
    device_local_ubo(
        "update-buffer",
        "the palettes travel inside the command buffer: vkCmdUpdateBuffer calls of at most 65536 bytes into a device-local uniform buffer, selected by a dynamic offset",
    ),
    PaletteProperties {
        name: "ubo-mat3x4",
        description: "ubo-dynamic with 48-byte entries, the top three rows of each affine matrix (mat3x4 bones[MAX_BONES], shaders/skin_mat3x4.vert): 25% fewer bytes, paid for with a transposition on the host and a rebuild of the mat4 in the shader",
        encoding: Encoding::AffineRows,
        descriptor: vk::DescriptorType::UNIFORM_BUFFER_DYNAMIC,
        shader: shaders::SKIN_MAT3X4_VERT,
        shader8: None,
        requires: Requirement::Core,
    },
    PaletteProperties {
        name: "instanced",
        description: "every instance's palette back to back in one storage range per frame slot, as for ssbo-indexed, drawn by one vkCmdDrawIndexed with instanceCount = N; the vertex shader reads bone k of instance gl_InstanceIndex at gl_InstanceIndex * bones + k (shaders/skin_instanced.vert)",
        encoding: Encoding::Mat4,
        descriptor: vk::DescriptorType::STORAGE_BUFFER_DYNAMIC,
        shader: shaders::SKIN_INSTANCED_VERT,
        shader8: None,
        requires: Requirement::Core,
    },
];

/// Dual quaternion skinning's palette (`--skinning dqs`): not an upload strategy of its own but
/// a different palette, uploaded the `ubo-dynamic` way.
const DUAL_QUATS: PaletteProperties = PaletteProperties {
    name: "ubo-dualquat",
    description: "each bone's unit dual quaternion, 2 vec4 = 32 bytes against 64 for a mat4, in a persistently mapped ring read as a uniform buffer (vec4 dq[2 * MAX_BONES], shaders/skin_dqs.vert) and selected by a dynamic offset, as ubo-dynamic does with matrices",
    encoding: Encoding::DualQuat,
    descriptor: vk::DescriptorType::UNIFORM_BUFFER_DYNAMIC,
    shader: shaders::SKIN_DQS_VERT,
    shader8: None,
    requires: Requirement::Core,
};

impl UploadStrategy {
    pub const ALL: [UploadStrategy; 8] = [
        UploadStrategy::UboDynamic,
        UploadStrategy::SsboDynamic,
        UploadStrategy::SsboIndexed,
        UploadStrategy::PushDescriptor,
        UploadStrategy::StagingCopy,
        UploadStrategy::UpdateBuffer,
        UploadStrategy::UboMat3x4,
        UploadStrategy::Instanced,
    ];

    pub fn properties(self) -> &'static PaletteProperties {
        &STRATEGIES[self as usize]
    }

    /// The command-line name.
    pub fn name(self) -> &'static str {
        self.properties().name
    }

    pub fn from_name(name: &str) -> Option<UploadStrategy> {
        UploadStrategy::ALL.into_iter().find(|s| s.name() == name)
    }

    /// Bytes of one palette entry as this strategy uploads it.
    pub fn entry_bytes(self) -> u64 {
        self.properties().encoding.entry_bytes() as u64
    }

    /// Why this device cannot run the strategy, if it cannot.
    pub fn unsupported_reason(self, ctx: &Context) -> Option<String> {
        self.properties().requires.unmet(ctx)
    }
}

impl Palette {
    pub fn properties(self) -> &'static PaletteProperties {
        match self {
            Palette::Matrices(strategy) => strategy.properties(),
            Palette::DualQuats => &DUAL_QUATS,
        }
    }

    pub fn name(self) -> &'static str {
        self.properties().name
    }
}

impl std::fmt::Display for UploadStrategy {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(self.name())
    }
}

#[cfg(test)]
mod tests {
    use super::{STRATEGIES, UploadStrategy};

    #[test]
    fn the_table_rows_follow_the_enum() {
        // `properties` indexes the table by discriminant: row k must describe ALL[k].
        let names = [
            "ubo-dynamic",
            "ssbo-dynamic",
            "ssbo-indexed",
            "push-descriptor",
            "staging-copy",
            "update-buffer",
            "ubo-mat3x4",
            "instanced",
        ];
        assert_eq!(STRATEGIES.len(), UploadStrategy::ALL.len());
        for (k, strategy) in UploadStrategy::ALL.into_iter().enumerate() {
            assert_eq!(strategy as usize, k);
            assert_eq!(strategy.name(), names[k]);
            assert_eq!(UploadStrategy::from_name(names[k]), Some(strategy));
        }
    }
}
