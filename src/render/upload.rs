//! The two choices behind a frame's deformation, kept apart: the skinning method (`Skinning`,
//! the blend: LBS or DQS) and the upload path (`UploadPath`, how the frame's animation reaches
//! the vertex shader, `render --upload`). `bench` measures the upload paths with LBS, all of
//! which must render the same image (docs/profiling.md); the method changes the image.
//!
//! `cpu-skinning` is an upload path, not a skinning method: it runs the same LBS, on the CPU,
//! and uploads the skinned vertices instead of a palette. `compute-skin` runs it in a compute
//! shader before the passes, which then draw the skinned vertices as `cpu-skinning`'s are drawn.
//! So both sit beside the eight palette strategies here, while `gpu::palette::UploadStrategy`
//! holds only ways of uploading palettes to a vertex shader and its `create` accepts every value
//! it is given.

use std::fmt;

use crate::gpu::Context;
use crate::gpu::palette::{Palette, UploadStrategy};

/// How vertices follow their bones: a CPU notion (`skin`), named here too because the
/// upload paths are chosen together with it.
pub use crate::skin::Skinning;

/// How each frame's animation reaches the vertex shader: the rows of `bench`'s matrix and the
/// values of `render --upload`.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub enum UploadPath {
    /// GPU skinning; the palettes travel by this strategy.
    Palette(UploadStrategy),
    /// CPU skinning (`cpu-skinning`): LBS on the CPU, the skinned vertices uploaded each frame
    /// (`gpu::palette::VertexStream`, `skin::batch`).
    CpuSkinning,
    /// Compute pre-skinning (`compute-skin`): the palettes go up packed, a compute shader skins
    /// every instance into a device-local vertex buffer, the passes draw it
    /// (`gpu::compute_skin`).
    ComputeSkin,
}

impl Default for UploadPath {
    fn default() -> Self {
        UploadPath::Palette(UploadStrategy::default())
    }
}

const CPU_SKINNING: &str = "cpu-skinning";
const COMPUTE_SKIN: &str = "compute-skin";

impl UploadPath {
    /// Every palette strategy in its order, then `cpu-skinning` and `compute-skin`.
    pub const ALL: [UploadPath; UploadStrategy::ALL.len() + 2] = {
        let mut all = [UploadPath::CpuSkinning; UploadStrategy::ALL.len() + 2];
        let mut k = 0;
        while k < UploadStrategy::ALL.len() {
            all[k] = UploadPath::Palette(UploadStrategy::ALL[k]);
            k += 1;
        }
        all[k + 1] = UploadPath::ComputeSkin;
        all
    };

    /// The command-line name.
    pub fn name(self) -> &'static str {
        match self {
            UploadPath::Palette(strategy) => strategy.name(),
            UploadPath::CpuSkinning => CPU_SKINNING,
            UploadPath::ComputeSkin => COMPUTE_SKIN,
        }
    }

    /// Whether the vertices arrive at the vertex shader already skinned (by the CPU or a
    /// compute shader), so that every pass draws them through the pass-through shader.
    pub fn pre_skinned(self) -> bool {
        matches!(self, UploadPath::CpuSkinning | UploadPath::ComputeSkin)
    }

    pub fn from_name(name: &str) -> Option<UploadPath> {
        UploadPath::ALL.into_iter().find(|p| p.name() == name)
    }

    /// [`UploadPath::from_name`], or the error listing every name (`--upload`, and `upload`
    /// in a batch manifest).
    pub fn parse_name(text: &str) -> Result<UploadPath, String> {
        UploadPath::from_name(text).ok_or_else(|| {
            let names: Vec<&str> = UploadPath::ALL.iter().map(|s| s.name()).collect();
            format!("expected one of {}, found {text:?}", names.join(", "))
        })
    }

    /// Why this device cannot run the path, if it cannot.
    pub fn unsupported_reason(self, ctx: &Context) -> Option<String> {
        match self {
            UploadPath::Palette(strategy) => strategy.unsupported_reason(ctx),
            UploadPath::CpuSkinning | UploadPath::ComputeSkin => None,
        }
    }

    /// The palette this path uploads to the vertex shader for `skinning`, or `None` when the
    /// vertices arrive skinned (`cpu-skinning`, `compute-skin`). Dual quaternions have one way
    /// up, the `ubo-dynamic` way, and the pre-skinning paths skin with LBS only; any other pair
    /// is refused with the reason.
    pub fn palette(self, skinning: Skinning) -> Result<Option<Palette>, String> {
        match (skinning, self) {
            (Skinning::Lbs, UploadPath::Palette(strategy)) => Ok(Some(Palette::Matrices(strategy))),
            (Skinning::Lbs, UploadPath::CpuSkinning | UploadPath::ComputeSkin) => Ok(None),
            (Skinning::Dqs, UploadPath::Palette(UploadStrategy::UboDynamic)) => {
                Ok(Some(Palette::DualQuats))
            }
            (Skinning::Dqs, other) => Err(format!(
                "--skinning dqs uploads its own dual quaternion palette; it does not combine with --upload {other}"
            )),
        }
    }
}

impl fmt::Display for UploadPath {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.name())
    }
}

#[cfg(test)]
mod tests {
    use super::{Skinning, UploadPath};
    use crate::gpu::palette::{Palette, UploadStrategy};

    #[test]
    fn every_upload_path_has_its_command_line_name() {
        // The palette strategies first, in their own order (their names are pinned by
        // `gpu::palette`'s table test), then the two paths that upload no palette.
        let names: Vec<&str> = UploadPath::ALL.iter().map(|p| p.name()).collect();
        let strategies: Vec<&str> = UploadStrategy::ALL.iter().map(|s| s.name()).collect();
        assert_eq!(names[..strategies.len()], strategies[..]);
        assert_eq!(names[strategies.len()..], ["cpu-skinning", "compute-skin"]);
        for path in UploadPath::ALL {
            assert_eq!(UploadPath::from_name(path.name()), Some(path));
        }
        // The dual quaternion palette is not an upload path.
        assert_eq!(UploadPath::from_name("ubo-dualquat"), None);
    }

    #[test]
    fn dual_quaternions_go_up_the_ubo_dynamic_way_only() {
        let ubo = UploadPath::Palette(UploadStrategy::UboDynamic);
        assert_eq!(ubo.palette(Skinning::Dqs), Ok(Some(Palette::DualQuats)));
        assert_eq!(
            UploadPath::Palette(UploadStrategy::SsboIndexed).palette(Skinning::Lbs),
            Ok(Some(Palette::Matrices(UploadStrategy::SsboIndexed)))
        );
        assert_eq!(UploadPath::CpuSkinning.palette(Skinning::Lbs), Ok(None));
        assert!(UploadPath::CpuSkinning.palette(Skinning::Dqs).is_err());
        assert_eq!(UploadPath::ComputeSkin.palette(Skinning::Lbs), Ok(None));
        assert!(UploadPath::ComputeSkin.palette(Skinning::Dqs).is_err());
        assert!(
            UploadPath::Palette(UploadStrategy::UboMat3x4)
                .palette(Skinning::Dqs)
                .is_err()
        );
    }
}
