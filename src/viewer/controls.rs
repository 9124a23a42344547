//! The viewer's controls: one table, read by `view --help`, the `H` help overlay and the key
//! handler's tests, so the three cannot disagree (docs/viewer.md, "Controls").

/// What a control does.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Action {
    Orbit,
    Zoom,
    Pan,
    ToggleFollow,
    PlayPause,
    StepBack,
    StepForward,
    Slower,
    Faster,
    Restart,
    CycleOverlay,
    CycleView,
    NextBone,
    ToggleSkinning,
    ToggleCompare,
    CycleUpload,
    Screenshot,
    ToggleHelp,
    Quit,
}

/// One row of the controls table: the control as a user reads it, and what it does.
pub struct Control {
    pub input: &'static str,
    pub description: &'static str,
    pub action: Action,
}

pub const CONTROLS: &[Control] = &[
    Control {
        input: "left-drag",
        description: "orbit",
        action: Action::Orbit,
    },
    Control {
        input: "wheel",
        description: "zoom",
        action: Action::Zoom,
    },
    Control {
        input: "right-drag",
        description: "pan",
        action: Action::Pan,
    },
    Control {
        input: "F",
        description: "follow or fixed camera",
        action: Action::ToggleFollow,
    },
    Control {
        input: "space",
        description: "play or pause",
        action: Action::PlayPause,
    },
    Control {
        input: "Left",
        description: "step one frame back",
        action: Action::StepBack,
    },
    Control {
        input: "Right",
        description: "step one frame forward",
        action: Action::StepForward,
    },
    Control {
        input: "[",
        description: "slower playback",
        action: Action::Slower,
    },
    Control {
        input: "]",
        description: "faster playback",
        action: Action::Faster,
    },
    Control {
        input: "Home",
        description: "restart",
        action: Action::Restart,
    },
    Control {
        input: "S",
        description: "overlay off, skeleton, skeleton depth-tested",
        action: Action::CycleOverlay,
    },
    Control {
        input: "V",
        description: "cycle the views (shaded, dominant, weights of the selected bone, truncation)",
        action: Action::CycleView,
    },
    Control {
        input: "B",
        description: "select the next bone for the weights view",
        action: Action::NextBone,
    },
    Control {
        input: "D",
        description: "LBS or DQS",
        action: Action::ToggleSkinning,
    },
    Control {
        input: "C",
        description: "compare LBS and DQS side by side",
        action: Action::ToggleCompare,
    },
    Control {
        input: "U",
        description: "cycle the upload strategy, live",
        action: Action::CycleUpload,
    },
    Control {
        input: "P",
        description: "save the current frame as a PNG, named in the HUD",
        action: Action::Screenshot,
    },
    Control {
        input: "H",
        description: "show or hide this help",
        action: Action::ToggleHelp,
    },
    Control {
        input: "Esc",
        description: "quit",
        action: Action::Quit,
    },
];

/// The action of a key press, by winit's logical key: a named key, or the character typed
/// (either case).
pub fn key_action(named: Option<&str>, character: Option<&str>) -> Option<Action> {
    let input = match (named, character) {
        (Some(name), _) => match name {
            "Space" => "space",
            "ArrowLeft" => "Left",
            "ArrowRight" => "Right",
            "Home" => "Home",
            "Escape" => "Esc",
            _ => return None,
        },
        (None, Some(" ")) => "space",
        (None, Some(c)) => return single_key(c),
        (None, None) => return None,
    };
    CONTROLS.iter().find(|c| c.input == input).map(|c| c.action)
}

fn single_key(c: &str) -> Option<Action> {
    let upper = c.to_uppercase();
    CONTROLS
        .iter()
        .find(|control| control.input.len() == 1 && control.input == upper)
        .map(|control| control.action)
}

/// The table as `view --help` prints it.
pub fn controls_help() -> String {
    let width = CONTROLS.iter().map(|c| c.input.len()).max().unwrap_or(0);
    let mut text = String::from("Controls (also shown in the window with H):\n");
    for control in CONTROLS {
        text.push_str(&format!(
            "  {:<width$}  {}\n",
            control.input, control.description
        ));
    }
    text
}

#[cfg(test)]
mod tests {
    use super::{Action, CONTROLS, controls_help, key_action};

    #[test]
    fn every_control_is_in_the_help_and_every_key_maps_to_its_row() {
        let help = controls_help();
        for control in CONTROLS {
            assert!(help.contains(control.description), "{}", control.input);
        }
        assert_eq!(key_action(None, Some("v")), Some(Action::CycleView));
        assert_eq!(key_action(None, Some("U")), Some(Action::CycleUpload));
        assert_eq!(key_action(None, Some("[")), Some(Action::Slower));
        assert_eq!(key_action(Some("Space"), None), Some(Action::PlayPause));
        assert_eq!(key_action(Some("Escape"), None), Some(Action::Quit));
        assert_eq!(
            key_action(Some("ArrowRight"), None),
            Some(Action::StepForward)
        );
        assert_eq!(key_action(None, Some("q")), None);
    }

    #[test]
    fn the_table_has_one_row_per_action() {
        for (i, a) in CONTROLS.iter().enumerate() {
            for b in &CONTROLS[i + 1..] {
                assert_ne!(a.action, b.action);
                assert_ne!(a.input, b.input);
            }
        }
    }
}
