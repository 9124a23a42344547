//! Figures of a fitted skeleton against a reference one, shared by the rig tests.

use marionette::formats::pinocchio::FittedJoint;

/// (mean, max, index of the max) joint error as a fraction of `height`: the issue's
/// "distance to the true joint, divided by the mesh's height".
pub fn joint_errors(
    fitted: &[FittedJoint],
    reference: &[FittedJoint],
    height: f64,
) -> (f64, f64, usize) {
    assert_eq!(fitted.len(), reference.len());
    let e: Vec<f64> = fitted
        .iter()
        .zip(reference)
        .map(|(a, b)| a.position.distance(b.position) / height)
        .collect();
    let (worst, max) = e
        .iter()
        .copied()
        .enumerate()
        .fold((0, 0.0), |a, (i, v)| if v > a.1 { (i, v) } else { a });
    (e.iter().sum::<f64>() / e.len() as f64, max, worst)
}
