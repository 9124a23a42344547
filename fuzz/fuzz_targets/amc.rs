//! The AMC reader on arbitrary text, against a fixed small ASF (the reader needs one to know
//! each bone's degrees of freedom).
#![no_main]

use libfuzzer_sys::fuzz_target;

const ASF: &str = ":version 1.10\n:name fuzz\n:units\n  mass 1.0\n  length 1.0\n  angle deg\n:root\n  order TX TY TZ RX RY RZ\n  axis XYZ\n  position 0 0 0\n  orientation 0 0 0\n:bonedata\n  begin\n    id 1\n    name a\n    direction 0 1 0\n    length 1\n    axis 0 0 0 XYZ\n    dof rx ry rz\n    limits (-180 180)\n           (-180 180)\n           (-180 180)\n  end\n:hierarchy\n  begin\n    root a\n  end\n";

fuzz_target!(|text: &str| {
    let path = std::path::Path::new("fuzz.asf");
    let asf = marionette::formats::Asf::parse(ASF, path).expect("the fixed ASF parses");
    let _ = marionette::formats::Amc::parse(text, std::path::Path::new("fuzz.amc"), &asf);
});
