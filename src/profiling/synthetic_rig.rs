//! A made-up skeleton of any size and its forward kinematics: the bones of the benchmark's
//! palettes beyond a real rig's (docs/profiling.md, "FK for crowds").
//!
//! Bone k's parent is (k - 1) / 2 (a binary tree, 10 levels deep at 1024 bones). Each bone is a
//! short offset from its parent and swings about one coordinate axis (Z for even k, X for odd)
//! by `SWING * sin(t + PHASE_PER_BONE * k)`. Its skinning matrix is `G_k * R_k^-1`, with
//! `G_k = G_p * T(offset_k) * Rot(axis_k, angle_k)` and `R_k` the rest transform, a translation.
//!
//! Two evaluations of the same definition:
//! - `palette_mat4`, the definition written with glam's general `Mat4` products and `f32::sin`
//!   (two transcendental calls and two 4x4 products a bone): the reference, and the "before" of
//!   `cargo bench --bench fk`;
//! - `palette` (and `palette_placed`), the fast path. The matrices are affine and every rotation
//!   is about a coordinate axis, so `G_p * T(o) * Rot` touches two columns of `G_p` (two
//!   multiply-adds of 4-lane vectors each) and the translation (three), and `* R_k^-1` is one
//!   more column; the sines are two passes over the bones, branch-free polynomials that the
//!   compiler vectorises. The products keep the reference's order of operations term for term
//!   (only the reference's additions of exact zeros are left out), so the two differ only by the
//!   rounding of the sines and cosines, a few ulps (the bound is derived in the tests).
//!   The swing's phase sine is in f64 (its argument reaches thousands of radians) and rounded
//!   once; the swing's own sine and cosine, of an angle below 0.15, in f32, four lanes at once.
//!
//! The hierarchy lives in the palette's own layout: an affine matrix's columns have w lanes
//! 0, 0, 0, 1, and the column combinations above keep them so, so `Mat4` (four SSE vectors) is
//! both the hierarchy's storage and what is written, with no conversion (a glam `Affine3A`
//! would need its columns extended on every write).

use std::f32::consts::TAU;
use std::f64::consts::{FRAC_1_PI, PI};

use glam::{Mat4, Vec3};

/// Seconds of synthetic motion per frame (the synthetic rig's clock).
const SYNTHETIC_FRAME_TIME: f32 = 1.0 / 30.0;

/// The largest swing of a bone about its axis, radians.
const SWING: f32 = 0.15;

/// The phase difference between neighbouring bones' swings, radians.
const PHASE_PER_BONE: f32 = 0.37;

/// Adding and subtracting 1.5 * 2^52 rounds an f64 of magnitude below 2^51 to the nearest
/// integer (ties to even), leaving that integer in the low bits of the sum.
const ROUNDING_SHIFT: f64 = 6_755_399_441_055_744.0;

/// Below this magnitude the fast sine's argument reduction (`x - n * pi` in f64) is exact to
/// far below an f32 ulp; above it (a frame number past about 2^19) the palette falls back to
/// `f32::sin`.
const FAST_SINE_LIMIT: f32 = 65_536.0;

/// The axis a bone swings about.
#[derive(Clone, Copy, Debug, PartialEq)]
enum Hinge {
    X,
    Z,
}

impl Hinge {
    fn axis(self) -> Vec3 {
        match self {
            Hinge::X => Vec3::X,
            Hinge::Z => Vec3::Z,
        }
    }
}

/// What the fast path reads of one bone, in one place (one cache line holds two).
#[derive(Clone, Copy, Debug)]
struct Bone {
    parent: usize,
    hinge: Hinge,
    offset: Vec3,
    /// Minus its rest position: `R_k^-1 = T(-rest)`.
    rest_inverse: Vec3,
}

/// A tree of `bones` bones, each a short offset from its parent and a small oscillating
/// rotation: forward kinematics of a made-up skeleton of any size. Cloning it gives a second
/// evaluator (each thread of `Crowd::fill` has its own scratch).
#[derive(Clone)]
pub struct SyntheticRig {
    parents: Vec<usize>,
    offsets: Vec<Vec3>,
    hinges: Vec<Hinge>,
    /// The same, for the fast path.
    bones: Vec<Bone>,
    /// The bones from here on have no children (bone k's are 2k + 1 and 2k + 2), so the fast
    /// path does not keep their global transforms.
    first_leaf: usize,
    /// `PHASE_PER_BONE * k`, rounded to f32 as the definition computes it.
    phases: Vec<f32>,
    /// `R_k^-1` as a matrix, for the reference: the rest (bind) transform is a translation,
    /// as the rest pose has no rotation.
    rest_inverse: Vec<Mat4>,
    /// Scratch: the global transforms of the frame being evaluated.
    globals: Vec<Mat4>,
    /// Scratch: each bone's (sin, cos) of its swing angle.
    swings: Vec<(f32, f32)>,
    /// Scratch: each bone's swing angle.
    angles: Vec<f32>,
}

impl SyntheticRig {
    pub fn new(bones: usize) -> SyntheticRig {
        let parents: Vec<usize> = (0..bones).map(|k| k.saturating_sub(1) / 2).collect();
        let offsets: Vec<Vec3> = (0..bones)
            .map(|k| {
                if k == 0 {
                    return Vec3::ZERO;
                }
                let a = k as f32 * 2.4;
                Vec3::new(a.cos(), 0.5 * (k as f32 * 1.3).sin(), a.sin()) * 0.04
            })
            .collect();
        let hinges: Vec<Hinge> = (0..bones)
            .map(|k| if k % 2 == 0 { Hinge::Z } else { Hinge::X })
            .collect();
        let mut rest = vec![Vec3::ZERO; bones];
        for k in 1..bones {
            rest[k] = rest[parents[k]] + offsets[k];
        }
        let bone = |k: usize| Bone {
            parent: parents[k],
            hinge: hinges[k],
            offset: offsets[k],
            rest_inverse: -rest[k],
        };
        SyntheticRig {
            bones: (0..bones).map(bone).collect(),
            first_leaf: bones / 2,
            rest_inverse: rest.iter().map(|&p| Mat4::from_translation(-p)).collect(),
            phases: (0..bones).map(|k| PHASE_PER_BONE * k as f32).collect(),
            parents,
            offsets,
            hinges,
            globals: vec![Mat4::IDENTITY; bones],
            swings: vec![(0.0, 1.0); bones],
            angles: vec![0.0; bones],
        }
    }

    pub fn len(&self) -> usize {
        self.parents.len()
    }

    pub fn is_empty(&self) -> bool {
        self.parents.is_empty()
    }

    /// FK at synthetic frame `frame`: `out[k] = G_k * R_k^-1`, the skinning matrices (the fast
    /// path).
    pub fn palette(&mut self, frame: usize, out: &mut [Mat4]) {
        self.palette_placed(frame, Vec3::ZERO, out);
    }

    /// `T(place) * G_k * R_k^-1`: the skinning matrices of an instance standing at `place`. The
    /// translation is added last, to the translation column only, exactly as adding it to the
    /// palette afterwards would (`crowd::place`), but without a second pass over the matrices.
    pub fn palette_placed(&mut self, frame: usize, place: Vec3, out: &mut [Mat4]) {
        let bones = self.parents.len().min(out.len());
        let t = frame_angle(frame);
        self.swing_sines(t, bones);
        let place = place.extend(0.0);
        let globals = &mut self.globals;
        let rig = self.bones[..bones].iter().zip(&self.swings[..bones]);
        for (k, ((bone, &swing), out)) in rig.zip(&mut out[..bones]).enumerate() {
            let parent = if k == 0 {
                Mat4::IDENTITY
            } else {
                globals[bone.parent]
            };
            let global = child_global(&parent, bone.hinge, swing, bone.offset);
            if k < self.first_leaf {
                globals[k] = global;
            }
            // G * T(-rest): the rotation columns stay, the translation is G applied to -rest,
            // in `Mat4::mul_vec4`'s order (the w term, multiplied by 1, is exact).
            let r = bone.rest_inverse;
            let moved =
                global.x_axis * r.x + global.y_axis * r.y + global.z_axis * r.z + global.w_axis;
            *out = Mat4::from_cols(global.x_axis, global.y_axis, global.z_axis, moved + place);
        }
    }

    /// Fills `swings[..bones]` with (sin, cos) of each bone's swing angle at time `t`.
    fn swing_sines(&mut self, t: f32, bones: usize) {
        let phases = &self.phases[..bones];
        let swings = &mut self.swings[..bones];
        let largest = phases.last().copied().unwrap_or(0.0);
        if t.abs() + largest < FAST_SINE_LIMIT {
            // Two loops, so that the f32 one is vectorised four lanes wide.
            let angles = &mut self.angles[..bones];
            for (angle, &phase) in angles.iter_mut().zip(phases) {
                *angle = SWING * sin_f32(t + phase);
            }
            for (swing, &angle) in swings.iter_mut().zip(angles.iter()) {
                *swing = small_sin_cos(angle);
            }
        } else {
            for (swing, &phase) in swings.iter_mut().zip(phases) {
                *swing = (SWING * (t + phase).sin()).sin_cos();
            }
        }
    }

    /// The same skinning matrices from the definition as written: glam's general products and
    /// `f32::sin` for every bone. The reference the fast path is tested against, and the
    /// "before" row of `cargo bench --bench fk`.
    pub fn palette_mat4(&mut self, frame: usize, out: &mut [Mat4]) {
        let t = frame_angle(frame);
        for k in 0..self.parents.len().min(out.len()) {
            let angle = SWING * (t + self.phases[k]).sin();
            let local = Mat4::from_translation(self.offsets[k])
                * Mat4::from_axis_angle(self.hinges[k].axis(), angle);
            self.globals[k] = if k == 0 {
                local
            } else {
                self.globals[self.parents[k]] * local
            };
            out[k] = self.globals[k] * self.rest_inverse[k];
        }
    }
}

/// The phase of synthetic frame `frame`, radians (half a turn per second).
fn frame_angle(frame: usize) -> f32 {
    frame as f32 * SYNTHETIC_FRAME_TIME * TAU * 0.5
}

/// `parent * T(offset) * Rot(hinge, angle)` for (sin, cos) of the angle, as `Mat4`'s products
/// compute it: a column of `T(offset) * Rot` with a zero entry contributes nothing, so only the
/// two columns the rotation mixes and the translation are computed.
fn child_global(parent: &Mat4, hinge: Hinge, (s, c): (f32, f32), offset: Vec3) -> Mat4 {
    let Mat4 {
        x_axis: px,
        y_axis: py,
        z_axis: pz,
        w_axis: pw,
    } = *parent;
    // T(offset) * Rot has the translation column (offset, 1).
    let w = px * offset.x + py * offset.y + pz * offset.z + pw;
    match hinge {
        // Rot_z columns: (c, s, 0), (-s, c, 0), (0, 0, 1).
        Hinge::Z => Mat4::from_cols(px * c + py * s, px * -s + py * c, pz, w),
        // Rot_x columns: (1, 0, 0), (0, c, s), (0, -s, c).
        Hinge::X => Mat4::from_cols(px, py * c + pz * s, py * -s + pz * c, w),
    }
}

/// sin(x) of an f32, in f64 and rounded once to f32: the argument is reduced by the nearest
/// multiple of pi (exactly enough for |x| < `FAST_SINE_LIMIT`), then an odd Taylor polynomial
/// to r^15 on |r| <= pi/2 (truncation below (pi/2)^17 / 17! = 6e-12, a ten-thousandth of an f32
/// ulp). Branch-free, so a loop over bones vectorises.
fn sin_f32(x: f32) -> f32 {
    let x = f64::from(x);
    let shifted = x * FRAC_1_PI + ROUNDING_SHIFT;
    let n = shifted - ROUNDING_SHIFT;
    // sin(r + n pi) = (-1)^n sin(r): n's parity is the lowest bit of the shifted sum.
    let sign = shifted.to_bits() << 63;
    let r = x - n * PI;
    let r2 = r * r;
    let p = r2 * (-1.0 / 1_307_674_368_000.0) + 1.0 / 6_227_020_800.0;
    let p = r2 * p - 1.0 / 39_916_800.0;
    let p = r2 * p + 1.0 / 362_880.0;
    let p = r2 * p - 1.0 / 5_040.0;
    let p = r2 * p + 1.0 / 120.0;
    let p = r2 * p - 1.0 / 6.0;
    let sine = r + r * r2 * p;
    f64::from_bits(sine.to_bits() ^ sign) as f32
}

/// (sin a, cos a) of a swing angle (|a| <= `SWING`) in f32: Taylor polynomials to a^7 and
/// a^8, whose truncation (below 0.15^9 / 9! = 1e-13 and 0.15^10 / 10! = 2e-15) is far below an
/// ulp. The correction terms are small beside the leading 1 or a (a^2 / 2 <= 0.012), so their
/// own roundings add about 0.05 ulp to the final addition's half ulp: within an ulp of the
/// exact values. Four lanes at a time in a separate loop (`sin_f32` needs f64, which would
/// leave these at two).
fn small_sin_cos(a: f32) -> (f32, f32) {
    let a2 = a * a;
    let s = a2 * (-1.0 / 5_040.0) + 1.0 / 120.0;
    let s = a2 * s - 1.0 / 6.0;
    let sine = a + a * a2 * s;
    let c = a2 * (1.0 / 40_320.0) - 1.0 / 720.0;
    let c = a2 * c + 1.0 / 24.0;
    let c = a2 * c - 0.5;
    (sine, 1.0 + a2 * c)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Bone k's depth in the tree (the root's is 0): floor(log2(k + 1)).
    fn depth(k: usize) -> usize {
        (usize::BITS - 1 - (k + 1).leading_zeros()) as usize
    }

    /// How far the fast path may be from the definition, per entry, for a bone at `depth`
    /// standing `place` away from the origin (derived by hand, with e = f32::EPSILON = 2^-23):
    /// - the reference's `sinf` and `cosf` and the fast path's polynomials are each within an
    ///   ulp of the exact value, so a swing's sine differs by at most 2 ulp (|sin| <= 1: 2^-23),
    ///   the angle `SWING * sin` by 0.15 * 2^-23 plus an ulp of the angle (<= 2^-26), and its
    ///   (sin, cos) by that plus 2 ulp each: under 1.2e-7 = e per entry of a rotation;
    /// - a global rotation is the product of depth + 1 such rotations (each of norm 1), plus one
    ///   rounding of each product's two-term column sums in either path (2 ulp, 2.4e-7 = 2e):
    ///   at most 3e per level, (depth + 1) * 3e per entry; we allow 4e a level;
    /// - a translation sums, level by level, a global rotation times an offset (|offset| <= 0.045)
    ///   and ends with the rotation times -rest (|rest| <= 0.045 * depth), so the rotation error
    ///   contributes under (depth + 1)^2 * 0.045 * 4e; its own roundings, four additions a level
    ///   of terms below 1, under 4 (depth + 1) e; the final `+ place` one ulp of |place| + 1.
    fn tolerance(depth: usize, place: Vec3) -> (f32, f32) {
        let e = f32::EPSILON;
        let levels = (depth + 1) as f32;
        let rotation = levels * 4.0 * e;
        let translation =
            levels * rotation * 0.045 + 4.0 * levels * e + (place.abs().max_element() + 1.0) * e;
        (rotation, translation)
    }

    /// The largest difference over `bones` bones at `frame`, as (rotation, translation) entries
    /// relative to the per-bone tolerance: both must stay under 1.
    fn worst_against_definition(bones: usize, frame: usize, place: Vec3) -> (f32, f32) {
        let mut rig = SyntheticRig::new(bones);
        let mut fast = vec![Mat4::ZERO; bones];
        let mut reference = vec![Mat4::ZERO; bones];
        rig.palette_placed(frame, place, &mut fast);
        rig.palette_mat4(frame, &mut reference);
        let mut worst = (0.0f32, 0.0f32);
        for (k, (f, r)) in fast.iter().zip(&reference).enumerate() {
            let (rotation, translation) = tolerance(depth(k), place);
            for (a, b) in [
                (f.x_axis, r.x_axis),
                (f.y_axis, r.y_axis),
                (f.z_axis, r.z_axis),
            ] {
                worst.0 = worst.0.max((a - b).abs().max_element() / rotation);
            }
            let moved = r.w_axis + place.extend(0.0);
            worst.1 = worst
                .1
                .max((f.w_axis - moved).abs().max_element() / translation);
        }
        worst
    }

    #[test]
    fn the_depths_of_the_binary_tree() {
        assert_eq!(
            [0, 1, 2, 3, 6, 7, 1022, 1023].map(depth),
            [0, 1, 1, 2, 2, 3, 9, 10]
        );
    }

    #[test]
    fn the_rest_angles_give_identity_at_the_root() {
        // sin(0.37 k + t) = 0 only at k = 0, t = 0; check the root, whose rest is the origin.
        let mut rig = SyntheticRig::new(3);
        let mut out = [Mat4::ZERO; 3];
        rig.palette(0, &mut out);
        assert!(out[0].abs_diff_eq(Mat4::IDENTITY, 1e-6));
        rig.palette_mat4(0, &mut out);
        assert!(out[0].abs_diff_eq(Mat4::IDENTITY, 1e-6));
    }

    #[test]
    fn the_fast_palette_equals_the_mat4_definition_within_rounding() {
        // Frames from the start to one whose swing arguments reach about 2600 radians (far
        // past any bench run), placed as a crowd's instance would be.
        for frame in [0, 1, 7, 100, 1234, 24_000] {
            for place in [Vec3::ZERO, Vec3::new(7.5, 0.0, -12.25)] {
                let (rotation, translation) = worst_against_definition(1024, frame, place);
                assert!(
                    rotation <= 1.0 && translation <= 1.0,
                    "frame {frame}: {rotation} and {translation} of the allowed difference"
                );
            }
        }
    }

    #[test]
    fn past_the_fast_sine_s_range_the_palette_still_follows_the_definition() {
        // t = 700000 * pi / 30 is beyond FAST_SINE_LIMIT: the sines come from f32::sin.
        assert!(frame_angle(700_000) > FAST_SINE_LIMIT);
        let (rotation, translation) = worst_against_definition(64, 700_000, Vec3::ZERO);
        assert!(rotation <= 1.0 && translation <= 1.0);
    }

    #[test]
    fn the_sines_are_within_an_ulp_of_f64_sines() {
        // The exact value's f64 sine, rounded once, is within half an ulp of it; allow one.
        for i in 0..20_000 {
            let x = i as f32 * 0.1309 - 100.0;
            let exact = f64::from(x).sin() as f32;
            let ulp = f32::from_bits(exact.abs().to_bits() + 1) - exact.abs();
            assert!((sin_f32(x) - exact).abs() <= ulp, "sin({x})");
            let a = SWING * exact;
            let (s, c) = small_sin_cos(a);
            let near = |fast: f32, exact: f64| {
                let exact = exact as f32;
                (fast - exact).abs() <= f32::from_bits(exact.abs().to_bits() + 1) - exact.abs()
            };
            assert!(near(s, f64::from(a).sin()), "sin({a})");
            assert!(near(c, f64::from(a).cos()), "cos({a})");
        }
    }
}
