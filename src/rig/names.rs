//! What a bone is, from its name: the table of naming conventions that joint correspondence
//! across skeletons starts from (docs/math.md §11.1, "Correspondence by name").
//!
//! A [`Role`] names the segment a bone turns, identified by where it *starts*: CMU's ASF
//! `lfemur`, the CMU/MotionBuilder BVH's `LeftUpLeg`, Mixamo's `mixamorig:LeftUpLeg` and
//! Blender's `thigh.L` all run from the left hip to the left knee. Conventions disagree on
//! some words: the BVH's `LeftHand` sits at the wrist, where CMU's `lwrist` starts, while CMU's
//! `lhand` starts at the base of the hand. So CMU's own ASF names are looked up exactly first,
//! and the general rules (side from `Left`/`Right`, `L`/`R`, `.L`/`_L`, ... as prefix or
//! suffix, then the body word) apply to every other name.

/// Which side of the body a bone is on.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum Side {
    Left,
    Right,
    /// On the midline (hips, spine, neck, head).
    Centre,
}

/// The segment a bone turns, named by its start (see the module docs).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum Part {
    /// The root: the pelvis.
    Hips,
    /// From the pelvis centre to the hip joint (CMU's `lhipjoint`).
    HipJoint,
    Thigh,
    Shin,
    Foot,
    Toe,
    /// The spine from the pelvis up: CMU `lowerback`, `upperback`, `thorax`.
    LowerBack,
    UpperBack,
    Thorax,
    LowerNeck,
    UpperNeck,
    Head,
    Clavicle,
    UpperArm,
    Forearm,
    /// From the wrist (BVH and Mixamo `Hand`, CMU `lwrist`).
    Wrist,
    /// From the base of the hand (CMU `lhand`, BVH `LeftFingerBase`).
    Hand,
    Fingers,
    Thumb,
}

/// A side and a part.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub struct Role {
    pub side: Side,
    pub part: Part,
}

impl Role {
    /// A short readable name such as `left thigh`.
    pub fn describe(self) -> String {
        let side = match self.side {
            Side::Left => "left ",
            Side::Right => "right ",
            Side::Centre => "",
        };
        format!("{side}{:?}", self.part).to_lowercase()
    }
}

/// CMU's ASF bone names (every subject of the database uses them), by exact name.
const CMU_ASF: [(&str, Part); 17] = [
    ("hipjoint", Part::HipJoint),
    ("femur", Part::Thigh),
    ("tibia", Part::Shin),
    ("foot", Part::Foot),
    ("toes", Part::Toe),
    ("clavicle", Part::Clavicle),
    ("humerus", Part::UpperArm),
    ("radius", Part::Forearm),
    ("wrist", Part::Wrist),
    ("hand", Part::Hand),
    ("fingers", Part::Fingers),
    ("thumb", Part::Thumb),
    // The centre bones of the same skeleton, without a side letter.
    ("lowerback", Part::LowerBack),
    ("upperback", Part::UpperBack),
    ("thorax", Part::Thorax),
    ("lowerneck", Part::LowerNeck),
    ("upperneck", Part::UpperNeck),
];

/// The general body words (lower case, separators removed) of each part, for every other
/// convention.
const WORDS: [(Part, &[&str]); 19] = [
    (Part::Hips, &["hips", "pelvis", "root"]),
    (Part::HipJoint, &["hipjoint"]),
    (Part::Thigh, &["upleg", "upperleg", "thigh", "femur"]),
    (Part::Shin, &["leg", "lowerleg", "shin", "calf", "knee"]),
    (Part::Foot, &["foot", "ankle"]),
    (Part::Toe, &["toebase", "toe", "toes", "ball"]),
    (Part::LowerBack, &["lowerback"]),
    (Part::UpperBack, &["spine", "upperback"]),
    (Part::Thorax, &["spine1", "chest", "thorax"]),
    (Part::LowerNeck, &["neck", "lowerneck"]),
    (Part::UpperNeck, &["neck1", "upperneck"]),
    (Part::Head, &["head"]),
    (Part::Clavicle, &["shoulder", "clavicle", "collar"]),
    (Part::UpperArm, &["arm", "upperarm"]),
    (Part::Forearm, &["forearm", "lowerarm", "elbow"]),
    (Part::Wrist, &["hand", "wrist"]),
    (Part::Hand, &["fingerbase"]),
    (Part::Fingers, &["handindex1", "fingers"]),
    (Part::Thumb, &["thumb"]),
];

/// Parts that sit on the midline; the others come in pairs and need a side.
fn is_centre(part: Part) -> bool {
    matches!(
        part,
        Part::Hips
            | Part::LowerBack
            | Part::UpperBack
            | Part::Thorax
            | Part::LowerNeck
            | Part::UpperNeck
            | Part::Head
    )
}

/// The role a bone's name gives it, or `None` when the name says nothing (`Bone_12`).
pub fn role_of(name: &str) -> Option<Role> {
    // A namespace such as `mixamorig:` or `Armature|` says nothing about the bone.
    let base = name.rsplit([':', '|']).next().unwrap_or(name);
    if let Some(role) = cmu_asf_role(base) {
        return Some(role);
    }
    let lower = base.to_ascii_lowercase();
    let squashed: String = lower
        .chars()
        .filter(|c| !matches!(c, '_' | '.' | ' ' | '-'))
        .collect();
    // A bare body word (`Hips`, `Spine1`, `head`).
    if let Some(part) = word(&squashed) {
        return is_centre(part).then_some(Role {
            side: Side::Centre,
            part,
        });
    }
    for (side, rest) in side_splits(base, &squashed) {
        if let Some(part) = word(&rest).filter(|p| !is_centre(*p)) {
            return Some(Role { side, part });
        }
    }
    None
}

fn word(squashed: &str) -> Option<Part> {
    WORDS
        .iter()
        .find(|(_, words)| words.contains(&squashed))
        .map(|&(part, _)| part)
}

/// `lfemur`, `rthumb`, `thorax`, ...: CMU's names, exactly (lower case).
fn cmu_asf_role(name: &str) -> Option<Role> {
    let (side, rest) = match name.as_bytes().first() {
        Some(b'l') => (Side::Left, &name[1..]),
        Some(b'r') => (Side::Right, &name[1..]),
        _ => (Side::Centre, name),
    };
    let exact = |side: Side, word: &str| {
        CMU_ASF
            .iter()
            .find(|(w, _)| *w == word)
            .map(|&(_, part)| Role { side, part })
            .filter(|role| (role.side == Side::Centre) == is_centre(role.part))
    };
    if name == "head" {
        return Some(Role {
            side: Side::Centre,
            part: Part::Head,
        });
    }
    exact(side, rest).or_else(|| exact(Side::Centre, name))
}

/// The ways a name may carry its side, each with the rest of the (squashed) name: `Left`/`Right`
/// and `L`/`R` as a prefix or a suffix; `.L`, `_L`, `-L`, ` L` count through the squashing.
/// A bare `L`/`R` prefix must be upper case or followed by a separator (`LThumb`, `l_arm`), so
/// that `leg` and `radius` are not read as sided.
fn side_splits(original: &str, squashed: &str) -> Vec<(Side, String)> {
    let mut out = Vec::new();
    for (word, side) in [("left", Side::Left), ("right", Side::Right)] {
        if let Some(rest) = squashed.strip_prefix(word) {
            out.push((side, rest.to_string()));
        }
        if let Some(rest) = squashed.strip_suffix(word) {
            out.push((side, rest.to_string()));
        }
    }
    let bytes = original.as_bytes();
    let separator = |b: u8| matches!(b, b'_' | b'.' | b' ' | b'-');
    for (upper, side) in [(b'L', Side::Left), (b'R', Side::Right)] {
        let lower = upper.to_ascii_lowercase();
        let prefixed =
            bytes.len() > 1 && (bytes[0] == upper || (bytes[0] == lower && separator(bytes[1])));
        if prefixed {
            out.push((side, squashed[1..].to_string()));
        }
        let n = bytes.len();
        let suffixed = n > 1
            && (bytes[n - 1] == upper || bytes[n - 1] == lower)
            && (separator(bytes[n - 2]) || bytes[n - 1] == upper);
        if suffixed {
            out.push((side, squashed[..squashed.len() - 1].to_string()));
        }
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    fn role(side: Side, part: Part) -> Option<Role> {
        Some(Role { side, part })
    }

    #[test]
    fn every_convention_names_the_left_thigh() {
        for name in [
            "lfemur",
            "LeftUpLeg",
            "mixamorig:LeftUpLeg",
            "thigh.L",
            "Thigh_L",
            "L_Thigh",
            "LThigh",
            "UpperLeg.l",
            "Left Thigh",
        ] {
            assert_eq!(role_of(name), role(Side::Left, Part::Thigh), "{name}");
        }
    }

    #[test]
    fn the_hand_word_depends_on_the_convention() {
        // CMU's `lhand` starts at the base of the hand; the BVH's `LeftHand` at the wrist.
        assert_eq!(role_of("lhand"), role(Side::Left, Part::Hand));
        assert_eq!(role_of("LeftHand"), role(Side::Left, Part::Wrist));
        assert_eq!(role_of("lwrist"), role(Side::Left, Part::Wrist));
        assert_eq!(role_of("RightFingerBase"), role(Side::Right, Part::Hand));
    }

    #[test]
    fn centre_bones_and_unnamed_bones() {
        assert_eq!(role_of("Hips"), role(Side::Centre, Part::Hips));
        assert_eq!(
            role_of("mixamorig:Spine1"),
            role(Side::Centre, Part::Thorax)
        );
        assert_eq!(role_of("thorax"), role(Side::Centre, Part::Thorax));
        assert_eq!(role_of("head"), role(Side::Centre, Part::Head));
        assert_eq!(role_of("Head"), role(Side::Centre, Part::Head));
        assert_eq!(role_of("Bone_12"), None);
        // `leg` and `radius` are body words, not an `l`/`r` prefix.
        assert_eq!(role_of("leg"), None);
        assert_eq!(role_of("LeftLeg"), role(Side::Left, Part::Shin));
        assert_eq!(role_of("rradius"), role(Side::Right, Part::Forearm));
    }
}
