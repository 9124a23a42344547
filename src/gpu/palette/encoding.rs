//! How a matrix is laid out in a palette entry.

use glam::Mat4;

/// The byte layout of one palette entry.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Encoding {
    /// A column-major `mat4`, 64 bytes: glam's `Mat4` as raw bytes (std140 and std430 alike).
    Mat4,
    /// The top three rows of an affine matrix, 48 bytes: row r in the r-th vec4 of a std140
    /// `mat3x4` (shaders/skin_mat3x4.vert). The last row, 0 0 0 1, is not stored.
    AffineRows,
    /// A unit dual quaternion, 32 bytes: the real part (the rotation) then the dual part
    /// `0.5 * (t, 0) * real`, each as (x, y, z, w) (shaders/skin_dqs.vert). The matrix must be
    /// rigid (every skinning matrix is).
    DualQuat,
}

impl Encoding {
    pub fn entry_bytes(self) -> usize {
        match self {
            Encoding::Mat4 => 64,
            Encoding::AffineRows => 48,
            Encoding::DualQuat => 32,
        }
    }

    /// Writes `matrices` into `out`, `entry_bytes()` each; `out` holds exactly that many bytes.
    pub fn encode(self, matrices: &[Mat4], out: &mut [u8]) {
        debug_assert_eq!(out.len(), matrices.len() * self.entry_bytes());
        match self {
            Encoding::Mat4 => out.copy_from_slice(bytemuck::cast_slice(matrices)),
            Encoding::AffineRows => {
                for (m, entry) in matrices.iter().zip(out.chunks_exact_mut(48)) {
                    let rows = affine_rows(m);
                    entry.copy_from_slice(bytemuck::cast_slice(&rows));
                }
            }
            Encoding::DualQuat => {
                for (m, entry) in matrices.iter().zip(out.chunks_exact_mut(32)) {
                    entry.copy_from_slice(bytemuck::cast_slice(&dual_quat(m)));
                }
            }
        }
    }
}

/// The unit dual quaternion of a rigid `m` as (real xyzw, dual xyzw): `real = quat(R)`,
/// `dual = 0.5 * (t, 0) * real`, computed in f64 as the CPU reference (`skin::dqs`) does.
pub fn dual_quat(m: &Mat4) -> [f32; 8] {
    let (_, rotation, translation) = m.as_dmat4().to_scale_rotation_translation();
    let r = rotation.normalize();
    let t = glam::DQuat::from_xyzw(translation.x, translation.y, translation.z, 0.0);
    let d = (t * r) * 0.5;
    [r.x, r.y, r.z, r.w, d.x, d.y, d.z, d.w].map(|v| v as f32)
}

/// Rows 0..3 of `m`, each as (m[r][0], m[r][1], m[r][2], m[r][3]) with columns indexed.
pub fn affine_rows(m: &Mat4) -> [f32; 12] {
    let r = |i: usize| [m.x_axis[i], m.y_axis[i], m.z_axis[i], m.w_axis[i]];
    let (a, b, c) = (r(0), r(1), r(2));
    [
        a[0], a[1], a[2], a[3], b[0], b[1], b[2], b[3], c[0], c[1], c[2], c[3],
    ]
}
