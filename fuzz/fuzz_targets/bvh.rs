//! The BVH reader on arbitrary text, and the conversion of whatever it accepts into the ASF
//! and AMC model (the path every `--bvh` input takes).
#![no_main]

use libfuzzer_sys::fuzz_target;

fuzz_target!(|text: &str| {
    let path = std::path::Path::new("fuzz.bvh");
    if let Ok(bvh) = marionette::formats::Bvh::parse(text, path) {
        let _ = marionette::rig::bvh::acclaim_from_bvh(&bvh, None);
    }
});
