//! The manifest's option values, spelled as `marionette render`'s flags take them
//! (`skinning = "dqs"` is `--skinning dqs`), and their canonical spelling for `done.json`.

use crate::fit::orient::Up;
use crate::render::framing::CameraMode;
use crate::render::overlay::Overlay;
use crate::render::upload::Skinning;
use crate::rig::{Retarget, RootMotion};

/// A value's spellings: (name, value), in the order the error lists them.
pub type Names<T> = &'static [(&'static str, T)];

pub const UP: Names<Up> = &[
    ("y", Up::Y),
    ("z", Up::Z),
    ("x", Up::X),
    ("-y", Up::NEG_Y),
    ("-z", Up::NEG_Z),
    ("-x", Up::NEG_X),
];
pub const SKINNING: Names<Skinning> = &[("lbs", Skinning::Lbs), ("dqs", Skinning::Dqs)];
pub const RETARGET: Names<Retarget> = &[
    ("auto", Retarget::Auto),
    ("seed", Retarget::Seed),
    ("absolute", Retarget::Absolute),
];
pub const ROOT_MOTION: Names<RootMotion> = &[
    ("full", RootMotion::Full),
    ("in-place", RootMotion::InPlace),
];
/// `auto` is `render`'s default without `--camera`: chosen from the character and the size.
pub const CAMERA: Names<Option<CameraMode>> = &[
    ("auto", None),
    ("fixed", Some(CameraMode::Fixed)),
    ("follow", Some(CameraMode::Follow)),
];
pub const OVERLAY: Names<Overlay> = &[
    ("none", Overlay::None),
    ("skeleton", Overlay::Skeleton),
    ("skeleton-depth", Overlay::SkeletonDepth),
];
pub const SHADOWS: Names<bool> = &[("on", true), ("off", false)];

/// The value spelled `text`, or the error listing the spellings.
pub fn parse<T: Copy>(names: Names<T>, text: &str) -> Result<T, String> {
    names
        .iter()
        .find(|(name, _)| *name == text)
        .map(|&(_, value)| value)
        .ok_or_else(|| {
            let all: Vec<&str> = names.iter().map(|(n, _)| *n).collect();
            format!("expected one of {}, found {text:?}", all.join(", "))
        })
}

/// The spelling of `value`.
pub fn name<T: PartialEq>(names: Names<T>, value: &T) -> &'static str {
    names
        .iter()
        .find(|(_, v)| v == value)
        .map_or("?", |(n, _)| *n)
}

#[cfg(test)]
mod tests {
    use super::{CAMERA, ROOT_MOTION, SKINNING, name, parse};
    use crate::render::framing::CameraMode;
    use crate::render::upload::Skinning;

    #[test]
    fn every_spelling_parses_back_to_its_value() {
        for &(n, v) in SKINNING {
            assert_eq!(parse(SKINNING, n), Ok(v));
            assert_eq!(name(SKINNING, &v), n);
        }
        assert_eq!(parse(CAMERA, "follow"), Ok(Some(CameraMode::Follow)));
        assert_eq!(
            name(ROOT_MOTION, &crate::rig::RootMotion::InPlace),
            "in-place"
        );
    }

    #[test]
    fn an_unknown_spelling_lists_the_valid_ones() {
        assert_eq!(
            parse(SKINNING, "lbx"),
            Err::<Skinning, _>("expected one of lbs, dqs, found \"lbx\"".to_string())
        );
    }
}
