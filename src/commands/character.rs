//! Loading the character for `render` and `skin`, and the reports on stderr that go with it
//! (reader warnings, the adaptation and its retarget advice), shared with `pose`.

use marionette::render::character::Character;
use marionette::rig::{Retarget, Rig};

use super::Globals;
use super::args::CharacterArgs;

/// Above this per-bone angle of `A` (degrees) the seed method carries a visible rest-pose
/// difference into every frame, so `pose` and `render` suggest `--retarget absolute`.
pub const SUGGEST_ABSOLUTE_DEGREES: f64 = 15.0;

/// Loads the character and reports what the user should know (warnings, the retarget advice).
pub fn load_character(args: &CharacterArgs, globals: &Globals) -> anyhow::Result<Character> {
    let spec = args.spec()?;
    let character = Character::load(&spec)?;
    for warning in &character.warnings {
        eprintln!("warning: {warning}");
    }
    report_adaptation(&character.rig, globals);
    Ok(character)
}

/// Reports the adaptation on stderr: with `-v` the mapping, the dropped bones and `s`; always
/// the largest bone turn, with the `--retarget absolute` suggestion in seed mode.
pub fn report_adaptation(rig: &Rig, globals: &Globals) {
    let skeleton = rig.skeleton();
    let name = |k: usize| skeleton.bones.get(k).map_or("?", |b| b.name.as_str());
    if let (true, Some(mapping)) = (globals.verbose > 0, rig.mapping()) {
        eprintln!("mapping (fitted joint = end of ASF bone):");
        for (j, &k) in mapping.bone_of_joint.iter().enumerate() {
            eprintln!("  {j:>3} = {}", name(k));
        }
        let dropped: Vec<&str> = mapping.dropped_bones().into_iter().map(name).collect();
        if dropped.is_empty() {
            eprintln!("dropped bones: none");
        } else {
            eprintln!("dropped bones: {}", dropped.join(", "));
        }
        eprintln!("scale s = {:.6}", rig.scale());
    }
    match rig.largest_adaptation() {
        None => eprintln!(
            "adaptation: no bone turns (the fitted skeleton has the ASF's rest directions)"
        ),
        Some((k, angle)) => {
            let degrees = angle.to_degrees();
            eprintln!("adaptation: largest bone turn {degrees:.1}° ({})", name(k));
            if rig.retarget() == Some(Retarget::Seed) && degrees > SUGGEST_ABSOLUTE_DEGREES {
                eprintln!(
                    "hint: `{}` turns {degrees:.1}° from the capture's rest pose to the mesh's; the seed method keeps that \
                     difference in every frame (arms or legs may cross); try --retarget absolute",
                    name(k)
                );
            }
        }
    }
}
