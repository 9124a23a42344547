//! The OBJ reader on arbitrary text (it reads through tobj and its own index scan).
#![no_main]

use libfuzzer_sys::fuzz_target;

fuzz_target!(|text: &str| {
    let _ = marionette::formats::ObjMesh::parse(text, std::path::Path::new("fuzz.obj"));
});
