//! Expanding a reduced chain back into its joints: each intermediate joint goes on the chain's
//! shortest path at the cumulative fraction of the rest bone lengths (docs/rigging.md,
//! "Splitting the chains").

use glam::DVec3;

/// The points at arc-length fractions `fractions` (each in 0..=1, increasing) along the
/// polyline `path`. A path of one point (or of zero length) puts every joint on it.
pub fn points_along(path: &[DVec3], fractions: &[f64]) -> Vec<DVec3> {
    let Some(&first) = path.first() else {
        return Vec::new();
    };
    let lengths: Vec<f64> = path.windows(2).map(|w| w[0].distance(w[1])).collect();
    let total: f64 = lengths.iter().sum();
    if total <= 0.0 {
        return vec![first; fractions.len()];
    }
    let mut out = Vec::with_capacity(fractions.len());
    let mut segment = 0;
    let mut walked = 0.0;
    for &f in fractions {
        let target = f.clamp(0.0, 1.0) * total;
        while segment < lengths.len() && walked + lengths[segment] < target {
            walked += lengths[segment];
            segment += 1;
        }
        if segment >= lengths.len() {
            out.push(*path.last().unwrap_or(&first));
            continue;
        }
        let t = if lengths[segment] > 0.0 {
            ((target - walked) / lengths[segment]).clamp(0.0, 1.0)
        } else {
            0.0
        };
        out.push(path[segment].lerp(path[segment + 1], t));
    }
    out
}

/// The cumulative fractions of a chain's bone lengths: bone `i` ends at
/// `(ℓ_0 + … + ℓ_i) / Σ ℓ`. Zero-length chains spread evenly.
pub fn cumulative_fractions(bone_lengths: &[f64]) -> Vec<f64> {
    let total: f64 = bone_lengths.iter().sum();
    let n = bone_lengths.len();
    let mut sum = 0.0;
    bone_lengths
        .iter()
        .enumerate()
        .map(|(i, &l)| {
            sum += l;
            if total > 0.0 {
                sum / total
            } else {
                (i + 1) as f64 / n as f64
            }
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn fractions_are_cumulative_shares_of_the_chain() {
        assert_eq!(cumulative_fractions(&[1.0, 1.0, 2.0]), [0.25, 0.5, 1.0]);
        assert_eq!(cumulative_fractions(&[0.0, 0.0]), [0.5, 1.0]);
    }

    #[test]
    fn points_follow_the_polyline_by_arc_length() {
        // An L: 3 along x, then 1 up y (length 4).
        let path = [
            DVec3::ZERO,
            DVec3::new(3.0, 0.0, 0.0),
            DVec3::new(3.0, 1.0, 0.0),
        ];
        let points = points_along(&path, &[0.25, 0.75, 0.875, 1.0]);
        assert!((points[0] - DVec3::new(1.0, 0.0, 0.0)).length() < 1e-12);
        assert!((points[1] - DVec3::new(3.0, 0.0, 0.0)).length() < 1e-12);
        assert!((points[2] - DVec3::new(3.0, 0.5, 0.0)).length() < 1e-12);
        assert!((points[3] - DVec3::new(3.0, 1.0, 0.0)).length() < 1e-12);
    }

    #[test]
    fn a_single_point_path_puts_every_joint_on_it() {
        let p = DVec3::new(1.0, 2.0, 3.0);
        assert_eq!(points_along(&[p], &[0.5, 1.0]), [p, p]);
    }
}
