//! glTF animation clips and their interpolation (glTF 2.0, "Animations"; docs/gltf.md,
//! "Interpolation").
//!
//! A channel moves one property (translation, rotation or scale) of one node, from its
//! sampler's key times and values. Before the first key the first value holds, after the last
//! the last. Between keys `t_k <= t < t_k+1`, with `d = t_k+1 - t_k` and `s = (t - t_k) / d`:
//!
//! - STEP: `v_k`;
//! - LINEAR: `(1 - s) v_k + s v_k+1`, rotations by slerp (the shorter arc);
//! - CUBICSPLINE (Hermite, each key holding in-tangent `a`, value `v`, out-tangent `b`):
//!   `(2s³ - 3s² + 1) v_k + (s³ - 2s² + s) d b_k + (-2s³ + 3s²) v_k+1 + (s³ - s²) d a_k+1`,
//!   the tangents scaled by the key interval `d`; rotations are normalised after.
//!
//! Morph-target (`weights`) channels are noted and skipped.

use glam::{DQuat, DVec3, DVec4};

use crate::formats::error::FormatError;
use crate::formats::text::MAX_MAGNITUDE;

use super::scene::Reading;

#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Property {
    Translation,
    Rotation,
    Scale,
}

#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Interpolation {
    Step,
    Linear,
    CubicSpline,
}

impl Interpolation {
    pub fn name(self) -> &'static str {
        match self {
            Interpolation::Step => "STEP",
            Interpolation::Linear => "LINEAR",
            Interpolation::CubicSpline => "CUBICSPLINE",
        }
    }
}

/// One animated property of one node.
#[derive(Clone, Debug)]
pub struct Channel {
    pub node: usize,
    pub property: Property,
    pub interpolation: Interpolation,
    /// Key times in seconds, strictly increasing.
    pub times: Vec<f64>,
    /// One value per key (xyz in the first three components for translation and scale,
    /// xyzw for rotation); CUBICSPLINE holds three per key: in-tangent, value, out-tangent.
    pub values: Vec<DVec4>,
}

/// A named animation: its channels and the time range they span.
#[derive(Clone, Debug)]
pub struct Clip {
    pub name: String,
    pub channels: Vec<Channel>,
    pub start: f64,
    pub end: f64,
}

impl Clip {
    pub fn duration(&self) -> f64 {
        self.end - self.start
    }

    /// The number of output frames at `fps` over the clip's range, both ends included.
    pub fn frame_count(&self, fps: f64) -> usize {
        (self.duration() * fps + 1e-9).floor() as usize + 1
    }

    /// The time of output frame `i` at `fps`: from the frame index, never a clock.
    pub fn frame_time(&self, i: usize, fps: f64) -> f64 {
        (self.start + i as f64 / fps).min(self.end)
    }
}

impl Channel {
    fn value(&self, key: usize) -> DVec4 {
        match self.interpolation {
            Interpolation::CubicSpline => self.values[3 * key + 1],
            _ => self.values[key],
        }
    }

    /// The channel's value at time `t`.
    pub fn sample(&self, t: f64) -> DVec4 {
        let last = self.times.len() - 1;
        if t <= self.times[0] {
            return self.finish(self.value(0));
        }
        if t >= self.times[last] {
            return self.finish(self.value(last));
        }
        // The key interval holding t: times[k] <= t < times[k + 1].
        let k = self.times.partition_point(|&x| x <= t) - 1;
        let d = self.times[k + 1] - self.times[k];
        let s = (t - self.times[k]) / d;
        let value = match self.interpolation {
            Interpolation::Step => self.value(k),
            Interpolation::Linear => {
                let (a, b) = (self.value(k), self.value(k + 1));
                if self.property == Property::Rotation {
                    let qa = DQuat::from_vec4(a);
                    let qb = DQuat::from_vec4(b);
                    DVec4::from(qa.slerp(qb, s))
                } else {
                    a.lerp(b, s)
                }
            }
            Interpolation::CubicSpline => {
                let v0 = self.values[3 * k + 1];
                let b0 = self.values[3 * k + 2];
                let a1 = self.values[3 * (k + 1)];
                let v1 = self.values[3 * (k + 1) + 1];
                let (s2, s3) = (s * s, s * s * s);
                v0 * (2.0 * s3 - 3.0 * s2 + 1.0)
                    + b0 * (d * (s3 - 2.0 * s2 + s))
                    + v1 * (-2.0 * s3 + 3.0 * s2)
                    + a1 * (d * (s3 - s2))
            }
        };
        self.finish(value)
    }

    fn finish(&self, value: DVec4) -> DVec4 {
        if self.property == Property::Rotation {
            value.normalize_or(DVec4::W)
        } else {
            value
        }
    }

    /// Writes the channel's value at `t` into a node's translation, rotation or scale.
    pub fn apply(&self, t: f64, translation: &mut DVec3, rotation: &mut DQuat, scale: &mut DVec3) {
        let v = self.sample(t);
        match self.property {
            Property::Translation => *translation = v.truncate(),
            Property::Rotation => *rotation = DQuat::from_vec4(v),
            Property::Scale => *scale = v.truncate(),
        }
    }
}

pub fn read_clips(r: &Reading<'_>, notes: &mut Vec<String>) -> Result<Vec<Clip>, FormatError> {
    let mut clips = Vec::new();
    let mut with_weights = Vec::new();
    for animation in r.document.animations() {
        let name = animation
            .name()
            .map(str::to_string)
            .unwrap_or_else(|| format!("animation {}", animation.index()));
        let mut channels = Vec::new();
        let mut skipped_weights = 0;
        let json = &r.document.as_json().animations[animation.index()];
        for channel in animation.channels() {
            let label = format!("animation {name} channel {}", channel.index());
            let property = match target_path(r, &json.channels[channel.index()].target, &label)? {
                gltf::animation::Property::Translation => Property::Translation,
                gltf::animation::Property::Rotation => Property::Rotation,
                gltf::animation::Property::Scale => Property::Scale,
                gltf::animation::Property::MorphTargetWeights => {
                    skipped_weights += 1;
                    continue;
                }
            };
            channels.push(read_channel(r, &channel, property, &label)?);
        }
        if skipped_weights > 0 {
            with_weights.push(name.clone());
        }
        let start = channels
            .iter()
            .map(|c| c.times[0])
            .fold(f64::INFINITY, f64::min);
        let end = channels
            .iter()
            .map(|c| c.times[c.times.len() - 1])
            .fold(f64::NEG_INFINITY, f64::max);
        let (start, end) = if channels.is_empty() {
            (0.0, 0.0)
        } else {
            (start, end)
        };
        clips.push(Clip {
            name,
            channels,
            start,
            end,
        });
    }
    if !with_weights.is_empty() {
        notes.push(format!(
            "morph-target weight channels are not applied (animations {})",
            with_weights.join(", ")
        ));
    }
    Ok(clips)
}

/// A channel's target path, once its node is known to exist. gltf-json 1.4 validates an
/// animation's samplers but not its channels' targets, and the `gltf` wrappers unwrap both
/// (`target().node()`, `target().property()`), so a bad one would panic there: found by
/// `make fuzz` (the gltf target), checked here first.
fn target_path(
    r: &Reading<'_>,
    target: &gltf::json::animation::Target,
    label: &str,
) -> Result<gltf::animation::Property, FormatError> {
    let nodes = r.document.nodes().len();
    if target.node.value() >= nodes {
        return Err(r.error(format!(
            "{label}: expected a target node below {nodes} (the file has {nodes} nodes), found node {}",
            target.node.value()
        )));
    }
    match target.path {
        gltf::json::validation::Checked::Valid(path) => Ok(path),
        gltf::json::validation::Checked::Invalid => Err(r.error(format!(
            "{label}: expected a target path of translation, rotation, scale or weights"
        ))),
    }
}

fn read_channel(
    r: &Reading<'_>,
    channel: &gltf::animation::Channel<'_>,
    property: Property,
    label: &str,
) -> Result<Channel, FormatError> {
    let sampler = channel.sampler();
    let interpolation = match sampler.interpolation() {
        gltf::animation::Interpolation::Step => Interpolation::Step,
        gltf::animation::Interpolation::Linear => Interpolation::Linear,
        gltf::animation::Interpolation::CubicSpline => Interpolation::CubicSpline,
    };
    let input = r.read(&sampler.input(), &format!("key times of {label}"))?;
    let output = r.read(&sampler.output(), &format!("key values of {label}"))?;
    let times = input.values;
    if times.is_empty() {
        return Err(r.error(format!("{label}: expected at least one key, found none")));
    }
    for (k, pair) in times.windows(2).enumerate() {
        if !(pair[1] > pair[0]) {
            return Err(r.error(format!(
                "{label}: expected strictly increasing key times, found {} then {} at key {}",
                pair[0],
                pair[1],
                k + 1
            )));
        }
    }
    if let Some(t) = times
        .iter()
        .find(|t| !t.is_finite() || t.abs() > MAX_MAGNITUDE)
    {
        return Err(r.error(format!(
            "{label}: expected finite key times of at most 1e6 s, found {t:e}"
        )));
    }
    let width = match property {
        Property::Rotation => 4,
        _ => 3,
    };
    let per_key = match interpolation {
        Interpolation::CubicSpline => 3,
        _ => 1,
    };
    if output.components != width || output.count() != times.len() * per_key {
        return Err(r.error(format!(
            "{label}: expected {} {}-component values for {} keys ({}), found {} of {} components",
            times.len() * per_key,
            width,
            times.len(),
            interpolation.name(),
            output.count(),
            output.components
        )));
    }
    if let Some(v) = output
        .values
        .iter()
        .find(|v| !v.is_finite() || v.abs() > MAX_MAGNITUDE)
    {
        return Err(r.error(format!(
            "{label}: expected finite key values of magnitude at most 1e6, found {v:e}"
        )));
    }
    let values = (0..output.count())
        .map(|i| {
            let e = output.element(i);
            DVec4::new(e[0], e[1], e[2], if width == 4 { e[3] } else { 0.0 })
        })
        .collect();
    Ok(Channel {
        node: channel.target().node().index(),
        property,
        interpolation,
        times,
        values,
    })
}
