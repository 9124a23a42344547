//! The manifest resolved into jobs: `[defaults]` under each `[[job]]`, each `[[sweep]]`
//! expanded into its cross product, every path made absolute, every input checked to exist,
//! and no two jobs writing one folder (docs/batch.md, "The manifest").

use std::collections::HashMap;
use std::ops::Range;
use std::path::{Path, PathBuf};
use std::str::FromStr;

use toml::Spanned;

use crate::files::normalised;
use crate::fit::orient::{Axis, Up};
use crate::render::animation::parse_size;
use crate::render::framing::CameraMode;
use crate::render::overlay::Overlay;
use crate::render::upload::{Skinning, UploadPath};
use crate::rig::{FrameRange, Retarget, RootMotion, Timing};

use super::manifest::{
    CharacterTable, ClipTable, Manifest, ManifestError, OneOrMany, Source, Table, Value,
};
use super::values::{self, Names};

/// The output folder of a job whose tables give none: `{name}` becomes the job's name.
pub const DEFAULT_OUT: &str = "out/{name}";

/// One render job: what `marionette render` would do with one set of flags.
#[derive(Clone, Debug, PartialEq)]
pub struct Job {
    /// The position in the expanded list (`--list` shows it).
    pub index: usize,
    pub name: String,
    /// The manifest line of the table the job comes from.
    pub line: usize,
    pub character: CharacterInput,
    pub motion: MotionInput,
    pub options: JobOptions,
    /// The output folder, absolute.
    pub out: PathBuf,
    /// Split into parts of at most this many output frames (`frames_per_task`).
    pub frames_per_task: Option<usize>,
    /// The manifest line of the motion's file, for an error found when reading it.
    pub motion_line: usize,
}

/// The character's inputs. Another input kind (a glTF file) is another variant, with its keys
/// in `manifest::Table`.
#[derive(Clone, Debug, PartialEq)]
pub enum CharacterInput {
    /// An OBJ mesh with its fitted skeleton and weights; without them, rigged first as
    /// `marionette render` does.
    Obj {
        mesh: PathBuf,
        rig: Option<RigFiles>,
        joint_map: Option<PathBuf>,
    },
}

/// `rig` (skeleton.out) and `weights` (attachment.out).
#[derive(Clone, Debug, PartialEq)]
pub struct RigFiles {
    pub skeleton: PathBuf,
    pub weights: PathBuf,
}

/// The motion's inputs. Another motion format (BVH) is another variant.
#[derive(Clone, Debug, PartialEq)]
pub enum MotionInput {
    Acclaim { asf: PathBuf, amc: PathBuf },
}

/// The render options of a job, with `marionette render`'s defaults.
#[derive(Clone, Debug, PartialEq)]
pub struct JobOptions {
    pub size: (u32, u32),
    /// AMC frame numbers (`--frames`).
    pub frames: FrameRange,
    pub timing: Timing,
    pub retarget: Retarget,
    pub root_motion: RootMotion,
    /// `None`: chosen from the character and the size, as `render` without `--camera`.
    pub camera: Option<CameraMode>,
    pub skinning: Skinning,
    pub overlay: Overlay,
    pub shadows: bool,
    pub upload: UploadPath,
    /// How the mesh stands (`render --up --front`).
    pub up: Up,
}

impl JobOptions {
    /// The options in their manifest spelling: what `done.json` records and compares.
    pub fn describe(&self) -> serde_json::Value {
        let mut described = serde_json::json!({
            "size": format!("{}x{}", self.size.0, self.size.1),
            "frames": self.frames.to_string(),
            "fps": self.timing.fps,
            "source_fps": self.timing.source_fps,
            "retarget": values::name(values::RETARGET, &self.retarget),
            "root_motion": values::name(values::ROOT_MOTION, &self.root_motion),
            "camera": values::name(values::CAMERA, &self.camera),
            "skinning": values::name(values::SKINNING, &self.skinning),
            "overlay": values::name(values::OVERLAY, &self.overlay),
            "shadows": values::name(values::SHADOWS, &self.shadows),
            "upload": self.upload.name(),
        });
        // Recorded only when set, so a folder done before `up` existed is still done.
        if self.up != Up::Y
            && let Some(map) = described.as_object_mut()
        {
            map.insert("up".into(), self.up.up().to_string().into());
            map.insert("front".into(), self.up.front().to_string().into());
        }
        described
    }
}

impl Job {
    /// Every input file with its role (`mesh`, `amc`, ...), in a fixed order.
    pub fn inputs(&self) -> Vec<(&'static str, &Path)> {
        let mut files = Vec::new();
        match &self.character {
            CharacterInput::Obj {
                mesh,
                rig,
                joint_map,
            } => {
                files.push(("mesh", mesh.as_path()));
                if let Some(rig) = rig {
                    files.push(("rig", rig.skeleton.as_path()));
                    files.push(("weights", rig.weights.as_path()));
                }
                if let Some(map) = joint_map {
                    files.push(("joint_map", map.as_path()));
                }
            }
        }
        match &self.motion {
            MotionInput::Acclaim { asf, amc } => {
                files.push(("asf", asf.as_path()));
                files.push(("amc", amc.as_path()));
            }
        }
        files
    }
}

/// Resolves the parsed manifest into its jobs, in order: every `[[job]]`, then every
/// `[[sweep]]`'s characters × clips × skinnings (the last varying fastest).
pub fn resolve(source: &Source, manifest: &Manifest) -> Result<Vec<Job>, ManifestError> {
    let defaults = &manifest.defaults;
    check_placement(source, defaults, Kind::Defaults)?;
    let mut jobs = Vec::new();
    for table in &manifest.job {
        check_placement(source, table.get_ref(), Kind::Job)?;
        let layers = Layers {
            source,
            tables: vec![table.get_ref(), defaults],
            line: source.line_of(table.span().start),
        };
        let name = layers
            .string(|t| &t.name)
            .ok_or_else(|| layers.here("a [[job]] needs a `name`"))?;
        jobs.push(layers.job(jobs.len(), name.0, None)?);
    }
    for sweep in &manifest.sweep {
        expand_sweep(source, sweep, defaults, &mut jobs)?;
    }
    check_unique(source, &jobs)?;
    Ok(jobs)
}

fn expand_sweep(
    source: &Source,
    sweep: &Spanned<Table>,
    defaults: &Table,
    jobs: &mut Vec<Job>,
) -> Result<(), ManifestError> {
    let table = sweep.get_ref();
    check_placement(source, table, Kind::Sweep)?;
    let line = source.line_of(sweep.span().start);
    let here = |message: &str| ManifestError {
        file: source.path.clone(),
        line,
        message: message.to_string(),
    };
    let clips = match &table.clips {
        Some(clips) if !clips.get_ref().is_empty() => clips.get_ref().clone(),
        _ => return Err(here("a [[sweep]] needs `clips = [{ amc = \"...\" }, ...]`")),
    };
    let characters: Vec<Option<CharacterTable>> = match &table.characters {
        Some(list) if list.get_ref().is_empty() => {
            return Err(source.error(list.span(), "`characters` is empty"));
        }
        Some(list) => list.get_ref().iter().cloned().map(Some).collect(),
        None => vec![None],
    };
    let skinnings: Vec<Spanned<String>> =
        match table.skinning.as_ref().or(defaults.skinning.as_ref()) {
            None => vec![Spanned::new(0..0, "lbs".to_string())],
            Some(s) => match s.get_ref() {
                OneOrMany::One(one) => vec![Spanned::new(s.span(), one.clone())],
                OneOrMany::Many(many) if many.is_empty() => {
                    return Err(source.error(s.span(), "`skinning` is an empty list"));
                }
                OneOrMany::Many(many) => many
                    .iter()
                    .map(|m| Spanned::new(s.span(), m.clone()))
                    .collect(),
            },
        };
    for character in &characters {
        let character_table = character.as_ref().map(character_layer).unwrap_or_default();
        for clip in &clips {
            let clip_table = clip_layer(clip);
            for skinning in &skinnings {
                let layers = Layers {
                    source,
                    tables: vec![&clip_table, &character_table, table, defaults],
                    line,
                };
                let mut parts: Vec<String> = Vec::new();
                // The sweep's own `name` only: the character's and the clip's are their parts.
                if let Some(prefix) = &table.name {
                    parts.push(prefix.get_ref().clone());
                }
                parts.push(part_name(&layers, &character_table.name, "mesh", |t| {
                    &t.mesh
                })?);
                parts.push(part_name(&layers, &clip_table.name, "amc", |t| &t.amc)?);
                parts.push(skinning.get_ref().clone());
                jobs.push(layers.job(jobs.len(), parts.join("_"), Some(skinning))?);
            }
        }
    }
    Ok(())
}

/// A sweep entry's name: its `name`, or the file stem of its `key` (`02_01` for 02_01.amc).
fn part_name(
    layers: &Layers<'_>,
    name: &Value<String>,
    key: &str,
    pick: impl Fn(&Table) -> &Value<String>,
) -> Result<String, ManifestError> {
    if let Some(name) = name {
        return Ok(name.get_ref().clone());
    }
    let (path, _) = layers
        .string(pick)
        .ok_or_else(|| layers.here(&format!("the sweep's jobs need `{key}`")))?;
    Ok(Path::new(&path)
        .file_stem()
        .map(|s| s.to_string_lossy().into_owned())
        .unwrap_or(path))
}

fn character_layer(c: &CharacterTable) -> Table {
    Table {
        name: c.name.clone(),
        mesh: c.mesh.clone(),
        rig: c.rig.clone(),
        weights: c.weights.clone(),
        joint_map: c.joint_map.clone(),
        up: c.up.clone(),
        front: c.front.clone(),
        ..Table::default()
    }
}

fn clip_layer(c: &ClipTable) -> Table {
    Table {
        name: c.name.clone(),
        asf: c.asf.clone(),
        amc: c.amc.clone(),
        frames: c.frames.clone(),
        ..Table::default()
    }
}

#[derive(Clone, Copy, PartialEq, Eq)]
enum Kind {
    Defaults,
    Job,
    Sweep,
}

/// Refuses keys that belong to another kind of table, with where they go.
fn check_placement(source: &Source, table: &Table, kind: Kind) -> Result<(), ManifestError> {
    let misplaced = |value: Option<Range<usize>>, message: &str| match value {
        Some(span) => Err(source.error(span, message)),
        None => Ok(()),
    };
    if kind != Kind::Sweep {
        misplaced(
            table.characters.as_ref().map(Spanned::span),
            "`characters` goes in a [[sweep]]",
        )?;
        misplaced(
            table.clips.as_ref().map(Spanned::span),
            "`clips` goes in a [[sweep]]",
        )?;
        if let Some(s) = &table.skinning
            && matches!(s.get_ref(), OneOrMany::Many(_))
        {
            return Err(source.error(
                s.span(),
                "a list of skinnings goes in a [[sweep]]; a job has one (`skinning = \"dqs\"`)",
            ));
        }
    }
    if kind == Kind::Defaults {
        misplaced(
            table.name.as_ref().map(Spanned::span),
            "`name` goes in a [[job]] or a [[sweep]], not in [defaults]",
        )?;
    }
    Ok(())
}

/// The tables a job's values come from, the most specific first.
struct Layers<'a> {
    source: &'a Source,
    tables: Vec<&'a Table>,
    /// The line of the job's own table, for errors about the job as a whole.
    line: usize,
}

impl Layers<'_> {
    fn here(&self, message: &str) -> ManifestError {
        ManifestError {
            file: self.source.path.clone(),
            line: self.line,
            message: message.to_string(),
        }
    }

    fn get<'t, T>(&'t self, pick: impl Fn(&'t Table) -> &'t Value<T>) -> Option<&'t Spanned<T>> {
        self.tables.iter().find_map(|t| pick(t).as_ref())
    }

    fn string(&self, pick: impl Fn(&Table) -> &Value<String>) -> Option<(String, Range<usize>)> {
        self.tables
            .iter()
            .find_map(|t| pick(t).as_ref())
            .map(|v| (v.get_ref().clone(), v.span()))
    }

    /// A value spelled as one of `names`, or `default` when no table sets it.
    fn named<T: Copy>(
        &self,
        key: &str,
        names: Names<T>,
        default: T,
        pick: impl Fn(&Table) -> &Value<String>,
    ) -> Result<T, ManifestError> {
        match self.string(pick) {
            None => Ok(default),
            Some((text, span)) => values::parse(names, &text)
                .map_err(|e| self.source.error(span, format!("{key}: {e}"))),
        }
    }

    /// `up` and `front` (as `render --up --front`): how the mesh stands.
    fn orientation(&self) -> Result<Up, ManifestError> {
        let up = self.named("up", values::UP, Up::Y, |t| &t.up)?;
        let Some((text, span)) = self.string(|t| &t.front) else {
            return Ok(up);
        };
        text.parse::<Axis>()
            .and_then(|front| up.facing(front))
            .map_err(|e| self.source.error(span, format!("front: {e}")))
    }

    /// An input file: absolute, and checked to exist (named with its line before any work).
    fn input(
        &self,
        key: &str,
        pick: impl Fn(&Table) -> &Value<String>,
    ) -> Result<Option<(PathBuf, usize)>, ManifestError> {
        let Some((text, span)) = self.string(pick) else {
            return Ok(None);
        };
        let line = self.source.line_of(span.start);
        let path = self.absolute(&text);
        if !path.is_file() {
            let why = if path.exists() {
                "is not a file"
            } else {
                "does not exist"
            };
            return Err(self
                .source
                .error(span, format!("{key} = {text:?}: {} {why}", path.display())));
        }
        Ok(Some((path, line)))
    }

    fn absolute(&self, text: &str) -> PathBuf {
        let path = Path::new(text);
        if path.is_absolute() {
            path.to_path_buf()
        } else {
            normalised(&self.source.folder().join(path))
        }
    }

    fn required(
        &self,
        key: &str,
        pick: impl Fn(&Table) -> &Value<String>,
    ) -> Result<(PathBuf, usize), ManifestError> {
        self.input(key, pick)?.ok_or_else(|| {
            self.here(&format!(
                "this job has no `{key}`; set it here or in [defaults]"
            ))
        })
    }

    fn job(
        &self,
        index: usize,
        name: String,
        skinning: Option<&Spanned<String>>,
    ) -> Result<Job, ManifestError> {
        if !valid_name(&name) {
            return Err(self.here(&format!(
                "job name {name:?}: use letters, digits, '-', '_' and '.', not starting with '.'"
            )));
        }
        let character = self.character()?;
        let (motion, motion_line) = self.motion()?;
        let options = self.options(skinning)?;
        let out = match self.string(|t| &t.out) {
            Some((template, _)) => template.replace("{name}", &name),
            None => DEFAULT_OUT.replace("{name}", &name),
        };
        let frames_per_task = match self.get(|t| &t.frames_per_task) {
            None => None,
            Some(v) if *v.get_ref() > 0 => Some(*v.get_ref() as usize),
            Some(v) => {
                return Err(self.source.error(
                    v.span(),
                    format!(
                        "frames_per_task: expected a positive count, found {}",
                        v.get_ref()
                    ),
                ));
            }
        };
        Ok(Job {
            index,
            name,
            line: self.line,
            character,
            motion,
            options,
            out: self.absolute(&out),
            frames_per_task,
            motion_line,
        })
    }

    fn character(&self) -> Result<CharacterInput, ManifestError> {
        let (mesh, _) = self.required("mesh", |t| &t.mesh)?;
        let rig = self.input("rig", |t| &t.rig)?;
        let weights = self.input("weights", |t| &t.weights)?;
        let rig = match (rig, weights) {
            (Some((skeleton, _)), Some((weights, _))) => Some(RigFiles { skeleton, weights }),
            (None, None) => None,
            (Some((_, line)), None) | (None, Some((_, line))) => {
                return Err(ManifestError {
                    file: self.source.path.clone(),
                    line,
                    message:
                        "`rig` and `weights` go together (or leave both out to rig the mesh first)"
                            .into(),
                });
            }
        };
        let joint_map = self.input("joint_map", |t| &t.joint_map)?;
        if let (Some((_, line)), None) = (&joint_map, &rig) {
            return Err(ManifestError {
                file: self.source.path.clone(),
                line: *line,
                message: "`joint_map` goes with `rig` and `weights`".into(),
            });
        }
        Ok(CharacterInput::Obj {
            mesh,
            rig,
            joint_map: joint_map.map(|(p, _)| p),
        })
    }

    fn motion(&self) -> Result<(MotionInput, usize), ManifestError> {
        let (asf, _) = self.required("asf", |t| &t.asf)?;
        let (amc, line) = self.required("amc", |t| &t.amc)?;
        Ok((MotionInput::Acclaim { asf, amc }, line))
    }

    fn options(&self, skinning: Option<&Spanned<String>>) -> Result<JobOptions, ManifestError> {
        let error = |span: Range<usize>, key: &str, e: String| {
            self.source.error(span, format!("{key}: {e}"))
        };
        let size = match self.string(|t| &t.size) {
            None => (512, 512),
            Some((text, span)) => parse_size(&text).map_err(|e| error(span, "size", e))?,
        };
        let frames = match self.string(|t| &t.frames) {
            None => FrameRange::ALL,
            Some((text, span)) => {
                FrameRange::from_str(&text).map_err(|e| error(span, "frames", e.to_string()))?
            }
        };
        let fps = self.get(|t| &t.fps);
        let source_fps = self.get(|t| &t.source_fps);
        let timing = Timing::new(
            source_fps.map_or(crate::rig::motion::DEFAULT_SOURCE_FPS, |v| *v.get_ref()),
            fps.map_or(crate::rig::motion::DEFAULT_FPS, |v| *v.get_ref()),
        )
        .map_err(|e| {
            let span = fps.or(source_fps).map_or(0..0, |v| v.span());
            error(span, "fps", e.to_string())
        })?;
        let skinning = match skinning {
            Some(s) => values::parse(values::SKINNING, s.get_ref())
                .map_err(|e| error(s.span(), "skinning", e))?,
            None => match self.get(|t| &t.skinning) {
                Some(s) => match s.get_ref() {
                    OneOrMany::One(text) => values::parse(values::SKINNING, text)
                        .map_err(|e| error(s.span(), "skinning", e))?,
                    OneOrMany::Many(_) => Skinning::Lbs,
                },
                None => Skinning::Lbs,
            },
        };
        let upload = match self.string(|t| &t.upload) {
            None => UploadPath::default(),
            Some((text, span)) => {
                let upload =
                    UploadPath::parse_name(&text).map_err(|e| error(span.clone(), "upload", e))?;
                upload
                    .palette(skinning)
                    .map_err(|e| error(span, "upload", e))?;
                upload
            }
        };
        Ok(JobOptions {
            size,
            frames,
            timing,
            retarget: self.named("retarget", values::RETARGET, Retarget::Auto, |t| {
                &t.retarget
            })?,
            root_motion: self.named("root_motion", values::ROOT_MOTION, RootMotion::Full, |t| {
                &t.root_motion
            })?,
            camera: self.named("camera", values::CAMERA, None, |t| &t.camera)?,
            skinning,
            overlay: self.named("overlay", values::OVERLAY, Overlay::None, |t| &t.overlay)?,
            shadows: self.named("shadows", values::SHADOWS, true, |t| &t.shadows)?,
            upload,
            up: self.orientation()?,
        })
    }
}

fn valid_name(name: &str) -> bool {
    !name.is_empty()
        && !name.starts_with('.')
        && name
            .chars()
            .all(|c| c.is_ascii_alphanumeric() || matches!(c, '-' | '_' | '.'))
}

/// No two jobs share a name or an output folder: two jobs writing one folder would remove each
/// other's frames.
fn check_unique(source: &Source, jobs: &[Job]) -> Result<(), ManifestError> {
    let mut names: HashMap<&str, &Job> = HashMap::new();
    let mut outs: HashMap<PathBuf, &Job> = HashMap::new();
    for job in jobs {
        if let Some(first) = names.insert(&job.name, job) {
            return Err(ManifestError {
                file: source.path.clone(),
                line: job.line,
                message: format!(
                    "job {} is named {:?}, as job {} (line {}) is; names must differ",
                    job.index, job.name, first.index, first.line
                ),
            });
        }
        if let Some(first) = outs.insert(normalised(&job.out), job) {
            return Err(ManifestError {
                file: source.path.clone(),
                line: job.line,
                message: format!(
                    "job {} ({}) writes to {}, as job {} ({}, line {}) does; give each job its own `out` (\"out/{{name}}\")",
                    job.index,
                    job.name,
                    job.out.display(),
                    first.index,
                    first.name,
                    first.line
                ),
            });
        }
    }
    Ok(())
}
