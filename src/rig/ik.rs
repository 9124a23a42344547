//! Analytic two-bone inverse kinematics (docs/math.md §11.5): a hip, a knee and an ankle, the
//! hip fixed and both bone lengths kept, the ankle brought to a target with the knee in the
//! plane that the target and the current knee span (no knee flip).

use glam::DVec3;

/// The solved chain: where the knee and the ankle go.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct TwoBone {
    pub knee: DVec3,
    pub ankle: DVec3,
    /// Whether the target lay out of reach (farther than the two bones' length, or nearer than
    /// their difference) and the ankle stops on the line from the hip towards it.
    pub clamped: bool,
}

/// Brings the ankle of the chain `hip → knee → ankle` to `target`, the hip fixed and the bone
/// lengths `|knee - hip|` and `|ankle - knee|` kept. The knee stays on the side of the line
/// hip–target where it was: in the plane of that line and the current knee, so a bent knee
/// keeps bending the same way. A target out of reach is clamped to the nearest reachable
/// distance from the hip, along the same direction (a straight leg when too far). With the
/// target at the current ankle the chain comes back unchanged (to rounding).
pub fn two_bone(hip: DVec3, knee: DVec3, ankle: DVec3, target: DVec3) -> TwoBone {
    let (upper, lower) = ((knee - hip).length(), (ankle - knee).length());
    let to_target = target - hip;
    let Some(axis) = to_target
        .try_normalize()
        .or_else(|| (ankle - hip).try_normalize())
    else {
        return TwoBone {
            knee,
            ankle,
            clamped: true,
        };
    };
    let (near, far) = ((upper - lower).abs(), upper + lower);
    let wanted = to_target.length();
    let reach = wanted.clamp(near, far);
    let clamped = wanted != reach;
    // The knee's side: the current knee's offset across the hip–target line; where the knee is
    // on that line (a straight leg), the side it bends to in the plane of the current chain.
    let across = |v: DVec3| (v - v.dot(axis) * axis).try_normalize();
    let side = across(knee - hip)
        .or_else(|| {
            let normal = (knee - hip).cross(ankle - knee);
            normal.cross(axis).try_normalize()
        })
        .unwrap_or_else(|| axis.any_orthonormal_vector());
    // The law of cosines in the triangle hip, knee, ankle with sides upper, lower, reach; at
    // either end of the reach the triangle is flat and the knee lies on the line.
    let (along, height) = if reach >= far {
        (upper, 0.0)
    } else if reach <= near {
        (if upper >= lower { upper } else { -upper }, 0.0)
    } else {
        let along = (upper * upper + reach * reach - lower * lower) / (2.0 * reach);
        (along, (upper * upper - along * along).max(0.0).sqrt())
    };
    TwoBone {
        knee: hip + along * axis + height * side,
        ankle: hip + reach * axis,
        clamped,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn close(a: DVec3, b: DVec3) -> bool {
        (a - b).length() < 1e-9
    }

    #[test]
    fn a_hand_computed_chain_reaches_its_target() {
        // Hip at the origin, thigh 5 and shin 5, knee bent forward (+z). The target (0, -8, 0)
        // is 8 below the hip: the 5-5-8 triangle has its knee 4 along the line and 3 across
        // it (3-4-5), on the +z side where the knee was.
        let hip = DVec3::ZERO;
        let knee = DVec3::new(0.0, -4.0, 3.0);
        let ankle = DVec3::new(0.0, -6.0, 3.0 + 21f64.sqrt());
        assert!(((ankle - knee).length() - 5.0).abs() < 1e-12);
        let solved = two_bone(hip, knee, ankle, DVec3::new(0.0, -8.0, 0.0));
        assert!(
            close(solved.ankle, DVec3::new(0.0, -8.0, 0.0)),
            "{solved:?}"
        );
        assert!(close(solved.knee, DVec3::new(0.0, -4.0, 3.0)), "{solved:?}");
        assert!(!solved.clamped);
        assert!(((solved.knee - hip).length() - 5.0).abs() < 1e-9);
        assert!(((solved.ankle - solved.knee).length() - 5.0).abs() < 1e-9);
    }

    #[test]
    fn the_knee_stays_in_its_plane() {
        // Thigh 3, shin 4; the target (1, -5, 1) at distance sqrt(27). The knee stays in the
        // plane of the hip–target line and the old knee, on the old knee's side.
        let hip = DVec3::new(1.0, 2.0, 3.0);
        let knee = hip + DVec3::new(0.0, -2.0, 5f64.sqrt());
        let ankle = knee + DVec3::new(0.0, -4.0, 0.0);
        let target = hip + DVec3::new(1.0, -5.0, 1.0);
        let solved = two_bone(hip, knee, ankle, target);
        assert!(close(solved.ankle, target), "{solved:?}");
        assert!(((solved.knee - hip).length() - 3.0).abs() < 1e-9);
        assert!(((solved.ankle - solved.knee).length() - 4.0).abs() < 1e-9);
        let normal = (target - hip).cross(knee - hip).normalize();
        assert!((solved.knee - hip).dot(normal).abs() < 1e-9);
        // Same side of the hip–target line as before.
        let axis = (target - hip).normalize();
        let across = |v: DVec3| v - v.dot(axis) * axis;
        assert!(across(solved.knee - hip).dot(across(knee - hip)) > 0.0);
    }

    #[test]
    fn an_out_of_reach_target_clamps_straight() {
        // Thigh 3 and shin 4 reach 7; a target 10 away leaves the leg straight towards it.
        let hip = DVec3::ZERO;
        let knee = DVec3::new(0.0, -3.0, 0.5).normalize() * 3.0;
        let ankle = knee + DVec3::new(0.0, -4.0, 0.0);
        let solved = two_bone(hip, knee, ankle, DVec3::new(0.0, -10.0, 0.0));
        assert!(solved.clamped);
        assert!(
            close(solved.ankle, DVec3::new(0.0, -7.0, 0.0)),
            "{solved:?}"
        );
        assert!(close(solved.knee, DVec3::new(0.0, -3.0, 0.0)), "{solved:?}");
    }

    #[test]
    fn the_current_ankle_as_target_changes_nothing() {
        let hip = DVec3::new(0.2, 1.0, -0.1);
        let knee = DVec3::new(0.25, 0.55, 0.05);
        let ankle = DVec3::new(0.2, 0.1, -0.05);
        let solved = two_bone(hip, knee, ankle, ankle);
        assert!(
            close(solved.knee, knee) && close(solved.ankle, ankle),
            "{solved:?}"
        );
    }
}
