//! The ASF writer: text that [`Asf::parse`] reads back to the same values.

use std::fmt::Write as _;

use glam::DVec3;

use crate::formats::text::number;

use super::{AngleUnit, Asf, Axis};

/// An angle converted back from radians, rounded to 1e-9 of its unit: far below any capture's
/// precision, and enough to undo the conversion's last-bit error.
fn tidy_angle(value: f64) -> f64 {
    if value.abs() < 1e6 {
        (value * 1e9).round() / 1e9
    } else {
        value
    }
}

/// Writes an ASF that [`Asf::parse`] reads back to the same values (angles in the file's own
/// unit, converted back from radians and rounded to 1e-9 of that unit).
pub fn write_asf(asf: &Asf) -> String {
    let from_radians = 1.0 / asf.units.angle.to_radians_factor();
    let vec = |v: DVec3| format!("{} {} {}", number(v.x), number(v.y), number(v.z));
    // Angles are held in radians; converted back, -120° comes out as -119.99999999999999.
    let angles = |v: DVec3| {
        vec(DVec3::new(
            tidy_angle(v.x),
            tidy_angle(v.y),
            tidy_angle(v.z),
        ))
    };
    let mut out = String::new();
    let _ = writeln!(out, "# written by marionette");
    let _ = writeln!(out, ":version 1.10");
    let _ = writeln!(out, ":name {}", asf.name);
    let _ = writeln!(out, ":units");
    let _ = writeln!(out, "  mass {}", number(asf.units.mass));
    let _ = writeln!(out, "  length {}", number(asf.units.length));
    let angle = match asf.units.angle {
        AngleUnit::Degrees => "deg",
        AngleUnit::Radians => "rad",
    };
    let _ = writeln!(out, "  angle {angle}");
    let _ = writeln!(out, ":root");
    let order: Vec<String> = asf
        .root
        .order
        .iter()
        .map(|dof| dof.name().to_ascii_uppercase())
        .collect();
    let _ = writeln!(out, "   order {}", order.join(" "));
    let _ = writeln!(out, "   axis {}", Axis::order_name(&asf.root.axis));
    let _ = writeln!(out, "   position {}", vec(asf.root.position));
    let _ = writeln!(
        out,
        "   orientation {}",
        angles(asf.root.orientation * from_radians)
    );
    let _ = writeln!(out, ":bonedata");
    for bone in &asf.bones {
        let _ = writeln!(out, "  begin");
        if let Some(id) = bone.id {
            let _ = writeln!(out, "     id {id}");
        }
        let _ = writeln!(out, "     name {}", bone.name);
        let _ = writeln!(out, "     direction {}", vec(bone.direction));
        let _ = writeln!(out, "     length {}", number(bone.length));
        let _ = writeln!(
            out,
            "     axis {} {}",
            angles(bone.axis * from_radians),
            Axis::order_name(&bone.axis_order)
        );
        if !bone.dofs.is_empty() {
            let dofs: Vec<&str> = bone.dofs.iter().map(|dof| dof.name()).collect();
            let _ = writeln!(out, "     dof {}", dofs.join(" "));
            for (i, ((lo, hi), dof)) in bone.limits.iter().zip(&bone.dofs).enumerate() {
                let keyword = if i == 0 { "limits" } else { "      " };
                let (lo, hi) = if dof.is_rotation() {
                    (tidy_angle(lo * from_radians), tidy_angle(hi * from_radians))
                } else {
                    (*lo, *hi)
                };
                let _ = writeln!(out, "     {keyword} ({} {})", number(lo), number(hi));
            }
        }
        let _ = writeln!(out, "  end");
    }
    let _ = writeln!(out, ":hierarchy");
    let _ = writeln!(out, "  begin");
    let name = |i: &usize| asf.bones.get(*i).map_or("?", |b| b.name.as_str());
    if !asf.root_children.is_empty() {
        let kids: Vec<&str> = asf.root_children.iter().map(name).collect();
        let _ = writeln!(out, "    root {}", kids.join(" "));
    }
    for i in asf.topological_order() {
        let Some(bone) = asf.bones.get(i) else {
            continue;
        };
        if !bone.children.is_empty() {
            let kids: Vec<&str> = bone.children.iter().map(name).collect();
            let _ = writeln!(out, "    {} {}", bone.name, kids.join(" "));
        }
    }
    let _ = writeln!(out, "  end");
    out
}
