//! The Rust mirrors of the shaders' uniform blocks agree with the compiled SPIR-V: member
//! offsets are read from the `Offset` decorations glslang wrote, an independent source.

use std::collections::HashMap;

use marionette::gpu::shaders;
use marionette::render::scene::SceneUniforms;

/// Member offsets of every struct type that has a debug name, keyed by struct name, in member order.
fn block_offsets(spirv: &[u8]) -> HashMap<String, Vec<(String, u32)>> {
    let words: Vec<u32> = spirv
        .chunks_exact(4)
        .map(|b| u32::from_le_bytes([b[0], b[1], b[2], b[3]]))
        .collect();
    assert_eq!(words[0], 0x0723_0203, "SPIR-V magic");
    let string = |w: &[u32]| -> String {
        let bytes: Vec<u8> = w.iter().flat_map(|x| x.to_le_bytes()).collect();
        let end = bytes.iter().position(|&b| b == 0).unwrap_or(bytes.len());
        String::from_utf8_lossy(&bytes[..end]).into_owned()
    };
    let (mut names, mut member_names, mut offsets) =
        (HashMap::new(), HashMap::new(), HashMap::new());
    let mut i = 5;
    while i < words.len() {
        let (count, opcode) = ((words[i] >> 16) as usize, words[i] & 0xffff);
        let op = &words[i + 1..i + count];
        match opcode {
            5 => {
                names.insert(op[0], string(&op[1..]));
            }
            6 => {
                member_names.insert((op[0], op[1]), string(&op[2..]));
            }
            72 if op[2] == 35 => {
                offsets.insert((op[0], op[1]), op[3]);
            }
            _ => {}
        }
        i += count;
    }
    let mut blocks: HashMap<String, Vec<(String, u32)>> = HashMap::new();
    let mut keys: Vec<_> = offsets.keys().copied().collect();
    keys.sort();
    for (id, member) in keys {
        if let Some(name) = names.get(&id) {
            let member_name = member_names.get(&(id, member)).cloned().unwrap_or_default();
            blocks
                .entry(name.clone())
                .or_default()
                .push((member_name, offsets[&(id, member)]));
        }
    }
    blocks
}

#[test]
fn scene_uniforms_match_the_scene_block_of_the_shaders() {
    let rust = [
        ("view_proj", std::mem::offset_of!(SceneUniforms, view_proj)),
        ("model", std::mem::offset_of!(SceneUniforms, model)),
        ("light_dir", std::mem::offset_of!(SceneUniforms, light_dir)),
        (
            "base_color",
            std::mem::offset_of!(SceneUniforms, base_color),
        ),
        ("sky_color", std::mem::offset_of!(SceneUniforms, sky_color)),
        (
            "ground_color",
            std::mem::offset_of!(SceneUniforms, ground_color),
        ),
    ];
    for (shader, spirv) in [
        ("mesh.vert", shaders::MESH_VERT),
        ("shade.frag", shaders::SHADE_FRAG),
    ] {
        let blocks = block_offsets(spirv);
        let scene = blocks
            .get("Scene")
            .unwrap_or_else(|| panic!("{shader} declares the Scene block: {blocks:?}"));
        let spirv_members: Vec<(String, usize)> = scene
            .iter()
            .map(|(n, o)| (n.clone(), *o as usize))
            .collect();
        let rust_members: Vec<(String, usize)> =
            rust.iter().map(|(n, o)| (n.to_string(), *o)).collect();
        assert_eq!(spirv_members, rust_members, "{shader}: Scene block layout");
    }
    assert_eq!(
        std::mem::size_of::<SceneUniforms>(),
        192,
        "2 mat4 + 4 vec4, std140"
    );
}

/// The SPIR-V words after the header.
fn words(spirv: &[u8]) -> Vec<u32> {
    spirv
        .chunks_exact(4)
        .map(|b| u32::from_le_bytes([b[0], b[1], b[2], b[3]]))
        .collect()
}

/// Where a shader's `Bones` block lives and how it is laid out, read from the decorations
/// glslang wrote.
#[derive(Debug, PartialEq)]
struct BonesLayout {
    set: u32,
    binding: u32,
    /// ArrayStride of the `bones` array: bytes per palette entry.
    array_stride: u32,
    /// MatrixStride of the `bones` member: bytes per matrix column.
    matrix_stride: u32,
}

fn bones_layout(spirv: &[u8]) -> BonesLayout {
    const OP_NAME: u32 = 5;
    const OP_TYPE_STRUCT: u32 = 30;
    const OP_TYPE_POINTER: u32 = 32;
    const OP_VARIABLE: u32 = 59;
    const OP_DECORATE: u32 = 71;
    const OP_MEMBER_DECORATE: u32 = 72;
    const ARRAY_STRIDE: u32 = 6;
    const MATRIX_STRIDE: u32 = 7;
    const BINDING: u32 = 33;
    const DESCRIPTOR_SET: u32 = 34;
    let words = words(spirv);
    let mut names = HashMap::new();
    let mut structs: HashMap<u32, Vec<u32>> = HashMap::new();
    let mut pointers: HashMap<u32, u32> = HashMap::new();
    let mut variables: Vec<(u32, u32)> = Vec::new();
    let mut decorations: HashMap<(u32, u32), u32> = HashMap::new();
    let mut member_decorations: HashMap<(u32, u32, u32), u32> = HashMap::new();
    let mut i = 5;
    while i < words.len() {
        let (count, opcode) = ((words[i] >> 16) as usize, words[i] & 0xffff);
        let op = &words[i + 1..i + count];
        match opcode {
            OP_NAME => {
                let bytes: Vec<u8> = op[1..].iter().flat_map(|x| x.to_le_bytes()).collect();
                let end = bytes.iter().position(|&b| b == 0).unwrap_or(bytes.len());
                names.insert(op[0], String::from_utf8_lossy(&bytes[..end]).into_owned());
            }
            OP_TYPE_STRUCT => {
                structs.insert(op[0], op[1..].to_vec());
            }
            OP_TYPE_POINTER => {
                pointers.insert(op[0], op[2]);
            }
            OP_VARIABLE => variables.push((op[1], op[0])),
            OP_DECORATE if op.len() >= 3 => {
                decorations.insert((op[0], op[1]), op[2]);
            }
            OP_MEMBER_DECORATE if op.len() >= 4 => {
                member_decorations.insert((op[0], op[1], op[2]), op[3]);
            }
            _ => {}
        }
        i += count;
    }
    let (&block, members) = structs
        .iter()
        .find(|(id, _)| names.get(id).map(String::as_str) == Some("Bones"))
        .expect("a Bones block");
    let (variable, _) = variables
        .iter()
        .find(|(_, ty)| pointers.get(ty) == Some(&block))
        .expect("a variable of the Bones block");
    BonesLayout {
        set: decorations[&(*variable, DESCRIPTOR_SET)],
        binding: decorations[&(*variable, BINDING)],
        array_stride: decorations[&(members[0], ARRAY_STRIDE)],
        matrix_stride: member_decorations[&(block, 0, MATRIX_STRIDE)],
    }
}

#[test]
fn every_palette_block_sits_where_the_strategies_bind_it_with_their_entry_size() {
    use marionette::render::layout::{BONE_STRIDE, BONE_STRIDE_MAT3X4, BONES_BINDING, PALETTE_SET};
    // Entry sizes from the layouts' definitions: a column-major mat4 is 4 columns of 16 bytes;
    // a std140 mat3x4 is 3 columns of vec4, 16 bytes each.
    assert_eq!(BONE_STRIDE, 64);
    assert_eq!(BONE_STRIDE_MAT3X4, 48);
    for (shader, spirv, entry) in [
        ("skin.vert", shaders::SKIN_VERT, BONE_STRIDE),
        ("skin8.vert", shaders::SKIN8_VERT, BONE_STRIDE),
        ("skin_ssbo.vert", shaders::SKIN_SSBO_VERT, BONE_STRIDE),
        ("skin_ssbo8.vert", shaders::SKIN_SSBO8_VERT, BONE_STRIDE),
        (
            "skin_ssbo_indexed.vert",
            shaders::SKIN_SSBO_INDEXED_VERT,
            BONE_STRIDE,
        ),
        (
            "skin_mat3x4.vert",
            shaders::SKIN_MAT3X4_VERT,
            BONE_STRIDE_MAT3X4,
        ),
        (
            "skin_instanced.vert",
            shaders::SKIN_INSTANCED_VERT,
            BONE_STRIDE,
        ),
        // The compute pre-skinning reads its palette where the vertex shaders do (set 1).
        ("skin.comp", shaders::SKIN_COMP, BONE_STRIDE),
        ("skin8.comp", shaders::SKIN8_COMP, BONE_STRIDE),
    ] {
        assert_eq!(
            bones_layout(spirv),
            BonesLayout {
                set: PALETTE_SET,
                binding: BONES_BINDING,
                array_stride: entry as u32,
                matrix_stride: 16,
            },
            "{shader}"
        );
    }
    // The upload side writes the same sizes.
    use marionette::gpu::palette::{Encoding, UploadStrategy};
    assert_eq!(Encoding::Mat4.entry_bytes(), BONE_STRIDE);
    assert_eq!(Encoding::AffineRows.entry_bytes(), BONE_STRIDE_MAT3X4);
    assert_eq!(
        UploadStrategy::UboMat3x4.entry_bytes(),
        BONE_STRIDE_MAT3X4 as u64
    );
}

#[test]
fn the_instance_push_constant_sits_after_the_ground() {
    use marionette::render::layout::{INSTANCE_PUSH_OFFSET, PUSH_CONSTANT_BYTES};
    use marionette::render::skinned::GroundPush;
    let blocks = block_offsets(shaders::SKIN_SSBO_INDEXED_VERT);
    assert_eq!(
        blocks.get("Instance"),
        Some(&vec![("bone_base".to_string(), INSTANCE_PUSH_OFFSET)]),
        "{blocks:?}"
    );
    let blocks = block_offsets(shaders::SKIN_INSTANCED_VERT);
    assert_eq!(
        blocks.get("Instances"),
        Some(&vec![(
            "bones_per_instance".to_string(),
            INSTANCE_PUSH_OFFSET
        )]),
        "{blocks:?}"
    );
    assert_eq!(
        std::mem::size_of::<GroundPush>() as u32,
        INSTANCE_PUSH_OFFSET
    );
    const { assert!(INSTANCE_PUSH_OFFSET + 4 <= PUSH_CONSTANT_BYTES) };
    // Vulkan guarantees 128 bytes of push constants on every device.
    const { assert!(PUSH_CONSTANT_BYTES <= 128) };
}

/// The value of `#define NAME VALUE` in `shaders/FILE`.
fn define(file: &str, name: &str) -> u32 {
    let path = format!("{}/shaders/{file}", env!("CARGO_MANIFEST_DIR"));
    let text = std::fs::read_to_string(&path).unwrap_or_else(|e| panic!("{path}: {e}"));
    text.lines()
        .find_map(|l| {
            let mut words = l.split_whitespace();
            (words.next() == Some("#define") && words.next() == Some(name))
                .then(|| words.next().and_then(|v| v.parse().ok()))
                .flatten()
        })
        .unwrap_or_else(|| panic!("#define {name} in {file}"))
}

#[test]
fn the_layout_defines_match_their_rust_mirrors() {
    use marionette::render::layout as rust;
    let define = |name: &str| -> u64 { u64::from(define("layout.glsl", name)) };
    assert_eq!(define("SCENE_BINDING"), u64::from(rust::SCENE_BINDING));
    assert_eq!(define("CAPTURE_BINDING"), u64::from(rust::CAPTURE_BINDING));
    assert_eq!(
        define("BASE_COLOR_TEXTURE_BINDING"),
        u64::from(rust::BASE_COLOR_TEXTURE_BINDING)
    );
    assert_eq!(define("PALETTE_SET"), u64::from(rust::PALETTE_SET));
    assert_eq!(define("BONES_BINDING"), u64::from(rust::BONES_BINDING));
    assert_eq!(
        define("INSTANCE_PUSH_OFFSET"),
        u64::from(rust::INSTANCE_PUSH_OFFSET)
    );
    assert_eq!(
        define("PUSH_CONSTANT_BYTES"),
        u64::from(rust::PUSH_CONSTANT_BYTES)
    );
    assert_eq!(define("MAX_BONES"), rust::MAX_BONES as u64);
}

#[test]
fn cpu_skinned_vertices_match_the_pass_through_shaders_inputs() {
    use marionette::skin::batch::SkinnedVertex;
    // cpu_skinned.vert: location 0 vec4 position, location 1 vec3 normal, tightly packed.
    assert_eq!(std::mem::offset_of!(SkinnedVertex, position), 0);
    assert_eq!(std::mem::offset_of!(SkinnedVertex, normal), 16);
    assert_eq!(std::mem::size_of::<SkinnedVertex>(), 28);
}

#[test]
fn the_second_influence_set_matches_the_eight_influence_shaders_inputs() {
    use marionette::gpu::compute_skin::{SECOND_BINDING, SECOND_INFLUENCES_BYTES};
    use marionette::render::skinned::{
        SECOND_JOINTS_LOCATION, SECOND_WEIGHTS_LOCATION, SecondInfluences,
    };
    // skin_inputs.glsl: location 5 vec4 weights (R32G32B32A32_SFLOAT), location 7 uvec4 joints
    // (R16G16B16A16_UINT), one 24-byte record; skin8.comp reads the same record as 6 words.
    assert_eq!(std::mem::offset_of!(SecondInfluences, weights), 0);
    assert_eq!(std::mem::offset_of!(SecondInfluences, joints), 16);
    assert_eq!(std::mem::size_of::<SecondInfluences>(), 24);
    assert_eq!(SECOND_INFLUENCES_BYTES, 24);
    assert_eq!(
        define("skin_compute.glsl", "SECOND_BINDING"),
        SECOND_BINDING
    );
    let text = std::fs::read_to_string(format!(
        "{}/shaders/skin_inputs.glsl",
        env!("CARGO_MANIFEST_DIR")
    ))
    .unwrap();
    for (location, name) in [
        (SECOND_WEIGHTS_LOCATION, "in vec4 in_weights1;"),
        (SECOND_JOINTS_LOCATION, "in uvec4 in_joints1;"),
    ] {
        let line = format!("layout(location = {location}) {name}");
        assert!(text.contains(&line), "skin_inputs.glsl lacks `{line}`");
    }
}

#[test]
fn the_shadow_light_block_matches_its_rust_mirror_in_both_receivers() {
    use marionette::render::light::ShadowUniforms;
    let rust: Vec<(String, usize)> = vec![
        (
            "view_proj".into(),
            std::mem::offset_of!(ShadowUniforms, view_proj),
        ),
        ("texel".into(), std::mem::offset_of!(ShadowUniforms, texel)),
    ];
    for (shader, spirv) in [
        ("shade_shadowed.frag", shaders::SHADE_SHADOWED_FRAG),
        ("grid_shadowed.frag", shaders::GRID_SHADOWED_FRAG),
    ] {
        let blocks = block_offsets(spirv);
        let block = blocks
            .get("ShadowLight")
            .unwrap_or_else(|| panic!("{shader} declares the ShadowLight block: {blocks:?}"));
        let members: Vec<(String, usize)> = block
            .iter()
            .map(|(n, o)| (n.clone(), *o as usize))
            .collect();
        assert_eq!(members, rust, "{shader}: ShadowLight block layout");
    }
    assert_eq!(
        std::mem::size_of::<ShadowUniforms>(),
        80,
        "mat4 + vec4, std140"
    );
}

#[test]
fn the_shadow_defines_match_their_rust_mirrors() {
    use marionette::render::light as rust;
    let define = |name: &str| define("shadow.glsl", name);
    assert_eq!(define("SHADOW_SET"), rust::SHADOW_SET);
    assert_eq!(define("SHADOW_MAP_BINDING"), rust::SHADOW_MAP_BINDING);
    assert_eq!(define("SHADOW_LIGHT_BINDING"), rust::SHADOW_LIGHT_BINDING);
    // Set 2 follows the renderer's set 0 and the palette's set 1.
    assert_eq!(
        rust::SHADOW_SET,
        marionette::render::layout::PALETTE_SET + 1
    );
}
