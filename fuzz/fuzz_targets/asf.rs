//! The ASF reader on arbitrary text: it must return Ok or an error, never panic or hang.
#![no_main]

use libfuzzer_sys::fuzz_target;

fuzz_target!(|text: &str| {
    let _ = marionette::formats::Asf::parse(text, std::path::Path::new("fuzz.asf"));
});
