//! What a task runs: the jobs split into units (a whole job, or a part of a long one by output
//! frames), each with an index, and the shard `K/N` that picks the units whose index is
//! K mod N (docs/batch.md, "How the index maps to jobs").

use std::ops::Range;
use std::path::PathBuf;
use std::str::FromStr;

use crate::formats::amc::Amc;
use crate::formats::asf::Asf;
use crate::rig::{Motion, Skeleton};

use super::jobs::{Job, MotionInput};
use super::manifest::{ManifestError, Source};

/// One unit of work: a job, or one part of it.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct Unit {
    /// The unit's index: what `--shard` and the array index select.
    pub index: usize,
    /// The job's index in the expanded list.
    pub job: usize,
    pub part: Part,
}

#[derive(Clone, Debug, PartialEq, Eq)]
pub enum Part {
    /// Every frame of the job, written as `render` writes them (the folder is the job's own).
    Whole,
    /// Output frames `range` of the job's `total`, beside the other parts in the job's folder.
    Frames { range: Range<usize>, total: usize },
}

impl Unit {
    /// `name` for a whole job, `name[100..200]` for a part.
    pub fn label(&self, jobs: &[Job]) -> String {
        let name = jobs.get(self.job).map_or("?", |j| j.name.as_str());
        match &self.part {
            Part::Whole => name.to_string(),
            Part::Frames { range, .. } => format!("{name}[{}..{}]", range.start, range.end),
        }
    }

    /// The record of a finished unit: `done.json`, or `done.00100-00200.json` for a part.
    pub fn done_file(&self, job: &Job) -> PathBuf {
        job.out.join(self.file_name("done"))
    }

    /// The record of a failed unit, removed when it succeeds: `failed.json` or
    /// `failed.00100-00200.json`.
    pub fn failed_file(&self, job: &Job) -> PathBuf {
        job.out.join(self.file_name("failed"))
    }

    fn file_name(&self, stem: &str) -> String {
        match &self.part {
            Part::Whole => format!("{stem}.json"),
            Part::Frames { range, .. } => {
                format!("{stem}.{:05}-{:05}.json", range.start, range.end)
            }
        }
    }
}

/// The units of `jobs`, in job order, numbered from 0. A job with `frames_per_task` is cut
/// into consecutive parts of that many output frames (the last may be shorter), which needs
/// its clip read to count its frames; the other jobs are one unit each, unread.
pub fn units(source: &Source, jobs: &[Job]) -> Result<Vec<Unit>, ManifestError> {
    let mut units = Vec::new();
    for job in jobs {
        let Some(per_task) = job.frames_per_task else {
            units.push(Unit {
                index: units.len(),
                job: job.index,
                part: Part::Whole,
            });
            continue;
        };
        let total = output_frame_count(job).map_err(|message| ManifestError {
            file: source.path.clone(),
            line: job.motion_line,
            message: format!("job {} ({}): {message}", job.index, job.name),
        })?;
        let mut start = 0;
        while start < total {
            let end = (start + per_task).min(total);
            units.push(Unit {
                index: units.len(),
                job: job.index,
                part: Part::Frames {
                    range: start..end,
                    total,
                },
            });
            start = end;
        }
    }
    Ok(units)
}

/// How many output frames the job renders: its clip's selected frames at its timing, as
/// `Character::frame_count` counts them.
pub fn output_frame_count(job: &Job) -> Result<usize, String> {
    match &job.motion {
        MotionInput::Acclaim { asf, amc } => {
            let asf = Asf::load(asf).map_err(|e| e.to_string())?;
            let amc = Amc::load(amc, &asf).map_err(|e| e.to_string())?;
            let skeleton = Skeleton::from_asf(&asf).map_err(|e| e.to_string())?;
            let motion =
                Motion::from_amc(&skeleton, &amc, job.options.frames).map_err(|e| e.to_string())?;
            Ok(motion.sample_count(&job.options.timing))
        }
    }
}

/// `--shard K/N`: this task is shard K of N and runs the units whose index is K mod N.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Shard {
    pub index: usize,
    pub count: usize,
}

impl Shard {
    /// Every unit (no `--shard`, no array variables).
    pub const ALL: Shard = Shard { index: 0, count: 1 };

    pub fn new(index: usize, count: usize) -> Result<Shard, String> {
        if count == 0 {
            return Err("N must be at least 1".into());
        }
        if index >= count {
            return Err(format!(
                "K must be below N: shards are numbered 0 to {} of {count}",
                count - 1
            ));
        }
        Ok(Shard { index, count })
    }

    pub fn takes(&self, unit: &Unit) -> bool {
        unit.index % self.count == self.index
    }

    /// The shard given by a scheduler's variables, and which ones gave it: Slurm's array
    /// (`SLURM_ARRAY_TASK_ID` counted from `SLURM_ARRAY_TASK_MIN` in steps of
    /// `SLURM_ARRAY_TASK_STEP`, of `SLURM_ARRAY_TASK_COUNT`), or Kubernetes' Indexed Job
    /// (`JOB_COMPLETION_INDEX` of `count`, the Job's `completions`). `None` without either.
    pub fn from_env(
        count: Option<usize>,
        var: impl Fn(&str) -> Option<String>,
    ) -> Result<Option<(Shard, String)>, String> {
        let number = |name: &str| -> Result<Option<usize>, String> {
            match var(name) {
                None => Ok(None),
                Some(text) => text
                    .trim()
                    .parse()
                    .map(Some)
                    .map_err(|_| format!("{name}={text:?} is not a whole number")),
            }
        };
        if let Some(id) = number("SLURM_ARRAY_TASK_ID")? {
            let total = number("SLURM_ARRAY_TASK_COUNT")?
                .ok_or("SLURM_ARRAY_TASK_ID is set but SLURM_ARRAY_TASK_COUNT is not")?;
            let min = number("SLURM_ARRAY_TASK_MIN")?.unwrap_or(0);
            let step = number("SLURM_ARRAY_TASK_STEP")?.unwrap_or(1).max(1);
            let offset = id.checked_sub(min).filter(|o| o % step == 0).ok_or_else(|| {
                format!(
                    "SLURM_ARRAY_TASK_ID={id} is not in the array that starts at {min} in steps of {step}"
                )
            })?;
            let shard = Shard::new(offset / step, total).map_err(|e| {
                format!("SLURM_ARRAY_TASK_ID={id} of SLURM_ARRAY_TASK_COUNT={total}: {e}")
            })?;
            let how = format!("SLURM_ARRAY_TASK_ID={id} of SLURM_ARRAY_TASK_COUNT={total}");
            return Ok(Some((shard, how)));
        }
        if let Some(index) = number("JOB_COMPLETION_INDEX")? {
            let count = count.ok_or(
                "JOB_COMPLETION_INDEX is set: give the Job's completions as --shard-count N",
            )?;
            let shard = Shard::new(index, count).map_err(|e| {
                format!("JOB_COMPLETION_INDEX={index} of --shard-count {count}: {e}")
            })?;
            return Ok(Some((
                shard,
                format!("JOB_COMPLETION_INDEX={index} of {count}"),
            )));
        }
        Ok(None)
    }
}

impl FromStr for Shard {
    type Err = String;

    fn from_str(text: &str) -> Result<Shard, String> {
        let (k, n) = text
            .split_once('/')
            .ok_or_else(|| format!("expected K/N such as 0/4, found {text:?}"))?;
        let parse = |s: &str| {
            s.trim()
                .parse::<usize>()
                .map_err(|_| format!("expected K/N such as 0/4, found {text:?}"))
        };
        Shard::new(parse(k)?, parse(n)?)
    }
}

impl std::fmt::Display for Shard {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "{}/{}", self.index, self.count)
    }
}

#[cfg(test)]
mod tests {
    use super::{Part, Shard, Unit};
    use std::collections::HashMap;

    fn unit(index: usize) -> Unit {
        Unit {
            index,
            job: index,
            part: Part::Whole,
        }
    }

    #[test]
    fn the_shards_of_n_cover_every_unit_once() {
        let count = 3;
        let shards: Vec<Shard> = (0..count).map(|k| Shard::new(k, count).unwrap()).collect();
        for i in 0..10 {
            let takers = shards.iter().filter(|s| s.takes(&unit(i))).count();
            assert_eq!(takers, 1, "unit {i}");
        }
        assert!(shards[1].takes(&unit(4)));
    }

    #[test]
    fn shard_k_of_n_is_refused_when_k_is_not_below_n() {
        assert_eq!(
            "3/3".parse::<Shard>(),
            Err("K must be below N: shards are numbered 0 to 2 of 3".to_string())
        );
        assert!("0/0".parse::<Shard>().is_err());
        assert!("1-3".parse::<Shard>().is_err());
        assert_eq!("2/3".parse::<Shard>(), Ok(Shard { index: 2, count: 3 }));
    }

    #[test]
    fn a_slurm_array_from_one_in_steps_of_two_maps_to_shards_from_zero() {
        // --array=1-7:2 is tasks 1, 3, 5, 7: four tasks, the third being 5.
        let env: HashMap<&str, &str> = [
            ("SLURM_ARRAY_TASK_ID", "5"),
            ("SLURM_ARRAY_TASK_COUNT", "4"),
            ("SLURM_ARRAY_TASK_MIN", "1"),
            ("SLURM_ARRAY_TASK_STEP", "2"),
        ]
        .into();
        let (shard, _) = Shard::from_env(None, |k| env.get(k).map(|v| v.to_string()))
            .unwrap()
            .unwrap();
        assert_eq!(shard, Shard { index: 2, count: 4 });
    }

    #[test]
    fn a_kubernetes_index_needs_the_shard_count() {
        let env: HashMap<&str, &str> = [("JOB_COMPLETION_INDEX", "3")].into();
        let var = |k: &str| env.get(k).map(|v| v.to_string());
        assert!(Shard::from_env(None, var).is_err());
        let (shard, _) = Shard::from_env(Some(5), var).unwrap().unwrap();
        assert_eq!(shard, Shard { index: 3, count: 5 });
        assert!(Shard::from_env(Some(3), var).is_err());
        assert_eq!(Shard::from_env(None, |_| None), Ok(None));
    }
}
