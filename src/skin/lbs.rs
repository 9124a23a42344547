//! CPU reference linear blend skinning, in f64 (docs/math.md, "Skinning"):
//! `p' = sum_i w_i S_i p` and `n' = normalize(sum_i w_i mat3(S_i) n)`, with `S_i` the skinning
//! matrices `T_anim * T_rest^-1`. The GPU's `skin.vert` computes the same in f32.

use glam::{DMat3, DMat4, DVec3};

use super::influences::Influences;

/// The blended skinning matrix of one vertex.
pub fn blend(influences: &Influences, palette: &[DMat4]) -> DMat4 {
    let mut m = DMat4::ZERO;
    for (&bone, &w) in influences.bones.iter().zip(&influences.weights) {
        if w != 0.0
            && let Some(s) = palette.get(bone as usize)
        {
            m += *s * w;
        }
    }
    m
}

/// The skinned position of `p`.
pub fn skin_point(p: DVec3, influences: &Influences, palette: &[DMat4]) -> DVec3 {
    blend(influences, palette).transform_point3(p)
}

/// The skinned normal of `n` (the upper 3x3 of the blend; exact for rotations).
pub fn skin_normal(n: DVec3, influences: &Influences, palette: &[DMat4]) -> DVec3 {
    (DMat3::from_mat4(blend(influences, palette)) * n).normalize_or_zero()
}

/// Skins every point; `influences[i]` belongs to `points[i]`.
pub fn skin_points(points: &[DVec3], influences: &[Influences], palette: &[DMat4]) -> Vec<DVec3> {
    points
        .iter()
        .zip(influences)
        .map(|(&p, inf)| skin_point(p, inf, palette))
        .collect()
}
