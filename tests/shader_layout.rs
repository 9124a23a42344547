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
