//! The demo skeleton as an ASF: the body plan in ASF units, written with `write_asf` and read
//! back with `Asf::parse`, so the demo runs on what the reader makes of the text.

use std::path::Path;

use glam::DVec3;

use super::DemoError;
use super::body_plan::{BonePlan, METRES_PER_ASF_UNIT};
use crate::formats::asf::{AngleUnit, Asf, AsfBone, AsfRoot, Axis, Dof, Units, write_asf};

/// The name the demo's ASF text is parsed under (and exported as).
pub const ASF_FILE: &str = "demo.asf";

/// The ASF text of the plan: CMU's header values (`mass 1`, `length 0.45`, `angle deg`, root
/// `order TX TY TZ RX RY RZ`, `axis XYZ`, zero position and orientation), lengths in ASF units.
pub fn asf_text(plan: &[BonePlan]) -> Result<String, DemoError> {
    let deg = |d: f64| d.to_radians();
    let mut bones = Vec::with_capacity(plan.len());
    for bone in plan {
        let dofs = bone
            .dofs
            .iter()
            .map(|token| Dof::parse(token).ok_or_else(|| DemoError::Plan(format!("dof {token}"))))
            .collect::<Result<Vec<_>, _>>()?;
        bones.push(AsfBone {
            id: Some(bone.id),
            name: bone.name.clone(),
            direction: bone.direction(),
            length: bone.length() / METRES_PER_ASF_UNIT,
            axis: bone.axis_deg.map(deg),
            axis_order: [Axis::X, Axis::Y, Axis::Z],
            dofs,
            limits: bone
                .limits_deg
                .iter()
                .map(|&(lo, hi)| (deg(lo), deg(hi)))
                .collect(),
            parent: bone.parent,
            children: children(plan, Some(plan_index(plan, &bone.name)?)),
            line: 0,
        });
    }
    let asf = Asf {
        path: ASF_FILE.into(),
        name: "marionette-demo".to_string(),
        units: Units {
            mass: 1.0,
            length: 0.45,
            angle: AngleUnit::Degrees,
        },
        root: AsfRoot {
            order: vec![Dof::Tx, Dof::Ty, Dof::Tz, Dof::Rx, Dof::Ry, Dof::Rz],
            axis: [Axis::X, Axis::Y, Axis::Z],
            position: DVec3::ZERO,
            orientation: DVec3::ZERO,
        },
        bones,
        root_children: children(plan, None),
        warnings: Vec::new(),
    };
    Ok(write_asf(&asf))
}

/// The plan's ASF, written and parsed back.
pub fn demo_asf(plan: &[BonePlan]) -> Result<(String, Asf), DemoError> {
    let text = asf_text(plan)?;
    let asf = Asf::parse(&text, Path::new(ASF_FILE))?;
    Ok((text, asf))
}

fn plan_index(plan: &[BonePlan], name: &str) -> Result<usize, DemoError> {
    plan.iter()
        .position(|b| b.name == name)
        .ok_or_else(|| DemoError::Plan(format!("no bone {name}")))
}

/// Children in plan order, which is CMU's `:hierarchy` order.
fn children(plan: &[BonePlan], parent: Option<usize>) -> Vec<usize> {
    (0..plan.len())
        .filter(|&i| plan[i].parent == parent)
        .collect()
}
