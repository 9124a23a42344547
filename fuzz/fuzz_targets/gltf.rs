//! The glTF reader on arbitrary bytes: a `.glb` container or `.gltf` JSON (with data URIs),
//! then the flattening every `--gltf` input goes through and one pose of its first clip.
//! The path names a folder that does not exist, so a buffer URI naming a file beside the
//! asset is the "cannot read" error rather than a read of whatever the input names.
#![no_main]

use libfuzzer_sys::fuzz_target;
use marionette::formats::gltf::{Figure, GltfAsset};

fuzz_target!(|bytes: &[u8]| {
    let path = std::path::Path::new("/nonexistent-marionette-fuzz/fuzz.glb");
    let Ok(asset) = GltfAsset::parse(bytes, path) else {
        return;
    };
    let figure = Figure::from_asset(&asset);
    let mut pose = asset.new_pose();
    let clip = (!asset.clips.is_empty()).then_some(0);
    let t = clip.map_or(0.0, |c| 0.5 * asset.clips[c].duration());
    asset.pose_at(clip, t, &mut pose);
    // glam's default matrix is the identity.
    let mut palette = vec![Default::default(); figure.palette.len()];
    figure.palette(&pose, &mut palette);
    let _ = figure.skin_cpu(&palette);
});
