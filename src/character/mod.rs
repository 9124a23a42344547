//! A rigged, animated character: the one place where formats, rig and skin come together
//! before anything reaches the GPU. Everything here is CPU work and runs before a Vulkan
//! context exists, so bad input fails fast with the formats' and rig's errors.
//!
//! `render`, `export`, `viewer`, `profiling` and the CLI all load a [`Character`]; only
//! `render` packs it into GPU vertices (`render::skinned::SkinnedMesh::of`).
//!
//! - [`animator`]: the per-frame evaluator (FK, then the skinning matrices);
//! - [`error`]: what can be wrong with the inputs.

pub mod animator;
pub mod error;

use std::path::{Path, PathBuf};

use glam::{DMat4, DVec3, Vec3};

use crate::fit::error::FitError;
use crate::fit::orient::Up;
use crate::fit::pieces::check_standing;
use crate::formats::Warning;
use crate::formats::amc::Amc;
use crate::formats::asf::Asf;
use crate::formats::obj::ObjMesh;
use crate::formats::pinocchio::{Attachment, FittedSkeleton, JointMap};
use crate::rig::plant::Feet;
use crate::rig::{
    FrameRange, JointMapping, Motion, Retarget, Rig, RootMotion, RootPlacement, Skeleton, Timing,
};
use crate::skin::influences::influences_for_row;
use crate::skin::{Influences, Skinning};

pub use animator::Animator;
pub use error::{CharacterError, CharacterResult};

/// The input files and the choices that turn them into an animation.
#[derive(Clone, Debug)]
pub struct CharacterSpec {
    pub mesh: PathBuf,
    pub weights: PathBuf,
    pub rig: PathBuf,
    pub asf: PathBuf,
    pub amc: PathBuf,
    pub joint_map: Option<PathBuf>,
    pub retarget: Retarget,
    pub root_motion: RootMotion,
    pub frames: FrameRange,
    pub timing: Timing,
    /// How the mesh stands (`--up`, `--front`): the mesh and its rig are turned so that its
    /// up becomes +Y and its front +Z, the capture's, when they are read (docs/rigging.md,
    /// "Orientation").
    pub up: Up,
}

impl CharacterSpec {
    /// The shared third-party data's rigged character walking (`../shared/data/README.md`):
    /// the sveta mesh with Pinocchio's `cmu02_nothumbs` rig and weights, CMU subject 02's
    /// skeleton and its 02_01 walk, every frame at the default timing, the joint map inferred.
    /// The tests and benchmarks that use real data all start from it.
    pub fn shared_walk(
        data: &std::path::Path,
        retarget: Retarget,
        root_motion: RootMotion,
    ) -> CharacterSpec {
        CharacterSpec {
            mesh: data.join("mesh/sveta.obj"),
            weights: data.join("pinocchio/cmu02_nothumbs/attachment.out"),
            rig: data.join("pinocchio/cmu02_nothumbs/skeleton.out"),
            asf: data.join("mocap/02.asf"),
            amc: data.join("mocap/02_01.amc"),
            joint_map: None,
            retarget,
            root_motion,
            frames: FrameRange::ALL,
            timing: Timing::default(),
            up: Up::Y,
        }
    }
}

/// Everything parsed, checked and prepared: ready to hand to the GPU and to animate.
pub struct Character {
    pub obj: ObjMesh,
    /// The weights as read (every column, before the 4-largest rule), for the weight views.
    pub attachment: Attachment,
    pub fitted: FittedSkeleton,
    pub rig: Rig,
    pub motion: Motion,
    pub root: RootPlacement,
    pub timing: Timing,
    /// Per GPU vertex (`obj.vertices`), its 4 influences in rig bone indices.
    pub influences: Vec<Influences>,
    /// Per GPU vertex, its albedo (linear RGBA8) for the weight views; empty draws every vertex
    /// in the house clay colour.
    pub colors: Vec<[u8; 4]>,
    pub warnings: Vec<Warning>,
    /// How the mesh file stands (`--up`, `--front`): `obj` and `fitted` are held turned to
    /// +Y up, facing +Z; [`Up::from_y_up`] turns a posed point back into the file's
    /// coordinates (`skin`).
    pub up: Up,
}

/// Parts that are already in memory (the built-in demo), in the same form as the files.
pub struct CharacterParts {
    pub obj: ObjMesh,
    pub attachment: Attachment,
    pub fitted: FittedSkeleton,
    pub asf: Asf,
    pub amc: Amc,
    pub joint_map: Option<(JointMap, PathBuf)>,
}

impl CharacterParts {
    /// The mesh and the fitted joints turned by the same proper rotation, so that the mesh
    /// stands +Y up and faces +Z, as the capture does (a Z-up mesh rigged with `rig --up z` keeps its rig in the file's
    /// own coordinates). Exact: each turn only swaps and negates coordinates.
    fn stood_up(mut self, up: Up) -> CharacterParts {
        if up == Up::Y {
            return self;
        }
        for p in &mut self.obj.positions {
            *p = up.to_y_up(*p);
        }
        for v in &mut self.obj.vertices {
            v.normal = up.to_y_up(v.normal);
        }
        for joint in &mut self.fitted.joints {
            joint.position = up.to_y_up(joint.position);
        }
        self
    }
}

/// A warning when the mesh, as `up` stands it, plainly lies along another axis than +Y: it
/// is drawn lying down, and the capture walks it along the floor on its back.
fn lying_down(obj: &ObjMesh, up: Up) -> Option<Warning> {
    let (lo, hi) = obj.positions.iter().fold(
        (DVec3::splat(f64::MAX), DVec3::splat(f64::MIN)),
        |(lo, hi), &p| (lo.min(p), hi.max(p)),
    );
    let Err(FitError::LyingDown { axis, height }) = check_standing(hi - lo) else {
        return None;
    };
    let turned = match up.flags() {
        flags if flags.is_empty() => flags,
        flags => format!(" once turned by {flags}"),
    };
    Some(Warning::whole_file(
        &obj.path,
        format!(
            "the mesh seems to stand along {axis}, not +Y{turned}: its y extent is only {:.0} % of its largest; \
             it is drawn lying down and animated so; pass the axis that points up in the file, \
             e.g. --up {axis} (or --up -{axis} if the head is at the low end)",
            height * 100.0
        ),
    ))
}

impl Character {
    /// Reads and checks every input file, then prepares the character.
    pub fn load(spec: &CharacterSpec) -> CharacterResult<Character> {
        let asf = Asf::load(&spec.asf)?;
        let amc = Amc::load(&spec.amc, &asf)?;
        Character::load_with_capture(spec, asf, amc)
    }

    /// [`Character::load`] with the capture already read (from a BVH, say): reads and checks
    /// the mesh and rig files of `spec`, then prepares the character.
    pub fn load_with_capture(
        spec: &CharacterSpec,
        asf: Asf,
        amc: Amc,
    ) -> CharacterResult<Character> {
        let obj = ObjMesh::load(&spec.mesh)?;
        let fitted = FittedSkeleton::load(&spec.rig)?;
        let joint_map = match &spec.joint_map {
            // A map in the cross-skeleton format is read when the rig turns out to need it.
            Some(path) if cross_map(path).is_some() => None,
            Some(path) => Some((JointMap::load(path)?, path.clone())),
            None => None,
        };
        Character::from_parts(
            CharacterParts {
                obj,
                attachment: Attachment::load_for(&spec.weights, &fitted)?,
                fitted,
                asf,
                amc,
                joint_map,
            },
            spec,
        )
    }

    /// Prepares a character from parsed parts (the file names in `spec` only label errors).
    pub fn from_parts(parts: CharacterParts, spec: &CharacterSpec) -> CharacterResult<Character> {
        let parts = parts.stood_up(spec.up);
        parts.attachment.check_against(&parts.obj)?;
        let skeleton = Skeleton::from_asf(&parts.asf).map_err(rig_error)?;
        let mapping = match &parts.joint_map {
            Some((map, path)) => JointMapping::from_joint_map(&skeleton, &parts.fitted, map, path),
            None => JointMapping::infer(&skeleton, &parts.fitted),
        };
        let cross_text = match &parts.joint_map {
            None => spec.joint_map.as_deref().and_then(cross_map),
            Some(_) => None,
        };
        let rig = match mapping {
            Ok(_) if cross_text.is_some() => {
                return Err(CharacterError::Input(format!(
                    "{}: a joint map of another skeleton (`target_joint source_bone` lines, docs/math.md §11.2), but {} was fitted from the clip's own skeleton: pass its joint_names.txt, or no --joint-map",
                    spec.joint_map.as_deref().unwrap_or(Path::new("")).display(),
                    spec.rig.display()
                )));
            }
            Ok(mapping) => {
                Rig::adapt(&skeleton, &parts.fitted, &mapping, spec.retarget).map_err(rig_error)
            }
            // The rig was fitted for another skeleton: drive it across skeletons (§11).
            Err(error @ crate::rig::RigError::MappingImpossible { .. })
                if parts.joint_map.is_none() =>
            {
                let map = cross_text.as_deref().zip(spec.joint_map.as_deref());
                crate::rig::cross::across(&skeleton, &parts.fitted, map).map_err(|cross| {
                    CharacterError::Input(format!(
                        "{error}\n  nor can it be driven across skeletons: {cross}"
                    ))
                })
            }
            Err(error) => Err(rig_error(error)),
        }?;
        let motion = Motion::from_amc(&skeleton, &parts.amc, spec.frames).map_err(rig_error)?;
        let root = RootPlacement::new(&rig, &motion, spec.root_motion);

        // Weight column j belongs to the bone ending at fitted joint j + 1; the palette is
        // indexed by rig bone, so each column is renamed to its bone.
        let column_bone = rig.attachment_bones().to_vec();
        let segments = fitted_segments(&parts.fitted, rig.len(), &column_bone);
        let mut influences = Vec::with_capacity(parts.obj.vertices.len());
        for v in &parts.obj.vertices {
            let index = v.position_index as usize;
            let position = parts.obj.positions[index];
            let row = parts
                .attachment
                .row_for_position(&parts.obj, index)
                .ok_or_else(|| {
                    CharacterError::Input(format!(
                        "{}: no weight row for vertex {} of {}",
                        spec.weights.display(),
                        index + 1,
                        spec.mesh.display()
                    ))
                })?;
            influences.push(influences_for_row(row, &column_bone, position, &segments));
        }
        // A rig driven across skeletons plants its feet (docs/math.md §11.5), each standing on
        // its sole where no foot bone carries it.
        let mut rig = rig;
        if let Some(ankles) = rig.ankles() {
            let soles = ankles.map(|a| sole(&parts.obj, &influences, a, rig.rest_pose().ends[a].y));
            rig.set_soles(soles);
        }
        rig.plan_feet(
            &motion,
            spec.timing.source_fps,
            Feet::default(),
            lowest_point(&parts.obj),
        );
        let mut warnings = Vec::new();
        warnings.extend(lying_down(&parts.obj, spec.up));
        warnings.extend(parts.asf.warnings.iter().cloned());
        warnings.extend(parts.amc.warnings.iter().cloned());
        warnings.extend(parts.obj.warnings.iter().cloned());
        warnings.extend(parts.attachment.warnings.iter().cloned());
        let (_, outliers) = rig.robust_joint_bounds(&motion, &root);
        if let Some(&first) = outliers.first() {
            let numbers = motion.frame_numbers();
            let number = |i: usize| numbers.get(i).copied().unwrap_or(i as u64);
            warnings.push(Warning::whole_file(
                &spec.amc,
                format!(
                    "{} frame(s) lie far off the rest of the root path (the first is frame {}); \
                     the camera frames the rest of the clip and ignores them",
                    outliers.len(),
                    number(first)
                ),
            ));
        }
        Ok(Character {
            obj: parts.obj,
            attachment: parts.attachment,
            fitted: parts.fitted,
            rig,
            motion,
            root,
            timing: spec.timing,
            influences,
            colors: Vec::new(),
            warnings,
            up: spec.up,
        })
    }

    /// Per GPU vertex (`obj.vertices`), its rest position and normal in f32, as the GPU and
    /// glTF take them.
    pub fn vertex_attributes(&self) -> impl Iterator<Item = (Vec3, Vec3)> + '_ {
        self.obj.vertices.iter().map(|v| {
            let position = self.obj.positions[v.position_index as usize];
            (position.as_vec3(), v.normal.as_vec3())
        })
    }

    /// Output frames at the chosen rate.
    pub fn frame_count(&self) -> usize {
        self.motion.sample_count(&self.timing)
    }

    /// The capture's floor (y = 0) in mesh space, where the ground is drawn.
    pub fn floor_height(&self) -> f64 {
        self.root.floor_height()
    }

    /// The box of every joint over the clip, outlier frames of the root path left out
    /// (docs/formats.md, "Plausibility").
    pub fn joint_bounds(&self) -> crate::rig::Bounds {
        self.rig.joint_bounds(&self.motion, &self.root)
    }

    /// The mesh's `v` positions skinned by `palette` on the CPU (f64 LBS); positions no face
    /// references are returned unchanged.
    pub fn skin_cpu(&self, palette: &[DMat4]) -> Vec<DVec3> {
        self.skin_cpu_with(palette, Skinning::Lbs)
    }

    /// [`Character::skin_cpu`] with a choice of method: LBS or dual quaternion skinning.
    pub fn skin_cpu_with(&self, palette: &[DMat4], method: Skinning) -> Vec<DVec3> {
        let dual = match method {
            Skinning::Lbs => Vec::new(),
            Skinning::Dqs => crate::skin::dqs::palette(palette),
        };
        let mut out = self.obj.positions.clone();
        for (v, inf) in self.obj.vertices.iter().zip(&self.influences) {
            let index = v.position_index as usize;
            let p = self.obj.positions[index];
            out[index] = match method {
                Skinning::Lbs => crate::skin::lbs::skin_point(p, inf, palette),
                Skinning::Dqs => crate::skin::dqs::skin_point(p, inf, &dual),
            };
        }
        out
    }

    /// Scatters per-GPU-vertex positions (the capture path) back to the mesh's `v` order;
    /// unreferenced positions stay as in the file.
    pub fn scatter_to_positions(&self, per_vertex: &[glam::Vec4]) -> Vec<DVec3> {
        let mut out = self.obj.positions.clone();
        for (v, p) in self.obj.vertices.iter().zip(per_vertex) {
            out[v.position_index as usize] = p.truncate().as_dvec3();
        }
        out
    }

    /// Whether a rig driven across skeletons plants its feet (`--feet`, docs/math.md §11.5;
    /// planted unless told otherwise): plans them again for the character's clip.
    pub fn set_feet(&mut self, feet: Feet) {
        let floor = lowest_point(&self.obj);
        self.rig
            .plan_feet(&self.motion, self.timing.source_fps, feet, floor);
    }

    /// A reusable per-frame evaluator (no allocation per frame).
    pub fn animator(&self) -> Animator<'_> {
        Animator::new(self)
    }
}

/// Whether back faces may be culled: the mesh is closed, edge-manifold, consistently oriented
/// and wound outwards (positive signed volume). Anything else (an open or flipped mesh) is drawn
/// two-sided, so no part of it vanishes.
pub fn closed_and_outward(obj: &ObjMesh) -> bool {
    let topology = crate::mesh::topology::analyse(obj.positions.len(), &obj.triangles);
    if !(topology.boundary_edges.is_empty()
        && topology.non_manifold_edges.is_empty()
        && topology.misoriented_edges.is_empty())
    {
        return false;
    }
    let volume: f64 = obj
        .triangles
        .iter()
        .map(|t| {
            let [a, b, c] = t.map(|i| obj.positions[i as usize]);
            a.dot(b.cross(c)) / 6.0
        })
        .sum();
    volume > 0.0
}

/// The rest mesh's lowest height: where the character stands, the floor its planted feet are
/// held above by their rest height (docs/math.md §11.5).
fn lowest_point(obj: &ObjMesh) -> Option<f64> {
    let y = obj
        .positions
        .iter()
        .map(|p| p.y)
        .fold(f64::INFINITY, f64::min);
    y.is_finite().then_some(y)
}

/// The rest points of the mesh that ride with `bone` (their largest weight) below the height
/// `below`: for a shin whose ankle ends its chain, the foot's sole.
fn sole(obj: &ObjMesh, influences: &[Influences], bone: usize, below: f64) -> Vec<DVec3> {
    obj.vertices
        .iter()
        .zip(influences)
        .filter_map(|(v, inf)| {
            let (k, _) = inf
                .bones
                .iter()
                .zip(&inf.weights)
                .max_by(|a, b| a.1.total_cmp(b.1))?;
            let p = obj.positions[v.position_index as usize];
            (usize::from(*k) == bone && p.y < below).then_some(p)
        })
        .collect()
}

/// The text of `path` when it is a joint map in the cross-skeleton format (docs/math.md §11.2).
fn cross_map(path: &Path) -> Option<String> {
    std::fs::read_to_string(path)
        .ok()
        .filter(|text| crate::rig::correspondence::is_correspondence_map(text))
}

/// Per rig bone its rest segment in the fitted skeleton (start at the parent joint, end at the
/// bone's joint); bones without a weight column get a degenerate far-away segment so that no
/// orphan vertex binds to them.
fn fitted_segments(
    fitted: &FittedSkeleton,
    bones: usize,
    column_bone: &[usize],
) -> Vec<(DVec3, DVec3)> {
    let far = DVec3::splat(f64::MAX / 4.0);
    let mut segments = vec![(far, far); bones];
    for (column, &bone) in column_bone.iter().enumerate() {
        let joint = column + 1;
        if let (Some(end), Some(slot)) = (fitted.joints.get(joint), segments.get_mut(bone)) {
            let start = end
                .parent
                .and_then(|p| fitted.joints.get(p))
                .map(|j| j.position)
                .unwrap_or(end.position);
            *slot = (start, end.position);
        }
    }
    segments
}

fn rig_error(e: crate::rig::RigError) -> CharacterError {
    CharacterError::Rig(e)
}
