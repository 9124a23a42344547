//! Pinocchio's files on arbitrary text: skeleton.out, attachment.out (for 3 joints, and for
//! the joint count its own rows imply, so a well-formed row reaches the checks past the
//! width), the input skeleton and the joint map.
#![no_main]

use libfuzzer_sys::fuzz_target;
use marionette::formats::{Attachment, FittedSkeleton, JointMap, parse_input_skeleton};

fuzz_target!(|text: &str| {
    let path = std::path::Path::new("fuzz.out");
    let _ = FittedSkeleton::parse(text, path);
    let _ = Attachment::parse(text, path, 3);
    if let Some(width) = Attachment::uniform_row_width(text) {
        let _ = Attachment::parse(text, path, width + 1);
    }
    let _ = parse_input_skeleton(text, path);
    let _ = JointMap::parse(text, path);
});
