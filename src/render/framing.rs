//! The framing of a character: where the camera stands and what the ground covers, chosen once
//! from the clip (docs/architecture.md, "Camera framing"). It is a pure function of the
//! character and its selected frames: no clock, and nothing depends on which frames a run
//! renders or in what order, so frames stay reproducible. The light's fit for the shadow map
//! (`render::light`) is chosen here too, from the same character.

use glam::{DVec3, Vec3};

use crate::rig::Bounds;

use super::camera::Camera;
use super::light::LightFit;
use super::silhouette::{Lens, Silhouettes, View, median};
use super::skinned::GroundPush;
use crate::character::Character;

/// How the camera moves.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum CameraMode {
    /// Placed once, so that the whole clip, the root's path included, stays in view.
    Fixed,
    /// Tracks the root horizontally, close enough that the character fills [`FOLLOW_FILL`] of
    /// the frame's height.
    Follow,
}

impl CameraMode {
    /// The `--camera` spelling.
    pub fn name(self) -> &'static str {
        match self {
            CameraMode::Fixed => "fixed",
            CameraMode::Follow => "follow",
        }
    }
}

/// The share of the frame's height the follow camera gives the character, over the median
/// sampled frame.
pub const FOLLOW_FILL: f64 = 0.70;

/// The default camera is fixed when, framed whole, the character fills at least this share of
/// the frame's height over the median sampled frame; `follow` otherwise.
pub const FIXED_MIN_FILL: f64 = 0.45;

/// Room around the framed clip: the fixed camera stands 6% further than the tightest fit.
const MARGIN: f64 = 1.06;

/// Rounds of re-centring (and, following, re-scaling) a view: each is a projection of the
/// sampled points; the view moves by well under a pixel after a handful.
const REFINEMENTS: usize = 8;

/// The view of every point of `silhouettes`: centred on their projection, at the smallest
/// distance that holds them all, plus the margin.
fn whole_view(lens: &Lens, silhouettes: &Silhouettes) -> View {
    let points: Vec<DVec3> = silhouettes.all_points().collect();
    let (min, max) = points
        .iter()
        .fold((DVec3::INFINITY, DVec3::NEG_INFINITY), |(lo, hi), p| {
            (lo.min(*p), hi.max(*p))
        });
    if points.is_empty() {
        return View {
            target: DVec3::ZERO,
            distance: 1.0,
        };
    }
    let mut view = View {
        target: (min + max) * 0.5,
        distance: 0.0,
    };
    for _ in 0..REFINEMENTS {
        view.distance = lens.fit_distance(view.target, points.iter().copied()) * MARGIN;
        match lens.coverage(view, &points) {
            Some(coverage) => view = lens.shifted(view, coverage.centre),
            None => break,
        }
    }
    view.distance = (lens.fit_distance(view.target, points.iter().copied()) * MARGIN).max(1e-6);
    view
}

/// The fixed camera's view: the whole clip, but never closer than the follow camera would
/// stand. A clip that hardly moves (a single frame, a jump on the spot) would otherwise fill
/// the frame to its 6% margin, leaving no room for the HUD's legend or the floor around the
/// feet.
fn fixed_view(lens: &Lens, silhouettes: &Silhouettes) -> View {
    let mut view = whole_view(lens, silhouettes);
    for _ in 0..REFINEMENTS {
        let fill = median(lens.coverages(view, silhouettes).iter().map(|c| c.fill)).unwrap_or(0.0);
        if fill <= FOLLOW_FILL {
            break;
        }
        view.distance *= fill / FOLLOW_FILL;
    }
    view
}

/// The follow camera's view of the character around its root: centred on the median sampled
/// frame, at the distance where that frame fills `FOLLOW_FILL` of the height (the projected
/// height shrinks as the distance grows, so each round scales the distance by the ratio of the
/// fill found to the fill wanted).
fn follow_view(lens: &Lens, around_root: &Silhouettes) -> View {
    let mut view = whole_view(lens, around_root);
    for _ in 0..REFINEMENTS {
        let coverages = lens.coverages(view, around_root);
        if coverages.is_empty() {
            break;
        }
        let fill = median(coverages.iter().map(|c| c.fill)).unwrap_or(0.0);
        let centre = (
            median(coverages.iter().map(|c| c.centre.0)).unwrap_or(0.0),
            median(coverages.iter().map(|c| c.centre.1)).unwrap_or(0.0),
        );
        view = lens.shifted(view, centre);
        if fill > 0.0 {
            view.distance *= fill / FOLLOW_FILL;
        }
    }
    view
}

/// The default camera of a character at a frame size, and the figures behind the choice.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct CameraChoice {
    pub mode: CameraMode,
    /// The fill of the fixed camera framing the whole clip, over the median sampled frame.
    pub fixed_fill: f64,
    /// The horizontal extent of the root's path, in the mesh's units.
    pub path_span: f64,
    /// The character's height, in the mesh's units.
    pub body_height: f64,
}

impl CameraChoice {
    /// Fixed when the whole root path fits with the character filling at least
    /// [`FIXED_MIN_FILL`] of the height, follow otherwise.
    pub fn for_character(character: &Character, width: u32, height: u32) -> CameraChoice {
        let silhouettes = Silhouettes::sample(character);
        let lens = Lens::three_quarter(f64::from(width) / f64::from(height));
        let view = fixed_view(&lens, &silhouettes);
        let fixed_fill =
            median(lens.coverages(view, &silhouettes).iter().map(|c| c.fill)).unwrap_or(0.0);
        CameraChoice {
            mode: if fixed_fill >= FIXED_MIN_FILL {
                CameraMode::Fixed
            } else {
                CameraMode::Follow
            },
            fixed_fill,
            path_span: silhouettes.root_path_span(),
            body_height: silhouettes.body_height(),
        }
    }
}

/// The line a run prints when it chose the camera itself.
impl std::fmt::Display for CameraChoice {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        let heights = self.path_span / self.body_height.max(1e-9);
        let would = match self.mode {
            CameraMode::Fixed => "fills",
            CameraMode::Follow => "would fill",
        };
        write!(
            f,
            "camera: {} (the root path spans {:.2} units, {heights:.1} body heights; framed whole, the character {would} {:.0}% of the height; --camera fixed|follow chooses)",
            self.mode.name(),
            self.path_span,
            self.fixed_fill * 100.0
        )
    }
}

/// The framing of a character: the camera and the ground it stands on.
pub struct Framing {
    pub camera: Camera,
    pub ground: GroundPush,
    /// The light's view of each frame, for the shadow map (docs/architecture.md, "Shadows").
    pub light: LightFit,
    aspect: f32,
    mode: CameraMode,
    /// Following: the camera's target, horizontally relative to the root, its height absolute.
    follow_target: Vec3,
}

impl Framing {
    /// Frames the character's clip from the 3/4 front view ([`CameraMode`] says how); the
    /// ground is a grid at the mapped floor, centred under the box of every joint over the
    /// clip and large enough to hold it.
    pub fn new(character: &Character, width: u32, height: u32, mode: CameraMode) -> Framing {
        Framing::from_samples(
            Silhouettes::sample(character),
            character.joint_bounds(),
            character.floor_height(),
            (width, height),
            mode,
        )
    }

    /// The same from the skin sampled over a clip, the box of its joints and its floor height:
    /// the framing of any character, whatever its animation comes from (a glTF clip too).
    pub fn from_samples(
        silhouettes: Silhouettes,
        joint_bounds: Bounds,
        floor: f64,
        (width, height): (u32, u32),
        mode: CameraMode,
    ) -> Framing {
        let aspect = width as f32 / height as f32;
        let lens = Lens::three_quarter(f64::from(aspect));
        let (view, framed) = match mode {
            CameraMode::Fixed => (fixed_view(&lens, &silhouettes), silhouettes),
            CameraMode::Follow => {
                let around_root = silhouettes.around_root();
                (follow_view(&lens, &around_root), around_root)
            }
        };
        let radius = framed
            .all_points()
            .map(|p| p.distance(view.target))
            .fold(1e-6, f64::max);
        let camera =
            Camera::three_quarter_at(view.target.as_vec3(), view.distance as f32, radius as f32);
        Framing {
            camera,
            ground: ground_under(&joint_bounds, floor),
            light: light_fit(&joint_bounds, floor),
            aspect,
            mode,
            follow_target: camera.target,
        }
    }

    /// The camera of a frame whose root is at `root`.
    pub fn camera_for(&self, root: DVec3) -> Camera {
        match self.mode {
            CameraMode::Fixed => self.camera,
            CameraMode::Follow => {
                let t = self.follow_target;
                let target = Vec3::new(root.x as f32 + t.x, t.y, root.z as f32 + t.z);
                self.camera.looking_at(target)
            }
        }
    }

    /// The ground of a frame whose root is at `root`: following, the grid quad moves with the
    /// root (its lines stay fixed in the world, so the motion over the floor still shows).
    pub fn ground_for(&self, root: DVec3) -> GroundPush {
        match self.mode {
            CameraMode::Fixed => self.ground,
            CameraMode::Follow => {
                let mut ground = self.ground;
                ground.center_floor_extent.x = root.x as f32;
                ground.center_floor_extent.z = root.z as f32;
                ground
            }
        }
    }

    pub fn aspect(&self) -> f32 {
        self.aspect
    }
}

/// The grid at the mapped floor, centred under the box of every joint over the clip (the floor
/// included, padded by a tenth of its height), reaching a body height beyond it.
fn ground_under(bounds: &Bounds, floor: f64) -> GroundPush {
    let floor = floor as f32;
    let (min, max) = if bounds.is_empty() {
        (DVec3::splat(-1.0), DVec3::splat(1.0))
    } else {
        (bounds.min, bounds.max)
    };
    let (mut min, mut max) = (min.as_vec3(), max.as_vec3());
    min.y = min.y.min(floor);
    let pad = Vec3::splat(0.1 * (max.y - min.y).max(1e-3));
    min -= pad;
    max += pad;
    let size = max - min;
    let height_span = size.y.max(1e-3);
    let center = (min + max) * 0.5;
    let extent = 0.5 * size.x.max(size.z).max(height_span) + height_span;
    GroundPush::new(center, floor, extent, grid_spacing(height_span))
}

/// The light's fit to the character: its height, the joints' box over the clip, and its floor.
fn light_fit(bounds: &Bounds, floor: f64) -> LightFit {
    let height = if bounds.is_empty() {
        1.0
    } else {
        bounds.max.y - bounds.min.y
    };
    LightFit::new(height as f32, floor as f32)
}

/// A grid line spacing of about a tenth of the body height, rounded to 1, 2 or 5 times a power of ten.
pub fn grid_spacing(body_height: f32) -> f32 {
    let raw = (body_height / 10.0).max(1e-6);
    let decade = 10f32.powf(raw.log10().floor());
    let mantissa = raw / decade;
    let nice = if mantissa < 1.5 {
        1.0
    } else if mantissa < 3.5 {
        2.0
    } else if mantissa < 7.5 {
        5.0
    } else {
        10.0
    };
    nice * decade
}
