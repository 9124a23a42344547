//! CPU reference dual quaternion skinning (Kavan et al. 2007/2008;
//! docs/math.md §9, "Dual quaternion skinning").
//!
//! Each rigid skinning matrix `S = [R | t]` becomes a unit dual quaternion `q0 + ε qe` with
//! `q0 = quat(R)` and `qe = ½ (0, t) q0`. A vertex blends its bones' dual quaternions, after
//! flipping any whose real part points away from the largest influence's (q and -q are the
//! same rotation; blending across the two covers would take the long way round), divides by
//! the norm of the blended real part, and applies the result:
//!
//!   p' = p + 2 v × (v × p + w p) + 2 (w ve − we v + v × ve)
//!
//! with `q0 = (w, v)` and `qe = (we, ve)` after normalisation. Normals turn by `q0` alone.
//! Unlike LBS, the blend of rigid motions stays rigid, so a twisted joint keeps its volume
//! instead of collapsing (the candy-wrapper artefact).

use glam::{DMat4, DQuat, DVec3, DVec4};

use super::influences::Influences;

/// A unit dual quaternion: `real` is the rotation, `dual` encodes the translation.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct DualQuat {
    pub real: DQuat,
    pub dual: DQuat,
}

impl DualQuat {
    /// The dual quaternion of a rigid transform (the rotation part is taken as orthonormal).
    pub fn from_rigid(m: &DMat4) -> DualQuat {
        let (_, rotation, translation) = m.to_scale_rotation_translation();
        let real = rotation.normalize();
        let t = DQuat::from_xyzw(translation.x, translation.y, translation.z, 0.0);
        DualQuat {
            real,
            dual: (t * real) * 0.5,
        }
    }

    /// The blend of `palette` by `influences`, normalised (docs/math.md §9, (14)-(15)). The
    /// influence with the largest weight decides the hemisphere.
    pub fn blend(influences: &Influences, palette: &[DualQuat]) -> DualQuat {
        let mut pivot = 0;
        for k in 1..4 {
            if influences.weights[k] > influences.weights[pivot] {
                pivot = k;
            }
        }
        let reference = palette
            .get(influences.bones[pivot] as usize)
            .map(|q| q.real)
            .unwrap_or(DQuat::IDENTITY);
        let (mut real, mut dual) = (DVec4::ZERO, DVec4::ZERO);
        for (&bone, &w) in influences.bones.iter().zip(&influences.weights) {
            if w == 0.0 {
                continue;
            }
            let Some(q) = palette.get(bone as usize) else {
                continue;
            };
            let sign = if q.real.dot(reference) < 0.0 { -w } else { w };
            real += DVec4::from(q.real) * sign;
            dual += DVec4::from(q.dual) * sign;
        }
        let norm = real.length();
        if norm <= f64::EPSILON {
            return DualQuat {
                real: DQuat::IDENTITY,
                dual: DQuat::from_xyzw(0.0, 0.0, 0.0, 0.0),
            };
        }
        DualQuat {
            real: DQuat::from_vec4(real / norm),
            dual: DQuat::from_vec4(dual / norm),
        }
    }

    /// Applies a normalised dual quaternion to a point.
    pub fn transform_point(&self, p: DVec3) -> DVec3 {
        let (w, v) = (
            self.real.w,
            DVec3::new(self.real.x, self.real.y, self.real.z),
        );
        let (we, ve) = (
            self.dual.w,
            DVec3::new(self.dual.x, self.dual.y, self.dual.z),
        );
        p + 2.0 * v.cross(v.cross(p) + w * p) + 2.0 * (w * ve - we * v + v.cross(ve))
    }

    /// Applies the rotation part to a direction.
    pub fn transform_vector(&self, n: DVec3) -> DVec3 {
        self.real * n
    }
}

/// The dual quaternion palette of a palette of rigid skinning matrices.
pub fn palette(matrices: &[DMat4]) -> Vec<DualQuat> {
    matrices.iter().map(DualQuat::from_rigid).collect()
}

/// The skinned position of `p`.
pub fn skin_point(p: DVec3, influences: &Influences, palette: &[DualQuat]) -> DVec3 {
    DualQuat::blend(influences, palette).transform_point(p)
}

/// The skinned normal of `n`.
pub fn skin_normal(n: DVec3, influences: &Influences, palette: &[DualQuat]) -> DVec3 {
    DualQuat::blend(influences, palette)
        .transform_vector(n)
        .normalize_or_zero()
}
