//! The clap argument groups several subcommands share: the character's input files and
//! animation choices (`render`, `skin`), what the frames show (`render`, `demo`), the retarget
//! and root-motion modes (`pose` too), the skinning method and the upload strategy names.
//! Argument parsing only: loading lives in `character.rs`, so every command reaches these
//! groups without reaching another command.

use std::path::{Path, PathBuf};

use marionette::character::{Character, CharacterSpec};
use marionette::fit::orient::{Axis, Up};
use marionette::gpu::palette::UploadStrategy;
use marionette::render::animation::FrameLook;
use marionette::render::gltf_character::GltfCharacter;
use marionette::render::overlay::Overlay;
use marionette::render::upload::{Skinning, UploadPath};
use marionette::render::views::{View, gltf_view_colors, view_colors, view_legend};
use marionette::rig::{FrameRange, Retarget, RootMotion, Timing};

use super::capture::BvhArgs;

/// How errors name the rig files that `render` and `skin` compute when they are not given.
pub const RIGGED_SKELETON: &str = "skeleton.out (fitted by marionette)";
pub const RIGGED_ATTACHMENT: &str = "attachment.out (computed by marionette)";
pub const RIGGED_JOINT_MAP: &str = "joint_names.txt (written by marionette)";

/// The inputs and animation choices `render` and `skin` share, once checked: a mesh, and a
/// capture (--asf and --amc, or --bvh). What [`ViewFiles::character_args`] (the command line)
/// and `batch` (a manifest's job) build.
#[derive(Clone)]
pub struct CharacterArgs {
    /// The mesh (OBJ): `files.mesh`, given.
    pub mesh: PathBuf,
    pub files: ViewFiles,
}

/// `render`'s inputs, each optional: all five files give that character, none the built-in
/// demo character (`view`) or the `--gltf` file (`skin`); clap cannot make `CharacterArgs`'
/// required files optional as a group.
#[derive(clap::Args, Clone)]
pub struct ViewFiles {
    /// The mesh (OBJ); with --weights, --rig, --asf and --amc. None of the five: the demo.
    #[arg(long, value_name = "M.obj")]
    pub mesh: Option<PathBuf>,
    /// The bone weights (attachment.out, from `marionette rig` or Pinocchio); with --rig.
    /// Without --rig and --weights the mesh is rigged first, as `marionette rig` would.
    #[arg(long, value_name = "attachment.out", requires = "rig")]
    pub weights: Option<PathBuf>,
    /// The skeleton fitted into the mesh (skeleton.out, from `marionette rig` or Pinocchio);
    /// with --weights.
    #[arg(long, value_name = "skeleton.out", requires = "weights")]
    pub rig: Option<PathBuf>,
    /// The ASF skeleton.
    #[arg(long, value_name = "S.asf")]
    pub asf: Option<PathBuf>,
    /// The AMC motion.
    #[arg(long, value_name = "M.amc")]
    pub amc: Option<PathBuf>,
    /// Which ASF bone ends at each fitted joint (joint_names.txt format); inferred when absent.
    #[arg(long, value_name = "FILE")]
    pub joint_map: Option<PathBuf>,
    /// The mesh axis that points up: x, y, z, -x, -y or -z (many exports are Z-up, and `rig
    /// --up` fits them so). The mesh and its rig are turned so that axis becomes the capture's
    /// +Y; `skin` writes its OBJ back in the mesh's own axes.
    #[arg(
        long,
        value_name = "AXIS",
        allow_hyphen_values = true,
        default_value = "y"
    )]
    pub up: Up,
    /// The mesh axis the character faces, across --up (`rig --front`): the mesh and its rig
    /// are turned so that it becomes the capture's +Z.
    #[arg(long, value_name = "AXIS", allow_hyphen_values = true)]
    pub front: Option<Axis>,
    #[command(flatten)]
    pub cross: super::retarget_args::RetargetArgs,
    #[command(flatten)]
    pub bvh: BvhArgs,
    #[command(flatten)]
    pub motion: MotionArgs,
}

/// `render`'s and `skin`'s inputs: a character's files, or a glTF character in their place.
#[derive(clap::Args, Clone)]
pub struct CharacterSource {
    /// The OBJ/rig/ASF/AMC inputs, or none of them with --gltf.
    #[command(flatten)]
    pub files: ViewFiles,
    #[command(flatten)]
    pub gltf: GltfArgs,
}

/// Which of a `CharacterSource`'s inputs were given.
pub enum Source<'a> {
    Files(Box<CharacterArgs>),
    Gltf(&'a Path),
    /// `--gltf` with `--asf`/`--amc` or `--bvh`: the capture drives the file's skin
    /// (docs/gltf.md, "Driven by a capture").
    GltfCapture(&'a Path),
}

impl CharacterSource {
    /// The character's files or the glTF file; both is an error naming `replaced` (the flags
    /// --gltf takes the place of), neither an error naming what to give.
    pub fn source(&self, replaced: &str) -> anyhow::Result<Source<'_>> {
        let files = &self.files;
        if let Some(path) = &self.gltf.gltf
            && (files.up != Up::Y || files.front.is_some())
        {
            anyhow::bail!(
                "--up/--front: {} is a glTF file, which stands +Y up and faces +Z by the glTF specification (docs/gltf.md); leave them out",
                path.display()
            );
        }
        let capture = files.asf.is_some() || files.amc.is_some() || files.bvh.bvh.is_some();
        if let Some(path) = &self.gltf.gltf
            && capture
            && files.mesh.is_none()
        {
            return self.gltf_capture(path);
        }
        match (self.files.character_args()?, &self.gltf.gltf) {
            (Some(files), None) => Ok(Source::Files(Box::new(files))),
            (None, Some(path)) => {
                self.files.refuse_with_gltf()?;
                Ok(Source::Gltf(path))
            }
            (Some(_), Some(_)) => {
                anyhow::bail!("--gltf takes the place of {replaced}; give one or the other")
            }
            (None, None) => anyhow::bail!("give --mesh, --asf and --amc (or --gltf FILE)"),
        }
    }
}

impl CharacterSource {
    /// `--gltf` driven by a capture: the rig files and `--retarget` mean nothing there (the
    /// skin is the rig, and it is always driven by the clip's global rotations), and
    /// `--animation` would pick one of the file's clips, which the capture replaces.
    fn gltf_capture<'a>(&self, path: &'a Path) -> anyhow::Result<Source<'a>> {
        let files = &self.files;
        let given = [
            ("--rig", files.rig.is_some()),
            ("--weights", files.weights.is_some()),
            ("--animation", self.gltf.animation.is_some()),
            (
                "--retarget",
                files.motion.retarget != RetargetArg::default(),
            ),
        ];
        let given: Vec<&str> = given.iter().filter(|(_, g)| *g).map(|(f, _)| *f).collect();
        if !given.is_empty() {
            anyhow::bail!(
                "{}: a capture (--asf/--amc or --bvh) drives the skin of {} by each matched joint's global rotation (docs/math.md §11.7), in place of its own clips and of a fitted rig: leave out {}",
                given.join(", "),
                path.display(),
                given.join(", ")
            );
        }
        if files.bvh.bvh.is_none() && (files.asf.is_none() || files.amc.is_none()) {
            anyhow::bail!(
                "driving {} by a capture needs --asf and --amc (or --bvh); missing {}",
                path.display(),
                if files.asf.is_none() {
                    "--asf"
                } else {
                    "--amc"
                }
            );
        }
        Ok(Source::GltfCapture(path))
    }
}

impl ViewFiles {
    /// The flags that drive a capture on a fitted rig mean nothing to a glTF character, which
    /// plays its own clip: given with --gltf they are an error, not silently dropped. (A flag
    /// given at its default value cannot be told from one left out, and passes.)
    pub fn refuse_with_gltf(&self) -> anyhow::Result<()> {
        let motion = &self.motion;
        let given = [
            ("--joint-map", self.joint_map.is_some()),
            ("--bvh-scale", self.bvh.bvh_scale.is_some()),
            ("--source-fps", motion.source_fps.is_some()),
            ("--retarget", motion.retarget != RetargetArg::default()),
            (
                "--root-motion",
                motion.root_motion != RootMotionArg::default(),
            ),
        ];
        let given: Vec<&str> = given.iter().filter(|(_, g)| *g).map(|(f, _)| *f).collect();
        if !given.is_empty() {
            anyhow::bail!(
                "{} {} a capture (ASF/AMC or BVH) on a fitted rig; a --gltf character plays its own clip at --fps unless --asf/--amc (or --bvh) drive its skin (docs/gltf.md, \"Driven by a capture\"): leave {} out or name the capture",
                given.join(", "),
                if given.len() == 1 { "drives" } else { "drive" },
                if given.len() == 1 { "it" } else { "them" }
            );
        }
        Ok(())
    }

    /// `render`'s inputs when all five files are named, `None` when none is; some but not all
    /// is an error naming the missing ones.
    pub fn character_args(&self) -> anyhow::Result<Option<CharacterArgs>> {
        // The rig files are optional, as for `render`: without them the mesh is rigged first.
        // A BVH holds the skeleton and the motion: it stands for --asf and --amc.
        let files = if self.bvh.bvh.is_some() {
            vec![("--mesh", &self.mesh), ("--bvh", &self.bvh.bvh)]
        } else {
            vec![
                ("--mesh", &self.mesh),
                ("--asf", &self.asf),
                ("--amc", &self.amc),
            ]
        };
        let missing: Vec<&str> = files
            .iter()
            .filter(|(_, f)| f.is_none())
            .map(|(name, _)| *name)
            .collect();
        if missing.len() == files.len() && self.rig.is_none() && self.weights.is_none() {
            return Ok(None);
        }
        if !missing.is_empty() {
            anyhow::bail!(
                "a character needs --mesh, and --asf and --amc or --bvh; missing {} (or name no file for the demo character)",
                missing.join(", ")
            );
        }
        Ok(Some(CharacterArgs {
            mesh: self.mesh.clone().unwrap_or_default(),
            files: self.clone(),
        }))
    }
}

/// `--gltf` and `--animation`: a glTF 2.0 character with its own clips, in place of the
/// OBJ/rig/weights/ASF/AMC inputs (docs/gltf.md, "Import").
#[derive(clap::Args, Clone, Debug, Default)]
pub struct GltfArgs {
    /// A glTF 2.0 character (.glb, or .gltf with its buffers beside it), in place of --mesh,
    /// --rig, --weights, --asf and --amc.
    #[arg(long, value_name = "FILE.glb")]
    pub gltf: Option<PathBuf>,
    /// The glTF clip to play, by name or index (`marionette inspect --gltf FILE` lists them);
    /// the first by default.
    #[arg(long, value_name = "NAME|INDEX", requires = "gltf")]
    pub animation: Option<String>,
}

/// How a capture drives a fitted skeleton and which of its frames play: the flags `render`,
/// `skin`, `view` and `export-gltf` share after their files.
#[derive(clap::Args, Clone, Debug)]
pub struct MotionArgs {
    /// seed: the fitted rest pose with the capture's local rotations; absolute: the capture's
    /// absolute bone orientations; auto: seed when the bones turn at most 15° between the two
    /// rest poses, absolute otherwise.
    #[arg(long, value_enum, default_value_t)]
    pub retarget: RetargetArg,
    /// full: the root travels as captured; in-place: x and z stay put.
    #[arg(long, value_enum, default_value_t)]
    pub root_motion: RootMotionArg,
    /// AMC frame numbers A..B (half-open), A.. or ..B.
    #[arg(long, value_name = "A..B")]
    pub frames: Option<FrameRange>,
    /// Output frames per second.
    #[arg(long, default_value_t = 30.0)]
    pub fps: f64,
    /// Frames per second of the capture (default: a BVH's Frame Time; 120 for an AMC, CMU's
    /// rate, since AMC files do not say).
    #[arg(long)]
    pub source_fps: Option<f64>,
}

impl CharacterArgs {
    /// Every input file, for refusing an output that would overwrite one.
    pub fn paths(&self) -> Vec<&std::path::Path> {
        let mut paths = vec![self.mesh.as_path()];
        paths.extend(self.files.asf.as_deref());
        paths.extend(self.files.amc.as_deref());
        paths.extend(self.files.bvh.bvh.as_deref());
        paths.extend(self.files.weights.as_deref());
        paths.extend(self.files.rig.as_deref());
        paths.extend(self.files.joint_map.as_deref());
        paths
    }
}

/// `--view` and `--bone`: what the mesh is coloured by.
#[derive(clap::Args, Clone, Debug, Default)]
pub struct ViewArgs {
    /// shaded (clay), dominant (the bone with the largest weight), weights (one bone's weight,
    /// with --bone) or truncation (the weight mass the 4-largest rule drops).
    #[arg(long, value_enum, default_value_t)]
    pub view: ViewArg,
    /// The bone whose weight `--view weights` shows (an ASF bone name, e.g. lfemur).
    #[arg(long, value_name = "NAME")]
    pub bone: Option<String>,
}

#[derive(clap::ValueEnum, Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum ViewArg {
    #[default]
    Shaded,
    Dominant,
    Weights,
    Truncation,
}

impl ViewArgs {
    pub fn view(&self) -> anyhow::Result<View> {
        Ok(match (self.view, &self.bone) {
            (ViewArg::Weights, Some(bone)) => View::Weights(bone.clone()),
            (ViewArg::Weights, None) => anyhow::bail!("--view weights needs --bone NAME"),
            (_, Some(_)) => anyhow::bail!("--bone goes with --view weights"),
            (ViewArg::Shaded, None) => View::Shaded,
            (ViewArg::Dominant, None) => View::Dominant,
            (ViewArg::Truncation, None) => View::Truncation,
        })
    }
}

/// `--overlay`: what is drawn over the shaded mesh.
#[derive(clap::ValueEnum, Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum OverlayArg {
    #[default]
    None,
    Skeleton,
    SkeletonDepth,
}

impl OverlayArg {
    pub fn overlay(self) -> Overlay {
        match self {
            OverlayArg::None => Overlay::None,
            OverlayArg::Skeleton => Overlay::Skeleton,
            OverlayArg::SkeletonDepth => Overlay::SkeletonDepth,
        }
    }
}

impl CharacterArgs {
    /// The capture's files named for messages: the ASF and AMC, or the BVH for both.
    pub fn capture_paths(&self) -> (PathBuf, PathBuf) {
        match (&self.files.bvh.bvh, &self.files.asf, &self.files.amc) {
            (Some(bvh), _, _) => (bvh.clone(), bvh.clone()),
            (None, asf, amc) => (
                asf.clone().unwrap_or_default(),
                amc.clone().unwrap_or_default(),
            ),
        }
    }

    /// The character's inputs and choices; `source_fps` is the capture's rate
    /// ([`super::capture::Capture::source_fps`]).
    pub fn spec(&self, source_fps: f64) -> anyhow::Result<CharacterSpec> {
        let (asf, amc) = self.capture_paths();
        Ok(CharacterSpec {
            mesh: self.mesh.clone(),
            // Without the files, these name what the fit computes in their place.
            weights: self
                .files
                .weights
                .clone()
                .unwrap_or_else(|| PathBuf::from(RIGGED_ATTACHMENT)),
            rig: self
                .files
                .rig
                .clone()
                .unwrap_or_else(|| PathBuf::from(RIGGED_SKELETON)),
            asf,
            amc,
            joint_map: self.files.joint_map.clone(),
            retarget: self.files.motion.retarget.retarget(),
            root_motion: self.files.motion.root_motion.root_motion(),
            frames: self.files.motion.frames.unwrap_or(FrameRange::ALL),
            timing: Timing::new(source_fps, self.files.motion.fps)?,
            up: self
                .files
                .up
                .facing_opt(self.files.front)
                .map_err(anyhow::Error::msg)?,
        })
    }
}

/// `--retarget`.
#[derive(clap::ValueEnum, Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum RetargetArg {
    /// seed when the fitted skeleton's bones turn at most 15° from the capture's rest pose
    /// (where the two agree closely), absolute otherwise; says which on stderr.
    #[default]
    Auto,
    /// Take each bone's direction and length from the fitted skeleton; keep the local rotations.
    Seed,
    /// Reproduce the capture's absolute bone orientations with the fitted lengths.
    Absolute,
}

/// `--root-motion`.
#[derive(clap::ValueEnum, Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum RootMotionArg {
    /// The root travels as in the capture (scaled to the mesh).
    #[default]
    Full,
    /// x and z stay where the mesh stands.
    InPlace,
}

impl RetargetArg {
    pub fn retarget(self) -> Retarget {
        match self {
            RetargetArg::Auto => Retarget::Auto,
            RetargetArg::Seed => Retarget::Seed,
            RetargetArg::Absolute => Retarget::Absolute,
        }
    }
}

impl RootMotionArg {
    pub fn root_motion(self) -> RootMotion {
        match self {
            RootMotionArg::Full => RootMotion::Full,
            RootMotionArg::InPlace => RootMotion::InPlace,
        }
    }
}

/// `--skinning`.
#[derive(clap::ValueEnum, Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum SkinningArg {
    #[default]
    Lbs,
    Dqs,
}

impl SkinningArg {
    /// The CPU/GPU skinning method.
    pub fn method(self) -> Skinning {
        match self {
            SkinningArg::Lbs => Skinning::Lbs,
            SkinningArg::Dqs => Skinning::Dqs,
        }
    }
}

/// What the frames show, shared by `render`, `demo` and `view`: `--view`, `--bone`,
/// `--overlay`, `--skinning`, `--compare` and `--shadows`.
#[derive(clap::Args, Clone, Debug, Default)]
pub struct LookArgs {
    #[command(flatten)]
    pub view: ViewArgs,
    /// Draw over the mesh: none, skeleton (bones as lines and joints as discs, seen through
    /// the body) or skeleton-depth (the same, hidden where the mesh is in front).
    #[arg(long, value_enum, default_value_t)]
    pub overlay: OverlayArg,
    /// lbs: linear blend skinning; dqs: dual quaternion skinning (keeps volume under twist).
    #[arg(long, value_enum, default_value_t)]
    pub skinning: SkinningArg,
    /// Two skinnings side by side in one image, same frame and camera, e.g. lbs,dqs (each
    /// panel has the --size; the image is twice as wide).
    #[arg(long, value_name = "A,B", value_parser = parse_compare, conflicts_with = "skinning")]
    pub compare: Option<Compare>,
    /// on: the key light casts the character's shadow on itself and on the ground (a shadow
    /// map drawn before each frame); off: no shadow pass, the frames of earlier releases.
    #[arg(long, value_enum, default_value_t)]
    pub shadows: ShadowsArg,
}

/// `--shadows`.
#[derive(clap::ValueEnum, Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum ShadowsArg {
    #[default]
    On,
    Off,
}

/// `--compare A,B`: the skinning of the left and of the right panel.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Compare(pub [SkinningArg; 2]);

/// Parses `lbs,dqs` or `dqs,lbs`.
pub fn parse_compare(text: &str) -> Result<Compare, String> {
    let parse = |name: &str| {
        <SkinningArg as clap::ValueEnum>::from_str(name.trim(), false)
            .map_err(|_| format!("expected lbs or dqs, found {:?}", name.trim()))
    };
    let Some((a, b)) = text.split_once(',') else {
        return Err(format!(
            "expected two skinnings separated by a comma (lbs,dqs), found {text:?}"
        ));
    };
    let pair = [parse(a)?, parse(b)?];
    if pair[0] == pair[1] {
        return Err(format!(
            "expected two different skinnings (lbs,dqs), found {text:?}"
        ));
    }
    Ok(Compare(pair))
}

impl SkinningArg {
    fn label(self) -> &'static str {
        match self {
            SkinningArg::Lbs => "LBS",
            SkinningArg::Dqs => "DQS",
        }
    }
}

/// The command-line spelling clap gives `value` (e.g. `skeleton-depth`).
fn value_name(value: impl clap::ValueEnum) -> String {
    value
        .to_possible_value()
        .map(|v| v.get_name().to_string())
        .unwrap_or_default()
}

impl LookArgs {
    /// Colours `character` for the view and returns the frames' look, with the animation
    /// uploaded by `upload` (`render --upload`).
    pub fn apply(
        &self,
        character: &mut Character,
        upload: UploadPath,
    ) -> anyhow::Result<FrameLook> {
        let view = self.view.view()?;
        character.colors = view_colors(character, &view)?;
        let (skinning, compare) = match self.compare {
            None => (self.skinning.method(), None),
            Some(Compare([left, right])) => {
                if upload != UploadPath::Palette(UploadStrategy::UboDynamic) {
                    anyhow::bail!(
                        "--compare draws matrices with ubo-dynamic and dual quaternions with ubo-dualquat; it does not combine with --upload {upload}"
                    );
                }
                (
                    left.method(),
                    Some((
                        right.method(),
                        [left.label().to_string(), right.label().to_string()],
                    )),
                )
            }
        };
        // Dual quaternions have their own palette, which travels one way: refuse any other
        // before the renderer would (and before any GPU work).
        upload.palette(skinning).map_err(anyhow::Error::msg)?;
        Ok(FrameLook {
            upload,
            skinning,
            compare,
            overlay: self.overlay.overlay(),
            legend: view_legend(&view),
            shadows: self.shadows == ShadowsArg::On,
        })
    }

    /// The look of a glTF character: the shaded view (its materials' base colours) or the
    /// truncation view (which colours `character`), with `--shadows` and an upload strategy;
    /// the other weight views, the overlay and `--compare` read an OBJ character's rig and are
    /// refused.
    pub fn apply_gltf(
        &self,
        character: &mut GltfCharacter,
        upload: UploadPath,
    ) -> anyhow::Result<FrameLook> {
        let view = self.view.view()?;
        if let Some(colors) = gltf_view_colors(&character.figure, &view)? {
            character.show_view_colors(colors);
        }
        if self.overlay != OverlayArg::None || self.compare.is_some() {
            anyhow::bail!("--overlay and --compare are not done for glTF characters yet");
        }
        let skinning = self.skinning.method();
        if skinning != Skinning::Lbs {
            anyhow::bail!("--gltf skins with LBS (glTF's skinning); leave out --skinning");
        }
        upload.palette(skinning).map_err(anyhow::Error::msg)?;
        Ok(FrameLook {
            upload,
            skinning,
            compare: None,
            overlay: Overlay::None,
            legend: view_legend(&view),
            shadows: self.shadows == ShadowsArg::On,
        })
    }

    /// The command-line flags that give this look (empty for the defaults).
    pub fn flags(&self) -> Vec<String> {
        let mut flags = Vec::new();
        let mut push = |flag: &str, value: &str| {
            flags.push(flag.to_string());
            flags.push(value.to_string());
        };
        // Defaults are left out, so the default look adds nothing.
        if self.view.view != ViewArg::default() {
            push("--view", &value_name(self.view.view));
        }
        if let Some(bone) = &self.view.bone {
            push("--bone", bone);
        }
        if self.overlay != OverlayArg::default() {
            push("--overlay", &value_name(self.overlay));
        }
        if self.skinning != SkinningArg::default() {
            push("--skinning", &value_name(self.skinning));
        }
        if let Some(Compare([a, b])) = self.compare {
            push("--compare", &format!("{},{}", value_name(a), value_name(b)));
        }
        if self.shadows != ShadowsArg::default() {
            push("--shadows", &value_name(self.shadows));
        }
        flags
    }
}

/// Parses an upload path name (`ubo-dynamic`, ..., `cpu-skinning`).
pub fn parse_upload(text: &str) -> Result<UploadPath, String> {
    UploadPath::parse_name(text)
}
