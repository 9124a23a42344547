//! What a benchmark run measures: the presets and the matrix of cells.

use crate::render::upload::UploadPath;

/// The meshes of the matrix.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub enum MeshKind {
    /// One back-facing quad: upload and per-draw cost only (`crowd::tiny_mesh`).
    Tiny,
    /// The real skinned mesh (sveta with the shared Pinocchio rig and the 02_01 walk).
    Character,
    /// A glTF character with its own skin and clip (CesiumMan, or `bench --gltf FILE`).
    Gltf,
}

impl MeshKind {
    pub fn name(self) -> &'static str {
        match self {
            MeshKind::Tiny => "tiny",
            MeshKind::Character => "sveta",
            MeshKind::Gltf => "gltf",
        }
    }
}

/// The matrix to run.
#[derive(Clone, Debug)]
pub struct Plan {
    pub name: String,
    pub strategies: Vec<UploadPath>,
    pub bones: Vec<u32>,
    pub instances: Vec<u32>,
    pub meshes: Vec<MeshKind>,
    /// The most instances of the character mesh: its vertex work alone grows with the count
    /// (7201 vertices each), and above this the run would not fit its time budget on lavapipe.
    pub character_instance_limit: Option<u32>,
    /// The most instances of the glTF mesh. CesiumMan brings its ground plane and two walls:
    /// on lavapipe 16 of them took 45 to 91 ms a frame (`bench --mesh gltf --instances 1,16`),
    /// so the 40 cells of 16 would add over 2 minutes (45 frames each) to the full run.
    pub gltf_instance_limit: Option<u32>,
    pub warmup: usize,
    pub frames: usize,
    /// The frame size of the character meshes' cells.
    pub width: u32,
    pub height: u32,
    /// The frame size of the tiny mesh's cells: one llvmpipe tile, so that clearing the target
    /// costs next to nothing and the upload and per-draw costs stand out.
    pub tiny_size: (u32, u32),
    /// Passes that draw the skinned mesh each frame: 1, the main pass; 2, a shadow map's
    /// depth-only pass before it (`--passes 2`, the renderer's shadows), which the vertex-shader
    /// strategies skin again and `compute-skin` and `cpu-skinning` draw from the vertices they
    /// skinned once.
    pub passes: u32,
    /// The cells whose timestamped frames take less than this (median, seconds) are timed again
    /// without timestamps (`RETIME_BELOW`; a test raises it to make the second timing
    /// certain whatever the machine's load).
    pub retime_below: f64,
}

/// A cell whose timestamped frames take less than this (median) is timed again on a renderer
/// without timestamps, and its host spans come from those frames. On lavapipe writing the
/// timestamps and reading them back costs about 10 µs a frame (docs/profiling.md): more than
/// 0.5% of a frame below 2 ms, which the second timing removes; above it, the cost is within
/// the noise, and the second timing would only double the run.
pub const RETIME_BELOW: f64 = 2e-3;

/// Timed frames per cell (the issue asks for at least 40 after warm-up).
pub const FRAMES: usize = 40;
pub const WARMUP: usize = 5;

impl Plan {
    /// `--quick`: bones {31, 1024} x instances {1, 128} x every upload path on the tiny mesh.
    pub fn quick() -> Plan {
        Plan {
            name: "quick".into(),
            strategies: UploadPath::ALL.to_vec(),
            bones: vec![31, 1024],
            instances: vec![1, 128],
            meshes: vec![MeshKind::Tiny],
            character_instance_limit: None,
            gltf_instance_limit: None,
            warmup: WARMUP,
            frames: FRAMES,
            width: 256,
            height: 256,
            tiny_size: (64, 64),
            passes: 1,
            retime_below: RETIME_BELOW,
        }
    }

    /// The full matrix: bones {31, 64, 256, 1024} x instances {1, 16, 128, 1024} x every
    /// strategy x the three meshes, sveta up to 16 instances: on lavapipe 16 sveta take about 40
    /// ms a frame (230k triangles to set up), 128 about 0.35 s, which would put the run far past
    /// its budget (`--mesh sveta --instances 128,1024` measures them on purpose); the glTF mesh
    /// at 1 instance (`gltf_instance_limit`).
    pub fn full() -> Plan {
        Plan {
            name: "full".into(),
            bones: vec![31, 64, 256, 1024],
            instances: vec![1, 16, 128, 1024],
            meshes: vec![MeshKind::Tiny, MeshKind::Character, MeshKind::Gltf],
            character_instance_limit: Some(16),
            gltf_instance_limit: Some(1),
            ..Plan::quick()
        }
    }

    /// The instance counts measured on `mesh`.
    pub fn instances_for(&self, mesh: MeshKind) -> Vec<u32> {
        let limit = match mesh {
            MeshKind::Character => self.character_instance_limit.unwrap_or(u32::MAX),
            MeshKind::Gltf => self.gltf_instance_limit.unwrap_or(u32::MAX),
            MeshKind::Tiny => u32::MAX,
        };
        self.instances
            .iter()
            .copied()
            .filter(|&n| n <= limit)
            .collect()
    }

    /// The frame size of `mesh`'s cells.
    pub fn frame_size(&self, mesh: MeshKind) -> (u32, u32) {
        match mesh {
            MeshKind::Tiny => self.tiny_size,
            MeshKind::Character | MeshKind::Gltf => (self.width, self.height),
        }
    }

    /// Whether the cells draw a shadow pass before the main pass (`passes == 2`).
    pub fn shadows(&self) -> bool {
        self.passes >= 2
    }

    /// Every cell of the plan, in run order.
    pub fn cell_count(&self) -> usize {
        self.meshes
            .iter()
            .map(|&m| self.instances_for(m).len() * self.bones.len() * self.strategies.len())
            .sum()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_quick_preset_is_2_by_2_by_every_strategy() {
        // Eight palette strategies, cpu-skinning and compute-skin.
        assert_eq!(Plan::quick().cell_count(), 2 * 2 * 10);
    }

    #[test]
    fn the_full_matrix_limits_only_the_characters() {
        let full = Plan::full();
        assert_eq!(full.instances_for(MeshKind::Tiny), vec![1, 16, 128, 1024]);
        assert_eq!(full.instances_for(MeshKind::Character), vec![1, 16]);
        assert_eq!(full.instances_for(MeshKind::Gltf), vec![1]);
        assert_eq!(full.cell_count(), (4 + 2 + 1) * 4 * 10);
    }
}
