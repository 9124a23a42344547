//! Weight views: the mesh coloured per vertex by its skinning weights, drawn by the same
//! skinning pipeline (the colours are a vertex stream, `SkinnedMesh::colors`), so the colours
//! move with the skin. docs/weights.md and the README show them.
//!
//! - `dominant`: the bone with the largest weight, from a categorical palette in which bones
//!   next to each other in the skeleton (consecutive in bonedata order) get different colours;
//! - `weights`: one bone's weight before the 4-largest truncation, through viridis;
//! - `truncation`: the weight mass the 4-largest rule drops (REFERENCE §5: up to 0.26 on sveta),
//!   through viridis over 0..0.3.

use super::character::Character;
use super::error::{RenderError, RenderResult};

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

/// Viridis (matplotlib), sampled at 9 evenly spaced points, sRGB 8-bit.
const VIRIDIS: [[u8; 3]; 9] = [
    [68, 1, 84],
    [71, 44, 122],
    [59, 81, 139],
    [44, 113, 142],
    [33, 144, 141],
    [39, 173, 129],
    [92, 200, 99],
    [170, 220, 50],
    [253, 231, 37],
];

/// A categorical palette of 12 well-separated sRGB colours (after Paul Tol's "muted" and
/// "bright" schemes), cycled by bone index.
const CATEGORICAL: [[u8; 3]; 12] = [
    [68, 119, 170],
    [238, 102, 119],
    [34, 136, 51],
    [204, 187, 68],
    [102, 204, 238],
    [170, 51, 119],
    [187, 187, 187],
    [51, 34, 136],
    [221, 204, 119],
    [17, 119, 51],
    [136, 34, 85],
    [68, 170, 153],
];

/// Viridis at `t` in 0..=1 (sRGB), linearly interpolated between the samples.
pub fn viridis(t: f64) -> [u8; 3] {
    let t = if t.is_finite() {
        t.clamp(0.0, 1.0)
    } else {
        0.0
    };
    let x = t * (VIRIDIS.len() - 1) as f64;
    let i = (x.floor() as usize).min(VIRIDIS.len() - 2);
    let f = x - i as f64;
    let (a, b) = (VIRIDIS[i], VIRIDIS[i + 1]);
    [0, 1, 2].map(|c| (f64::from(a[c]) * (1.0 - f) + f64::from(b[c]) * f).round() as u8)
}

/// The categorical colour of bone `index` (sRGB).
pub fn categorical(index: usize) -> [u8; 3] {
    CATEGORICAL[index % CATEGORICAL.len()]
}

/// sRGB 8-bit to the linear RGBA8 the shader multiplies with (the target encodes sRGB again).
pub fn linear_rgba(srgb: [u8; 3]) -> [u8; 4] {
    let lin = |c: u8| {
        let c = f64::from(c) / 255.0;
        let l = if c <= 0.04045 {
            c / 12.92
        } else {
            ((c + 0.055) / 1.055).powf(2.4)
        };
        (l * 255.0).round() as u8
    };
    [lin(srgb[0]), lin(srgb[1]), lin(srgb[2]), 255]
}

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
                View::Truncation => {
                    viridis(crate::skin::influences::truncated_mass(row) / TRUNCATION_SCALE)
                }
            };
            Ok(linear_rgba(srgb))
        })
        .collect()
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
pub fn view_legend(view: &View) -> Option<super::hud::Legend> {
    let tick = |t: f64, text: &str| (t, text.to_string());
    match view {
        View::Shaded | View::Dominant => None,
        View::Weights(bone) => Some(super::hud::Legend {
            title: format!("{bone} weight"),
            colormap: viridis,
            ticks: vec![tick(0.0, "0"), tick(0.5, "0.5"), tick(1.0, "1")],
        }),
        View::Truncation => Some(super::hud::Legend {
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
