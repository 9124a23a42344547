//! Per-vertex influences for the GPU: the 4 largest weights of a row (docs/math.md §8).
//!
//! - negative weights are clamped to 0;
//! - the 4 largest are kept, ties going to the lower bone index;
//! - they are divided by their sum, so they sum to 1;
//! - unused slots get bone 0 with weight 0;
//! - a row with no positive weight (Pinocchio writes those for vertices no bone could see) is
//!   bound with weight 1 to the bone whose rest segment is nearest to the vertex: left at zero,
//!   the vertex would collapse to the origin.

use glam::DVec3;

/// Bone indices (into the palette) and weights of one vertex; the weights sum to 1.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Influences {
    pub bones: [u16; 4],
    pub weights: [f64; 4],
}

/// The 4 largest positive entries of `row` as (column, weight) pairs, renormalised; `None` when
/// no entry is positive. Ties go to the lower column.
pub fn top4(row: &[f64]) -> Option<[(usize, f64); 4]> {
    let mut best: [(usize, f64); 4] = [(0, 0.0); 4];
    let mut kept = 0usize;
    for (column, &raw) in row.iter().enumerate() {
        let w = if raw.is_finite() { raw.max(0.0) } else { 0.0 };
        if w <= 0.0 {
            continue;
        }
        // Insertion into a list sorted by weight, descending; strict `>` keeps the earlier
        // (lower) column ahead on ties.
        let mut at = kept.min(4);
        while at > 0 && w > best[at - 1].1 {
            at -= 1;
        }
        if at < 4 {
            let end = kept.min(3);
            for k in (at..end).rev() {
                best[k + 1] = best[k];
            }
            best[at] = (column, w);
            kept = (kept + 1).min(4);
        }
    }
    if kept == 0 {
        return None;
    }
    let sum: f64 = best[..kept].iter().map(|&(_, w)| w).sum();
    for entry in &mut best[..kept] {
        entry.1 /= sum;
    }
    Some(best)
}

/// Weight mass the 4-largest rule drops from `row` (after clamping negatives), as a fraction of
/// the row's positive total; 0 for an all-zero row.
pub fn truncated_mass(row: &[f64]) -> f64 {
    let total: f64 = row
        .iter()
        .filter(|w| w.is_finite())
        .map(|w| w.max(0.0))
        .sum();
    if total <= 0.0 {
        return 0.0;
    }
    let mut sorted: Vec<f64> = row
        .iter()
        .map(|w| if w.is_finite() { w.max(0.0) } else { 0.0 })
        .collect();
    sorted.sort_by(|a, b| b.total_cmp(a));
    let kept: f64 = sorted.iter().take(4).sum();
    (total - kept) / total
}

/// Index of the segment nearest to `p` (ties: the lower index). `segments` are (start, end).
pub fn nearest_segment(p: DVec3, segments: &[(DVec3, DVec3)]) -> Option<usize> {
    let mut best: Option<(usize, f64)> = None;
    for (i, &(a, b)) in segments.iter().enumerate() {
        let d = distance_to_segment(p, a, b);
        if best.is_none_or(|(_, bd)| d < bd) {
            best = Some((i, d));
        }
    }
    best.map(|(i, _)| i)
}

/// Euclidean distance from `p` to the segment `[a, b]` (a point when a = b).
pub fn distance_to_segment(p: DVec3, a: DVec3, b: DVec3) -> f64 {
    let ab = b - a;
    let len2 = ab.length_squared();
    let t = if len2 > 0.0 {
        ((p - a).dot(ab) / len2).clamp(0.0, 1.0)
    } else {
        0.0
    };
    (a + ab * t).distance(p)
}

/// Builds the influences of one vertex from its weight row.
///
/// `column_bone[j]` is the palette index of weight column `j`; `segments[k]` is the rest
/// segment of palette bone `k`, used for rows with no positive weight.
pub fn influences_for_row(
    row: &[f64],
    column_bone: &[usize],
    position: DVec3,
    segments: &[(DVec3, DVec3)],
) -> Influences {
    match top4(row) {
        Some(best) => {
            let mut bones = [0u16; 4];
            let mut weights = [0.0; 4];
            for (k, &(column, w)) in best.iter().enumerate() {
                if w > 0.0 {
                    bones[k] = column_bone.get(column).copied().unwrap_or(0) as u16;
                    weights[k] = w;
                }
            }
            Influences { bones, weights }
        }
        None => Influences {
            bones: [
                nearest_segment(position, segments).unwrap_or(0) as u16,
                0,
                0,
                0,
            ],
            weights: [1.0, 0.0, 0.0, 0.0],
        },
    }
}
