//! The demo character as one value: every file the pipeline reads, as text and as the formats
//! readers parse it, so `marionette demo` renders exactly what `--export` writes.

use std::path::{Path, PathBuf};

use glam::DVec3;

use super::DemoError;
use super::body_plan::bone_plan;
use super::body_shape::BodyShape;
use super::mesh::body_mesh;
use super::rig::rest_rig;
use super::skeleton::demo_asf;
use super::surface_nets::TriangleMesh;
use super::walk::{LOOP_FRAMES, SOURCE_FPS, demo_walk};
use super::weights::falloff_weights;
use crate::formats::{
    Amc, Asf, Attachment, FittedSkeleton, JointMap, ObjMesh, write_attachment,
    write_fitted_skeleton, write_input_skeleton, write_obj,
};
use crate::skin::heat::{HeatOptions, bone_heat_weights};

/// File names of the export, as `render` takes them.
pub const OBJ_FILE: &str = "demo.obj";
pub const SKELETON_IN_FILE: &str = "skeleton_in.txt";
pub const SKELETON_OUT_FILE: &str = "skeleton.out";
pub const ATTACHMENT_FILE: &str = "attachment.out";
pub const JOINT_NAMES_FILE: &str = "joint_names.txt";

/// The built-in character. Each `*_text` is a file's exact content; the field beside it is what
/// the formats reader makes of that text. Lengths are ASF units throughout.
#[derive(Clone, Debug)]
pub struct DemoCharacter {
    /// `demo.asf`: CMU's 30 bones and hierarchy, our proportions.
    pub asf_text: String,
    pub asf: Asf,
    /// `demo.amc`: the walk at `source_fps`; `loop_frames + 1` frames, the last one the first
    /// moved forward by `loop_offset`.
    pub amc_text: String,
    pub amc: Amc,
    pub source_fps: f64,
    pub loop_frames: usize,
    pub loop_offset: DVec3,
    /// The mesh as generated (positions and counter-clockwise triangles) ...
    pub mesh: TriangleMesh,
    /// ... and as `demo.obj` (normals computed by the reader).
    pub obj_text: String,
    pub obj: ObjMesh,
    /// `skeleton.out`: the rest skeleton as Pinocchio's fitted joints (29: root + 28 bones).
    pub skeleton_out_text: String,
    pub fitted: FittedSkeleton,
    /// `joint_names.txt`: which ASF bone ends at each fitted joint.
    pub joint_names_text: String,
    pub joint_map: JointMap,
    /// `attachment.out`: per vertex, 28 weights rounded to 4 decimals as Pinocchio writes them.
    pub attachment_text: String,
    pub attachment: Attachment,
    /// `skeleton_in.txt`: the input skeleton, for running Pinocchio on `demo.obj` yourself.
    pub skeleton_in_text: String,
    /// Where the weights came from.
    pub weights_source: WeightsSource,
}

/// How the demo's weights were made.
#[derive(Clone, Debug, PartialEq, Eq)]
pub enum WeightsSource {
    /// Bone heat (`skin::heat`), the method Pinocchio uses.
    BoneHeat,
    /// The distance falloff of `demo::weights`, because bone heat failed for the given reason.
    Falloff(String),
}

impl DemoCharacter {
    /// Builds the character. Deterministic: the same bytes on every run and machine.
    pub fn build() -> Result<DemoCharacter, DemoError> {
        let plan = bone_plan();
        let (asf_text, asf) = demo_asf(&plan)?;
        let walk = demo_walk(&asf)?;

        let shape = BodyShape::around(&plan);
        let mesh = body_mesh(&shape)?;
        let obj_text = write_obj(&mesh.positions, &mesh.triangles);
        let obj = ObjMesh::parse(&obj_text, Path::new(OBJ_FILE))?;

        let rig = rest_rig(&asf)?;
        let skeleton_out_text = write_fitted_skeleton(&rig.joints);
        let fitted = FittedSkeleton::parse(&skeleton_out_text, Path::new(SKELETON_OUT_FILE))?;
        let joint_names_text = rig.joint_map.write();
        let joint_map = JointMap::parse(&joint_names_text, Path::new(JOINT_NAMES_FILE))?;
        let skeleton_in_text = write_input_skeleton(&rig.input);

        // Every mesh vertex is used by a face, so attachment rows follow the `v` lines one to one
        // (Pinocchio's renumbering of unreferenced vertices changes nothing here).
        // The weights come from bone heat, as Pinocchio's would (docs/weights.md); should the
        // solver refuse the mesh, the documented distance falloff stands in and says why.
        let joints: Vec<DVec3> = rig.joints.iter().map(|j| j.position).collect();
        let parents: Vec<Option<usize>> = rig.joints.iter().map(|j| j.parent).collect();
        let (weights, weights_source) = match bone_heat_weights(
            &mesh.positions,
            &mesh.triangles,
            &joints,
            &parents,
            &HeatOptions::default(),
        ) {
            Ok(heat) => (heat.weights, WeightsSource::BoneHeat),
            Err(e) => (
                falloff_weights(&mesh.positions, &rig.segments, &rig.weight_groups, &shape),
                WeightsSource::Falloff(e.to_string()),
            ),
        };
        let attachment_text = write_attachment(&weights, rig.segments.len());
        let attachment = Attachment::parse(
            &attachment_text,
            Path::new(ATTACHMENT_FILE),
            rig.joints.len(),
        )?;
        attachment.check_against(&obj)?;

        Ok(DemoCharacter {
            asf_text,
            asf,
            amc_text: walk.amc_text,
            amc: walk.amc,
            source_fps: SOURCE_FPS,
            loop_frames: LOOP_FRAMES,
            loop_offset: walk.loop_offset,
            mesh,
            obj_text,
            obj,
            skeleton_out_text,
            fitted,
            joint_names_text,
            joint_map,
            attachment_text,
            attachment,
            skeleton_in_text,
            weights_source,
        })
    }

    /// The exported files: (name, content), in the order `export` writes them.
    pub fn files(&self) -> [(&'static str, &str); 7] {
        [
            (OBJ_FILE, &self.obj_text),
            (super::skeleton::ASF_FILE, &self.asf_text),
            (super::walk::AMC_FILE, &self.amc_text),
            (SKELETON_IN_FILE, &self.skeleton_in_text),
            (SKELETON_OUT_FILE, &self.skeleton_out_text),
            (ATTACHMENT_FILE, &self.attachment_text),
            (JOINT_NAMES_FILE, &self.joint_names_text),
        ]
    }

    /// Writes the seven files into `dir` (created if missing). Each is written to a hidden
    /// temporary name beside its target and renamed over it, so a reader never sees half a file
    /// and an interrupted export leaves the previous files whole.
    pub fn export(&self, dir: &Path) -> Result<Vec<PathBuf>, DemoError> {
        let io = |path: &Path| {
            let path = path.to_path_buf();
            move |source| DemoError::Io { path, source }
        };
        std::fs::create_dir_all(dir).map_err(io(dir))?;
        let mut written = Vec::new();
        for (name, text) in self.files() {
            let target = dir.join(name);
            crate::files::write_atomic(&target, text.as_bytes()).map_err(io(&target))?;
            written.push(target);
        }
        Ok(written)
    }
}
