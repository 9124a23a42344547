//! Which way the mesh stands (`marionette rig --up`). The fit assumes Pinocchio's convention,
//! standing along +Y; many OBJ exports are Z-up. The mesh is turned so its up axis becomes +Y
//! for the fit, and the fitted joints are turned back into the mesh's own coordinates
//! (docs/rigging.md, "Orientation").

use std::fmt;
use std::str::FromStr;

use glam::DVec3;

/// The mesh axis that points up.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum Up {
    X,
    #[default]
    Y,
    Z,
    NegX,
    NegY,
    NegZ,
}

impl Up {
    /// A mesh point in the frame the fit works in (up along +Y). Each is a proper rotation;
    /// Z-up turns the usual front, -Y, into +Z.
    pub fn to_y_up(self, p: DVec3) -> DVec3 {
        match self {
            Up::Y => p,
            Up::Z => DVec3::new(p.x, p.z, -p.y),
            Up::NegZ => DVec3::new(p.x, -p.z, p.y),
            Up::X => DVec3::new(-p.y, p.x, p.z),
            Up::NegX => DVec3::new(p.y, -p.x, p.z),
            Up::NegY => DVec3::new(p.x, -p.y, -p.z),
        }
    }

    /// The inverse of [`Up::to_y_up`]: a fitted point back in the mesh's coordinates.
    pub fn from_y_up(self, q: DVec3) -> DVec3 {
        match self {
            Up::Y => q,
            Up::Z => DVec3::new(q.x, -q.z, q.y),
            Up::NegZ => DVec3::new(q.x, q.z, -q.y),
            Up::X => DVec3::new(q.y, -q.x, q.z),
            Up::NegX => DVec3::new(-q.y, q.x, q.z),
            Up::NegY => DVec3::new(q.x, -q.y, -q.z),
        }
    }
}

impl FromStr for Up {
    type Err = String;

    fn from_str(s: &str) -> Result<Up, String> {
        Ok(match s {
            "x" | "+x" => Up::X,
            "y" | "+y" => Up::Y,
            "z" | "+z" => Up::Z,
            "-x" => Up::NegX,
            "-y" => Up::NegY,
            "-z" => Up::NegZ,
            other => {
                return Err(format!(
                    "expected x, y, z, -x, -y or -z (the mesh axis that points up), found {other:?}"
                ));
            }
        })
    }
}

impl fmt::Display for Up {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(match self {
            Up::X => "x",
            Up::Y => "y",
            Up::Z => "z",
            Up::NegX => "-x",
            Up::NegY => "-y",
            Up::NegZ => "-z",
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn every_up_axis_becomes_plus_y_and_turns_back() {
        for (up, axis) in [
            (Up::X, DVec3::X),
            (Up::Y, DVec3::Y),
            (Up::Z, DVec3::Z),
            (Up::NegX, -DVec3::X),
            (Up::NegY, -DVec3::Y),
            (Up::NegZ, -DVec3::Z),
        ] {
            assert_eq!(up.to_y_up(axis), DVec3::Y, "{up}");
            let p = DVec3::new(1.0, 2.0, 3.0);
            assert_eq!(up.from_y_up(up.to_y_up(p)), p, "{up}");
            // A rotation: lengths and handedness kept.
            let (a, b) = (up.to_y_up(DVec3::X), up.to_y_up(DVec3::Y));
            assert_eq!(a.cross(b), up.to_y_up(DVec3::Z), "{up}");
            assert_eq!(up.to_string().parse::<Up>(), Ok(up));
        }
        // Z-up's front (-Y) faces +Z once turned.
        assert_eq!(Up::Z.to_y_up(-DVec3::Y), DVec3::Z);
        assert!("w".parse::<Up>().is_err());
    }
}
