//! Weight views: the mesh coloured per vertex by its skinning weights, drawn by the same
//! skinning pipeline (the colours are a vertex stream, `SkinnedMesh::colors`), so the colours
//! move with the skin. docs/weights.md and the README show them.
//!
//! - `dominant`: the bone with the largest weight, from a categorical palette in which bones
//!   next to each other in the skeleton (consecutive in bonedata order) get different colours;
//! - `weights`: one bone's weight before the 4-largest truncation, through viridis;
//! - `truncation`: the weight mass the 4-largest rule drops (docs/math.md §8: up to 0.26 on sveta),
//!   through viridis over 0..0.3.

use super::colors::{Legend, categorical, linear_rgba, viridis};
use super::error::{RenderError, RenderResult};
use crate::character::Character;
use crate::formats::gltf::Figure;
use crate::skin::influences::truncated_mass;

/// What `--view` colours the mesh by.
#[derive(Clone, Debug, PartialEq, Eq, Default)]
pub enum View {
    /// The house clay colour (no view).
    #[default]
    Shaded,
    Dominant,
    /// One bone's weight (the ASF bone name).
    Weights(String),
    Truncation,
}

/// The top of the truncation colour scale: masses at or above it get the brightest colour.
pub const TRUNCATION_SCALE: f64 = 0.3;

/// The per-GPU-vertex colours of `view` (empty for `Shaded`).
pub fn view_colors(character: &Character, view: &View) -> RenderResult<Vec<[u8; 4]>> {
    let columns = character.rig.attachment_bones();
    let bones = &character.rig.skeleton().bones;
    let column_of = |name: &str| {
        columns
            .iter()
            .position(|&k| bones.get(k).is_some_and(|b| b.name == name))
    };
    let weight_column = match view {
        View::Shaded => return Ok(Vec::new()),
        View::Weights(name) => Some(column_of(name).ok_or_else(|| {
            let names: Vec<&str> = columns
                .iter()
                .filter_map(|&k| bones.get(k).map(|b| b.name.as_str()))
                .collect();
            RenderError::Input(format!(
                "--bone {name}: no weight column belongs to that bone; the weighted bones are {}",
                names.join(", ")
            ))
        })?),
        _ => None,
    };
    let obj = &character.obj;
    obj.vertices
        .iter()
        .map(|v| {
            let row = character
                .attachment
                .row_for_position(obj, v.position_index as usize)
                .ok_or_else(|| RenderError::Input("a drawn vertex has no weight row".into()))?;
            let srgb = match view {
                View::Shaded => [255, 255, 255],
                View::Dominant => {
                    let column = dominant_column(row);
                    categorical(columns.get(column).copied().unwrap_or(0))
                }
                View::Weights(_) => {
                    let w = weight_column
                        .and_then(|c| row.get(c))
                        .copied()
                        .unwrap_or(0.0);
                    viridis(w)
                }
                View::Truncation => viridis(truncated_mass(row) / TRUNCATION_SCALE),
            };
            Ok(linear_rgba(srgb))
        })
        .collect()
}

/// The per-vertex colours of `view` for a glTF figure, or `None` for the shaded view (the
/// materials' colours stay). `truncation` colours each vertex by the weight the 4-influence
/// paths drop from its up to 8 (docs/gltf.md, "Influences and truncation"); the other views
/// read an OBJ character's rig and are refused.
pub fn gltf_view_colors(figure: &Figure, view: &View) -> RenderResult<Option<Vec<[u8; 4]>>> {
    match view {
        View::Shaded => Ok(None),
        View::Truncation => Ok(Some(
            figure
                .influences
                .iter()
                .map(|w| {
                    let mass = truncated_mass(&w.weights[..w.count]);
                    linear_rgba(viridis(mass / TRUNCATION_SCALE))
                })
                .collect(),
        )),
        View::Dominant | View::Weights(_) => Err(RenderError::Input(
            "--gltf draws the shaded and truncation views; the dominant and weights views are not done for glTF characters yet".into(),
        )),
    }
}

/// The column with the largest weight (ties: the lower column), 0 for an all-zero row.
pub fn dominant_column(row: &[f64]) -> usize {
    let mut best = 0;
    for (c, &w) in row.iter().enumerate() {
        if w > row.get(best).copied().unwrap_or(0.0) {
            best = c;
        }
    }
    best
}

/// The legend drawn on frames of `view`: a colour bar for the continuous views, none for the
/// shaded and categorical ones.
pub fn view_legend(view: &View) -> Option<Legend> {
    let tick = |t: f64, text: &str| (t, text.to_string());
    match view {
        View::Shaded | View::Dominant => None,
        View::Weights(bone) => Some(Legend {
            title: format!("{bone} weight"),
            colormap: viridis,
            ticks: vec![tick(0.0, "0"), tick(0.5, "0.5"), tick(1.0, "1")],
        }),
        View::Truncation => Some(Legend {
            title: "dropped weight".into(),
            // The bar runs over 0..TRUNCATION_SCALE, as the mesh's colours do.
            colormap: viridis,
            ticks: vec![
                tick(0.0, "0"),
                tick(0.5, &format!("{}", TRUNCATION_SCALE / 2.0)),
                tick(1.0, &format!("{TRUNCATION_SCALE}+")),
            ],
        }),
    }
}
