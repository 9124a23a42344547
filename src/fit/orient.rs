//! How the mesh stands (`marionette rig --up --front`). The fit assumes Pinocchio's
//! convention, standing along +Y and facing +Z; many OBJ exports are Z-up, and some face -Z
//! or +X. The mesh is turned so its up axis becomes +Y and its front +Z for the fit, and the
//! fitted joints are turned back into the mesh's own coordinates (docs/rigging.md,
//! "Orientation"). Every turn is a proper rotation that only swaps and negates coordinates,
//! so it is exact.

use std::fmt;
use std::str::FromStr;

use glam::DVec3;

/// A mesh axis, as `--up` and `--front` name it.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Axis {
    X,
    Y,
    Z,
    NegX,
    NegY,
    NegZ,
}

impl Axis {
    pub fn vector(self) -> DVec3 {
        match self {
            Axis::X => DVec3::X,
            Axis::Y => DVec3::Y,
            Axis::Z => DVec3::Z,
            Axis::NegX => -DVec3::X,
            Axis::NegY => -DVec3::Y,
            Axis::NegZ => -DVec3::Z,
        }
    }

    /// The axis nearest the direction `d`.
    pub fn nearest(d: DVec3) -> Axis {
        let a = d.abs();
        if a.x >= a.y && a.x >= a.z {
            if d.x >= 0.0 { Axis::X } else { Axis::NegX }
        } else if a.y >= a.z {
            if d.y >= 0.0 { Axis::Y } else { Axis::NegY }
        } else if d.z >= 0.0 {
            Axis::Z
        } else {
            Axis::NegZ
        }
    }
}

impl FromStr for Axis {
    type Err = String;

    fn from_str(s: &str) -> Result<Axis, String> {
        Ok(match s {
            "x" | "+x" => Axis::X,
            "y" | "+y" => Axis::Y,
            "z" | "+z" => Axis::Z,
            "-x" => Axis::NegX,
            "-y" => Axis::NegY,
            "-z" => Axis::NegZ,
            other => {
                return Err(format!(
                    "expected x, y, z, -x, -y or -z (a mesh axis), found {other:?}"
                ));
            }
        })
    }
}

impl fmt::Display for Axis {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(match self {
            Axis::X => "x",
            Axis::Y => "y",
            Axis::Z => "z",
            Axis::NegX => "-x",
            Axis::NegY => "-y",
            Axis::NegZ => "-z",
        })
    }
}

/// The quarter turns about +Y (after the up axis is turned to +Y) that bring the front to +Z.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum Yaw {
    None,
    /// The front was -Z.
    Half,
    /// The front was +X.
    FromX,
    /// The front was -X.
    FromNegX,
}

/// How the mesh stands: the axis that points up (`--up`) and, turned about it, the one it
/// faces (`--front`). `Up::Y` is Pinocchio's convention (facing +Z); each up axis alone faces
/// the axis its turn takes to +Z (Z-up's -Y: the usual front of a Z-up export).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Up {
    up: Axis,
    yaw: Yaw,
}

impl Default for Up {
    fn default() -> Self {
        Up::Y
    }
}

impl Up {
    pub const X: Up = Up::standing(Axis::X);
    pub const Y: Up = Up::standing(Axis::Y);
    pub const Z: Up = Up::standing(Axis::Z);
    pub const NEG_X: Up = Up::standing(Axis::NegX);
    pub const NEG_Y: Up = Up::standing(Axis::NegY);
    pub const NEG_Z: Up = Up::standing(Axis::NegZ);

    const fn standing(up: Axis) -> Up {
        Up { up, yaw: Yaw::None }
    }

    /// The axis that points up.
    pub fn up(self) -> Axis {
        self.up
    }

    /// The mesh axis that faces +Z once turned (the one `--front` names).
    pub fn front(self) -> Axis {
        Axis::nearest(self.from_y_up(DVec3::Z))
    }

    /// The same up axis, facing `front` (a mesh axis across it); an error naming both when
    /// `front` is the up axis or its opposite.
    pub fn facing(self, front: Axis) -> Result<Up, String> {
        let standing = Up::standing(self.up());
        let turned = standing.up_to_y(front.vector());
        let yaw = match Axis::nearest(turned) {
            _ if turned.y != 0.0 => {
                return Err(format!(
                    "--front {front} lies along --up {}: the front must be across the up axis",
                    self.up()
                ));
            }
            Axis::Z => Yaw::None,
            Axis::NegZ => Yaw::Half,
            Axis::X => Yaw::FromX,
            _ => Yaw::FromNegX,
        };
        Ok(Up {
            up: standing.up,
            yaw,
        })
    }

    /// [`Up::facing`] when a front is given.
    pub fn facing_opt(self, front: Option<Axis>) -> Result<Up, String> {
        front.map_or(Ok(self), |front| self.facing(front))
    }

    /// The up axis turned to +Y, the front not yet turned.
    fn up_to_y(self, p: DVec3) -> DVec3 {
        match self.up() {
            Axis::Y => p,
            Axis::Z => DVec3::new(p.x, p.z, -p.y),
            Axis::NegZ => DVec3::new(p.x, -p.z, p.y),
            Axis::X => DVec3::new(-p.y, p.x, p.z),
            Axis::NegX => DVec3::new(p.y, -p.x, p.z),
            Axis::NegY => DVec3::new(p.x, -p.y, -p.z),
        }
    }

    fn y_to_up(self, q: DVec3) -> DVec3 {
        match self.up() {
            Axis::Y => q,
            Axis::Z => DVec3::new(q.x, -q.z, q.y),
            Axis::NegZ => DVec3::new(q.x, q.z, -q.y),
            Axis::X => DVec3::new(q.y, -q.x, q.z),
            Axis::NegX => DVec3::new(-q.y, q.x, q.z),
            Axis::NegY => DVec3::new(q.x, -q.y, -q.z),
        }
    }

    /// A mesh point in the frame the fit works in (up along +Y, facing +Z).
    pub fn to_y_up(self, p: DVec3) -> DVec3 {
        let q = self.up_to_y(p);
        match self.yaw {
            Yaw::None => q,
            Yaw::Half => DVec3::new(-q.x, q.y, -q.z),
            Yaw::FromX => DVec3::new(-q.z, q.y, q.x),
            Yaw::FromNegX => DVec3::new(q.z, q.y, -q.x),
        }
    }

    /// The inverse of [`Up::to_y_up`]: a fitted point back in the mesh's coordinates.
    pub fn from_y_up(self, q: DVec3) -> DVec3 {
        let p = match self.yaw {
            Yaw::None => q,
            Yaw::Half => DVec3::new(-q.x, q.y, -q.z),
            Yaw::FromX => DVec3::new(q.z, q.y, -q.x),
            Yaw::FromNegX => DVec3::new(-q.z, q.y, q.x),
        };
        self.y_to_up(p)
    }

    /// The flags that give this orientation (`--up z --front -x`), empty for `Up::Y`: for
    /// hints that tell the user what to run next.
    pub fn flags(self) -> String {
        let mut out = String::new();
        if self.up() != Axis::Y {
            out.push_str(&format!("--up {}", self.up()));
        }
        if self.yaw != Yaw::None {
            if !out.is_empty() {
                out.push(' ');
            }
            out.push_str(&format!("--front {}", self.front()));
        }
        out
    }
}

impl FromStr for Up {
    type Err = String;

    /// An up axis alone (`--up`), facing its default front.
    fn from_str(s: &str) -> Result<Up, String> {
        s.parse::<Axis>().map(Up::standing).map_err(|_| {
            format!("expected x, y, z, -x, -y or -z (the mesh axis that points up), found {s:?}")
        })
    }
}

impl fmt::Display for Up {
    /// The up axis, as `--up` takes it (the front, when turned, is [`Up::front`]).
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        self.up().fmt(f)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    const AXES: [Axis; 6] = [
        Axis::X,
        Axis::Y,
        Axis::Z,
        Axis::NegX,
        Axis::NegY,
        Axis::NegZ,
    ];

    /// Every up axis with every front across it: the up becomes +Y, the front +Z, by a proper
    /// rotation that turns back exactly; a front along the up axis is refused.
    #[test]
    fn every_up_and_front_become_plus_y_and_plus_z_and_turn_back() {
        for up_axis in AXES {
            let standing = Up::standing(up_axis);
            assert_eq!(standing.to_y_up(up_axis.vector()), DVec3::Y, "{up_axis}");
            for front in AXES {
                let Ok(up) = standing.facing(front) else {
                    assert_eq!(front.vector().dot(up_axis.vector()).abs(), 1.0);
                    continue;
                };
                assert_eq!(up.to_y_up(up_axis.vector()), DVec3::Y, "{up_axis} {front}");
                assert_eq!(up.to_y_up(front.vector()), DVec3::Z, "{up_axis} {front}");
                assert_eq!(up.front(), front);
                let p = DVec3::new(1.0, 2.0, 3.0);
                assert_eq!(up.from_y_up(up.to_y_up(p)), p, "{up_axis} {front}");
                // A rotation: lengths and handedness kept.
                let (a, b) = (up.to_y_up(DVec3::X), up.to_y_up(DVec3::Y));
                assert_eq!(a.cross(b), up.to_y_up(DVec3::Z), "{up_axis} {front}");
            }
            assert_eq!(standing.to_string().parse::<Up>(), Ok(standing));
        }
        // Z-up's front (-Y) faces +Z once turned; naming it changes nothing.
        assert_eq!(Up::Z.to_y_up(-DVec3::Y), DVec3::Z);
        assert_eq!(Up::Z.facing(Axis::NegY), Ok(Up::Z));
        assert_eq!(Up::Y.facing(Axis::Z), Ok(Up::Y));
        assert_eq!(Up::Y.facing(Axis::NegZ).unwrap().flags(), "--front -z");
        assert_eq!(Up::Z.facing(Axis::X).unwrap().flags(), "--up z --front x");
        assert_eq!(Up::Y.flags(), "");
        assert!("w".parse::<Up>().is_err());
        assert!(Up::Z.facing(Axis::NegZ).is_err());
    }
}
