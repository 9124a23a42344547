//! Pinocchio's files on arbitrary text: skeleton.out, attachment.out (for 3 and for 31
//! joints), the input skeleton and the joint map.
#![no_main]

use libfuzzer_sys::fuzz_target;
use marionette::formats::{Attachment, FittedSkeleton, JointMap, parse_input_skeleton};

fuzz_target!(|text: &str| {
    let path = std::path::Path::new("fuzz.out");
    let _ = FittedSkeleton::parse(text, path);
    let _ = Attachment::parse(text, path, 3);
    let _ = Attachment::parse(text, path, 31);
    let _ = parse_input_skeleton(text, path);
    let _ = JointMap::parse(text, path);
});
