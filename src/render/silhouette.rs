//! The character's skin at frames sampled over its clip, and how much of a 3/4 view it fills:
//! what the camera framing (`render::framing`) is computed from (docs/architecture.md,
//! "Camera framing").

use glam::{DMat4, DVec3};

use super::camera::{FOV_Y, ViewAxes};
use crate::character::Character;

/// At most this many frames of a clip are skinned to frame it, spread evenly over the clip
/// (first and last included): enough to catch its extremes, cheap for any clip length.
const SAMPLED_FRAMES: usize = 64;

/// One sampled frame: where the root is and where the skin is.
pub struct SampledFrame {
    pub root: DVec3,
    /// The skinned vertices (CPU LBS of the same palette the GPU gets) and the joints.
    pub points: Vec<DVec3>,
}

/// The sampled frames of a clip.
pub struct Silhouettes {
    pub frames: Vec<SampledFrame>,
}

impl Silhouettes {
    /// Skins up to `SAMPLED_FRAMES` captured frames of `character`'s selected range. Depends
    /// only on the clip and the range, never on which frames a run renders. Frames whose root
    /// lies far off the rest of the path (docs/formats.md, "Plausibility") are left out, so one
    /// bad frame cannot reframe the whole clip; loading the character warned of them.
    pub fn sample(character: &Character) -> Silhouettes {
        let motion = &character.motion;
        let (_, outliers) = character.rig.robust_joint_bounds(motion, &character.root);
        let kept: Vec<usize> = (0..motion.len())
            .filter(|i| outliers.binary_search(i).is_err())
            .collect();
        let n = kept.len();
        let count = n.min(SAMPLED_FRAMES);
        let mut local = motion.new_local_pose();
        let mut pose = character.rig.new_pose();
        let mut palette = vec![DMat4::IDENTITY; character.rig.len()];
        let frames = (0..count)
            .map(|k| {
                let i = kept[if count > 1 {
                    k * (n - 1) / (count - 1)
                } else {
                    0
                }];
                motion.frame(i, &mut local);
                character.rig.pose(&local, &character.root, &mut pose);
                character.rig.skinning_matrices(&pose, &mut palette);
                let skinned = character.skin_cpu(&palette);
                // Only the vertices the triangles use are drawn.
                let mut points: Vec<DVec3> = character
                    .obj
                    .vertices
                    .iter()
                    .map(|v| skinned[v.position_index as usize])
                    .collect();
                points.extend_from_slice(&pose.ends);
                SampledFrame {
                    root: pose.ends.first().copied().unwrap_or(DVec3::ZERO),
                    points,
                }
            })
            .collect();
        Silhouettes { frames }
    }

    /// The same frames with the root's horizontal position subtracted: the character as the
    /// follow camera sees it.
    pub fn around_root(&self) -> Silhouettes {
        Silhouettes {
            frames: self
                .frames
                .iter()
                .map(|f| {
                    let shift = DVec3::new(f.root.x, 0.0, f.root.z);
                    SampledFrame {
                        root: f.root - shift,
                        points: f.points.iter().map(|p| *p - shift).collect(),
                    }
                })
                .collect(),
        }
    }

    /// Every point of every sampled frame.
    pub fn all_points(&self) -> impl Iterator<Item = DVec3> + '_ {
        self.frames.iter().flat_map(|f| f.points.iter().copied())
    }

    /// The horizontal extent of the root's path: the diagonal of the box around the sampled
    /// root positions in x and z.
    pub fn root_path_span(&self) -> f64 {
        let (mut min, mut max) = (DVec3::INFINITY, DVec3::NEG_INFINITY);
        for f in &self.frames {
            min = min.min(f.root);
            max = max.max(f.root);
        }
        if self.frames.is_empty() {
            return 0.0;
        }
        (max - min).with_y(0.0).length()
    }

    /// The character's height: the median over the sampled frames of its vertical extent.
    pub fn body_height(&self) -> f64 {
        median(self.frames.iter().map(|f| {
            let (lo, hi) = f
                .points
                .iter()
                .fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), p| {
                    (lo.min(p.y), hi.max(p.y))
                });
            (hi - lo).max(0.0)
        }))
        .unwrap_or(0.0)
    }
}

/// A 3/4 view: the eye at `target + back * distance`, looking at `target`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct View {
    pub target: DVec3,
    pub distance: f64,
}

/// How much of a frame's height the character fills in a view, and where it sits.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Coverage {
    /// The fraction of the frame's rows between the skin's lowest and highest point, clipped to
    /// the frame.
    pub fill: f64,
    /// The centre of the skin's projected extent, in normalized device coordinates (x right,
    /// y up, -1..1).
    pub centre: (f64, f64),
}

/// The 3/4 perspective at an aspect ratio: projects points and fits views.
#[derive(Clone, Copy, Debug)]
pub struct Lens {
    right: DVec3,
    up: DVec3,
    back: DVec3,
    tan_x: f64,
    tan_y: f64,
}

impl Lens {
    pub fn three_quarter(aspect: f64) -> Lens {
        let axes = ViewAxes::three_quarter();
        let tan_y = (f64::from(FOV_Y) * 0.5).tan();
        Lens {
            right: axes.right.as_dvec3(),
            up: axes.up.as_dvec3(),
            back: axes.back.as_dvec3(),
            tan_x: tan_y * aspect,
            tan_y,
        }
    }

    /// `p` in normalized device coordinates (x right, y up), or `None` at or behind the eye.
    pub fn project(&self, view: View, p: DVec3) -> Option<(f64, f64)> {
        let v = p - view.target;
        let depth = view.distance - v.dot(self.back);
        (depth > 1e-9).then(|| {
            (
                v.dot(self.right) / (depth * self.tan_x),
                v.dot(self.up) / (depth * self.tan_y),
            )
        })
    }

    /// The smallest distance from `target` at which every point falls inside the field of
    /// view: for a point at view-space offset (x, y, z) from the target,
    /// `d >= z + |x| / tan(fov_x / 2)` and `d >= z + |y| / tan(fov_y / 2)`.
    pub fn fit_distance(&self, target: DVec3, points: impl Iterator<Item = DVec3>) -> f64 {
        points.fold(0.0, |d: f64, p| {
            let v = p - target;
            let (x, y, z) = (v.dot(self.right), v.dot(self.up), v.dot(self.back));
            d.max(z + x.abs() / self.tan_x)
                .max(z + y.abs() / self.tan_y)
        })
    }

    /// The projected extent of `points` seen from `view`: how much of the height it fills and
    /// its centre; `None` when no point is in front of the eye.
    pub fn coverage(&self, view: View, points: &[DVec3]) -> Option<Coverage> {
        let mut extent: Option<[f64; 4]> = None;
        for (x, y) in points.iter().filter_map(|p| self.project(view, *p)) {
            let e = extent.get_or_insert([x, x, y, y]);
            *e = [e[0].min(x), e[1].max(x), e[2].min(y), e[3].max(y)];
        }
        extent.map(|[x0, x1, y0, y1]| Coverage {
            fill: ((y1.min(1.0) - y0.max(-1.0)) * 0.5).max(0.0),
            centre: ((x0 + x1) * 0.5, (y0 + y1) * 0.5),
        })
    }

    /// The view's target moved within the image plane by `(dx, dy)` in normalized device
    /// coordinates at the target's depth.
    pub fn shifted(&self, view: View, (dx, dy): (f64, f64)) -> View {
        View {
            target: view.target
                + self.right * (dx * self.tan_x * view.distance)
                + self.up * (dy * self.tan_y * view.distance),
            ..view
        }
    }

    /// Per sampled frame, the character's coverage seen from `view`.
    pub fn coverages(&self, view: View, silhouettes: &Silhouettes) -> Vec<Coverage> {
        silhouettes
            .frames
            .iter()
            .filter_map(|f| self.coverage(view, &f.points))
            .collect()
    }
}

/// The median of `values`: the upper of the middle two for an even count, `None` for none.
/// The crate's one median: the framing's, the viewer's HUD and closing summary, and `bench`'s
/// (`profiling::measure::Stats`) all take it, so their figures mean the same thing.
pub fn median(values: impl IntoIterator<Item = f64>) -> Option<f64> {
    let mut sorted: Vec<f64> = values.into_iter().collect();
    sorted.sort_by(f64::total_cmp);
    sorted.get(sorted.len() / 2).copied()
}

#[cfg(test)]
mod tests {
    use super::median;

    #[test]
    fn the_median_is_the_middle_value_and_the_upper_middle_of_an_even_count() {
        assert_eq!(median([3.0, 1.0, 2.0]), Some(2.0));
        assert_eq!(median([4.0, 1.0, 3.0, 2.0]), Some(3.0));
        assert_eq!(median([]), None);
    }
}
