//! BVH (Biovision hierarchy): a skeleton of joints with offsets and channels, then frames of
//! channel values. See `docs/formats.md`, "BVH".
//!
//! Lenient where it is safe (tabs, CRLF, blank lines, keywords in any case, `Frames:` with or
//! without a space before the colon), strict where data would be lost or misread (a missing
//! brace, an unknown or repeated channel, a frame line with the wrong value count, fewer or
//! more frame lines than `Frames:` declares, a frame time that is not positive). The
//! hierarchy is parsed with an explicit stack, so nesting depth costs heap, not call stack.

use std::fmt::Write as _;
use std::path::{Path, PathBuf};

use glam::DVec3;

use super::error::{FormatError, Warning};
use super::text::{
    FileKind, last_line, numbered_lines, parse_finite, parse_integer, parse_magnitude, quote,
};

/// The highest frame rate accepted (the rig's `--fps` limit, `rig::motion::MAX_FPS`): a frame
/// time under 1e-5 s is a typo, not a capture.
pub const MAX_FRAME_RATE: f64 = 100_000.0;

/// The most channels one joint may have: three positions and three rotations.
pub const MAX_CHANNELS_PER_JOINT: usize = 6;

/// One channel of a joint: what a value of a frame line means.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum Channel {
    Xposition,
    Yposition,
    Zposition,
    Xrotation,
    Yrotation,
    Zrotation,
}

impl Channel {
    /// `Xrotation`, `xrotation`, ... in any case.
    pub fn parse(token: &str) -> Option<Channel> {
        Some(match token.to_ascii_lowercase().as_str() {
            "xposition" => Channel::Xposition,
            "yposition" => Channel::Yposition,
            "zposition" => Channel::Zposition,
            "xrotation" => Channel::Xrotation,
            "yrotation" => Channel::Yrotation,
            "zrotation" => Channel::Zrotation,
            _ => return None,
        })
    }

    /// The name as BVH files spell it.
    pub fn name(self) -> &'static str {
        match self {
            Channel::Xposition => "Xposition",
            Channel::Yposition => "Yposition",
            Channel::Zposition => "Zposition",
            Channel::Xrotation => "Xrotation",
            Channel::Yrotation => "Yrotation",
            Channel::Zrotation => "Zrotation",
        }
    }

    /// 0 = x, 1 = y, 2 = z.
    pub fn axis(self) -> usize {
        match self {
            Channel::Xposition | Channel::Xrotation => 0,
            Channel::Yposition | Channel::Yrotation => 1,
            Channel::Zposition | Channel::Zrotation => 2,
        }
    }

    /// Whether the value is an angle (degrees in the file).
    pub fn is_rotation(self) -> bool {
        matches!(
            self,
            Channel::Xrotation | Channel::Yrotation | Channel::Zrotation
        )
    }
}

/// One joint of the hierarchy. Joints are stored in file order, which puts every parent before
/// its children.
#[derive(Debug, Clone, PartialEq)]
pub struct BvhJoint {
    pub name: String,
    /// Index into [`Bvh::joints`]; `None` for the root.
    pub parent: Option<usize>,
    pub children: Vec<usize>,
    /// The joint's position relative to its parent's, in the parent's rest frame (file units).
    pub offset: DVec3,
    /// In frame-line value order.
    pub channels: Vec<Channel>,
    /// Index of the joint's first value in a frame line.
    pub first_value: usize,
    /// The `End Site` offset, for a joint that has one (the end of a chain).
    pub end_site: Option<DVec3>,
    /// Line of the `ROOT`/`JOINT` keyword.
    pub line: usize,
}

#[derive(Debug, Clone, PartialEq)]
pub struct Bvh {
    pub path: PathBuf,
    /// Joint 0 is the root.
    pub joints: Vec<BvhJoint>,
    /// Seconds per frame (`Frame Time:`), positive.
    pub frame_time: f64,
    /// Values per frame: the sum of every joint's channel count.
    pub channel_count: usize,
    /// `frames * channel_count` values, frame-major, as written (rotations in degrees).
    pub values: Vec<f64>,
    /// Line of each frame.
    pub frame_lines: Vec<usize>,
    pub warnings: Vec<Warning>,
}

text_format! {
    /// Parses BVH text; `path` only names the source in messages.
    Bvh, FileKind::Bvh, parse
}

impl Bvh {
    /// Number of frames.
    pub fn frame_count(&self) -> usize {
        self.frame_lines.len()
    }

    /// The values of frame `i` (`i < frame_count()`).
    pub fn frame(&self, i: usize) -> &[f64] {
        &self.values[i * self.channel_count..(i + 1) * self.channel_count]
    }

    /// Frames per second, from `Frame Time`. A rate within 1e-4 (relative) of a whole number is
    /// taken as that number: `Frame Time: .0083333` is 120 fps written to five digits.
    pub fn frame_rate(&self) -> f64 {
        let fps = 1.0 / self.frame_time;
        let whole = fps.round();
        if whole >= 1.0 && ((fps - whole) / whole).abs() < 1e-4 {
            whole
        } else {
            fps
        }
    }

    /// Joint index by name.
    pub fn joint_index(&self, name: &str) -> Option<usize> {
        self.joints.iter().position(|joint| joint.name == name)
    }
}

/// A token of the hierarchy with its line.
#[derive(Clone, Copy)]
struct Token<'a> {
    line: usize,
    text: &'a str,
}

/// The hierarchy's tokens up to (not including) the `MOTION` line, and the line after it.
fn hierarchy_tokens(text: &str) -> (Vec<Token<'_>>, Option<usize>) {
    let mut tokens = Vec::new();
    for (line, content) in numbered_lines(text) {
        let mut words = content.split_whitespace().peekable();
        if words
            .peek()
            .is_some_and(|w| w.eq_ignore_ascii_case("MOTION"))
        {
            return (tokens, Some(line));
        }
        // `{` and `}` glued to a word (`Hips{`) are still braces.
        for word in words {
            let mut rest = word;
            while !rest.is_empty() {
                let cut = rest.find(['{', '}']).unwrap_or(rest.len());
                let (head, tail) = if cut == 0 {
                    rest.split_at(1)
                } else {
                    rest.split_at(cut)
                };
                tokens.push(Token { line, text: head });
                rest = tail;
            }
        }
    }
    (tokens, None)
}

/// Reads the hierarchy's tokens one at a time, with "expected ..., found ..." errors.
struct Cursor<'a, 'p> {
    tokens: Vec<Token<'a>>,
    at: usize,
    path: &'p Path,
    /// Where "the hierarchy ended" errors point (the MOTION line or the last line).
    end_line: usize,
}

impl<'a> Cursor<'a, '_> {
    fn peek(&self) -> Option<Token<'a>> {
        self.tokens.get(self.at).copied()
    }

    fn next(&mut self, expected: &str) -> Result<Token<'a>, FormatError> {
        match self.peek() {
            Some(token) => {
                self.at += 1;
                Ok(token)
            }
            None => Err(FormatError::at(
                self.path,
                self.end_line,
                format!("expected {expected}, found the end of the hierarchy"),
            )),
        }
    }

    fn keyword(&mut self, keyword: &str, expected: &str) -> Result<Token<'a>, FormatError> {
        let token = self.next(expected)?;
        if token.text.eq_ignore_ascii_case(keyword) {
            Ok(token)
        } else {
            Err(FormatError::at(
                self.path,
                token.line,
                format!("expected {expected}, found {}", quote(token.text)),
            ))
        }
    }

    fn vector(&mut self, what: &str) -> Result<DVec3, FormatError> {
        let mut v = DVec3::ZERO;
        for (axis, name) in ["x", "y", "z"].iter().enumerate() {
            let token = self.next(&format!("the {name} of {what}"))?;
            v[axis] = parse_magnitude(
                token.text,
                self.path,
                token.line,
                &format!("the {name} of {what}"),
            )?;
        }
        Ok(v)
    }
}

/// A joint whose `{` is open, waiting for its `}`.
struct Open {
    joint: usize,
    brace_line: usize,
}

fn parse(text: &str, path: &Path) -> Result<Bvh, FormatError> {
    let (tokens, motion_line) = hierarchy_tokens(text);
    let end_line = motion_line.unwrap_or_else(|| last_line(text));
    let mut cursor = Cursor {
        tokens,
        at: 0,
        path,
        end_line,
    };
    cursor.keyword("HIERARCHY", "`HIERARCHY` at the start of a BVH file")?;
    let joints = parse_hierarchy(&mut cursor)?;
    if let Some(extra) = cursor.peek() {
        let what = if extra.text.eq_ignore_ascii_case("ROOT") {
            "a second `ROOT` (marionette reads one skeleton per file)".to_string()
        } else {
            quote(extra.text)
        };
        return Err(FormatError::at(
            path,
            extra.line,
            format!("expected `MOTION` after the root's closing `}}`, found {what}"),
        ));
    }
    let Some(motion_line) = motion_line else {
        return Err(FormatError::at(
            path,
            end_line,
            "expected `MOTION` (then `Frames:` and `Frame Time:`) after the hierarchy, found the end of the file",
        ));
    };
    let mut bvh = Bvh {
        path: path.to_path_buf(),
        channel_count: joints.iter().map(|j| j.channels.len()).sum(),
        joints,
        frame_time: 0.0,
        values: Vec::new(),
        frame_lines: Vec::new(),
        warnings: Vec::new(),
    };
    parse_motion(text, motion_line, &mut bvh)?;
    Ok(bvh)
}

/// `ROOT name { ... }` with every joint inside, in file order.
fn parse_hierarchy(cursor: &mut Cursor) -> Result<Vec<BvhJoint>, FormatError> {
    let path = cursor.path;
    let mut joints: Vec<BvhJoint> = Vec::new();
    let mut open: Vec<Open> = Vec::new();
    let mut first_value = 0;
    let root = cursor.keyword("ROOT", "`ROOT` and the root joint's name")?;
    open_joint(
        cursor,
        &mut joints,
        &mut open,
        None,
        root.line,
        &mut first_value,
    )?;
    while let Some(&Open { joint, brace_line }) = open.last() {
        let token = cursor.next(&format!(
            "`JOINT`, `End Site` or `}}` closing the `{{` of line {brace_line}"
        ))?;
        match token.text.to_ascii_lowercase().as_str() {
            "joint" => {
                open_joint(
                    cursor,
                    &mut joints,
                    &mut open,
                    Some(joint),
                    token.line,
                    &mut first_value,
                )?;
            }
            "end" => {
                cursor.keyword("Site", "`Site` after `End`")?;
                cursor.keyword("{", "`{` after `End Site`")?;
                cursor.keyword("OFFSET", "`OFFSET` in the `End Site`")?;
                let offset = cursor.vector("the End Site OFFSET")?;
                cursor.keyword("}", "`}` closing the `End Site`")?;
                if joints[joint].end_site.is_some() {
                    return Err(FormatError::at(
                        path,
                        token.line,
                        format!(
                            "expected one `End Site` per joint, found a second in `{}`",
                            joints[joint].name
                        ),
                    ));
                }
                joints[joint].end_site = Some(offset);
            }
            "}" => {
                open.pop();
            }
            "root" => {
                return Err(FormatError::at(
                    path,
                    token.line,
                    format!(
                        "expected `JOINT`, `End Site` or `}}` closing the `{{` of line {brace_line}, found `ROOT` inside the hierarchy"
                    ),
                ));
            }
            _ => {
                return Err(FormatError::at(
                    path,
                    token.line,
                    format!(
                        "expected `JOINT`, `End Site` or `}}` closing the `{{` of line {brace_line}, found {}",
                        quote(token.text)
                    ),
                ));
            }
        }
    }
    Ok(joints)
}

/// After `ROOT`/`JOINT`: the name, `{`, `OFFSET x y z` and `CHANNELS n ...` (either order).
fn open_joint(
    cursor: &mut Cursor,
    joints: &mut Vec<BvhJoint>,
    open: &mut Vec<Open>,
    parent: Option<usize>,
    line: usize,
    first_value: &mut usize,
) -> Result<(), FormatError> {
    let path = cursor.path;
    let name = cursor.next("a joint name")?;
    if name.text == "{" || name.text == "}" {
        return Err(FormatError::at(
            path,
            name.line,
            format!("expected a joint name, found {}", quote(name.text)),
        ));
    }
    if let Some(first) = joints.iter().find(|j| j.name == name.text) {
        return Err(FormatError::at(
            path,
            name.line,
            format!(
                "expected a new joint name, found {} again (first defined on line {})",
                quote(name.text),
                first.line
            ),
        ));
    }
    let brace = cursor.keyword("{", &format!("`{{` after the joint name `{}`", name.text))?;
    let mut offset = None;
    let mut channels: Option<Vec<Channel>> = None;
    while let Some(token) = cursor.peek() {
        if token.text.eq_ignore_ascii_case("OFFSET") && offset.is_none() {
            cursor.at += 1;
            offset = Some(cursor.vector(&format!("the OFFSET of `{}`", name.text))?);
        } else if token.text.eq_ignore_ascii_case("CHANNELS") && channels.is_none() {
            cursor.at += 1;
            channels = Some(parse_channels(cursor, name.text)?);
        } else {
            break;
        }
    }
    let Some(offset) = offset else {
        let found = cursor
            .peek()
            .map_or("the end of the hierarchy".into(), |t| quote(t.text));
        let at = cursor.peek().map_or(cursor.end_line, |t| t.line);
        return Err(FormatError::at(
            path,
            at,
            format!(
                "expected `OFFSET x y z` in joint `{}` (line {line}), found {found}",
                name.text
            ),
        ));
    };
    let channels = channels.unwrap_or_default();
    let index = joints.len();
    if let Some(p) = parent {
        joints[p].children.push(index);
    }
    joints.push(BvhJoint {
        name: name.text.to_string(),
        parent,
        children: Vec::new(),
        offset,
        first_value: *first_value,
        channels,
        end_site: None,
        line,
    });
    *first_value += joints[index].channels.len();
    open.push(Open {
        joint: index,
        brace_line: brace.line,
    });
    Ok(())
}

/// `n` then `n` channel names, each once.
fn parse_channels(cursor: &mut Cursor, joint: &str) -> Result<Vec<Channel>, FormatError> {
    let path = cursor.path;
    let count = cursor.next("the channel count after `CHANNELS`")?;
    let n = parse_integer(count.text, path, count.line, "the channel count")?;
    if !(0..=MAX_CHANNELS_PER_JOINT as i64).contains(&n) {
        return Err(FormatError::at(
            path,
            count.line,
            format!(
                "expected a channel count from 0 to 6 (three positions, three rotations), found {}",
                quote(count.text)
            ),
        ));
    }
    let mut channels = Vec::with_capacity(n as usize);
    for i in 0..n as usize {
        let expected = format!("{n} channel names after `CHANNELS` of `{joint}`");
        let token = cursor.next(&expected)?;
        let Some(channel) = Channel::parse(token.text) else {
            let message = if channel_like(token.text) {
                format!(
                    "expected a channel name (Xposition Yposition Zposition Xrotation Yrotation Zrotation), found {}",
                    quote(token.text)
                )
            } else {
                format!("expected {expected}, found {} after {i}", quote(token.text))
            };
            return Err(FormatError::at(path, token.line, message));
        };
        if channels.contains(&channel) {
            return Err(FormatError::at(
                path,
                token.line,
                format!(
                    "expected each channel once in `{joint}`, found `{}` again",
                    channel.name()
                ),
            ));
        }
        channels.push(channel);
    }
    Ok(channels)
}

/// Whether a token looks like a misspelt channel rather than the next keyword.
fn channel_like(token: &str) -> bool {
    let lower = token.to_ascii_lowercase();
    !matches!(
        lower.as_str(),
        "joint" | "end" | "}" | "{" | "offset" | "channels"
    ) && lower.parse::<f64>().is_err()
}

/// `Frames: n`, `Frame Time: t`, then `n` lines of `channel_count` values.
fn parse_motion(text: &str, motion_line: usize, bvh: &mut Bvh) -> Result<(), FormatError> {
    let path = bvh.path.clone();
    let path = path.as_path();
    let mut lines = numbered_lines(text)
        .skip(motion_line)
        .filter(|(_, line)| !line.trim().is_empty());
    let header = |expected: &str, found: Option<(usize, &str)>| -> FormatError {
        match found {
            Some((line, content)) => FormatError::at(
                path,
                line,
                format!("expected {expected}, found {}", quote(content.trim())),
            ),
            None => FormatError::at(
                path,
                last_line(text),
                format!("expected {expected}, found the end of the file"),
            ),
        }
    };
    let frames_line = lines.next();
    let declared = match frames_line.and_then(|(_, l)| header_value(l, &["frames"])) {
        Some(value) => {
            let (line, _) = frames_line.unwrap_or((motion_line, ""));
            let n = parse_integer(value, path, line, "the frame count after `Frames:`")?;
            if n < 0 {
                return Err(FormatError::at(
                    path,
                    line,
                    format!(
                        "expected a frame count of 0 or more, found {}",
                        quote(value)
                    ),
                ));
            }
            (n as u64, line)
        }
        None => return Err(header("`Frames: N` after `MOTION`", frames_line)),
    };
    let time_line = lines.next();
    match time_line.and_then(|(_, l)| header_value(l, &["frame", "time"])) {
        Some(value) => {
            let (line, _) = time_line.unwrap_or((motion_line, ""));
            let t = parse_finite(
                value,
                path,
                line,
                "the seconds per frame after `Frame Time:`",
            )?;
            if t <= 0.0 || 1.0 / t > MAX_FRAME_RATE {
                return Err(FormatError::at(
                    path,
                    line,
                    format!(
                        "expected a positive frame time of at least 1e-5 s (100000 fps), found {}",
                        quote(value)
                    ),
                ));
            }
            bvh.frame_time = t;
        }
        None => return Err(header("`Frame Time: SECONDS` after `Frames:`", time_line)),
    }
    for (line, content) in lines {
        read_frame(bvh, line, content, declared)?;
    }
    let found = bvh.frame_lines.len() as u64;
    if found != declared.0 {
        let at = bvh.frame_lines.last().copied().unwrap_or(declared.1);
        return Err(frame_count_error(path, at, declared, &found.to_string()));
    }
    Ok(())
}

/// The frame lines do not match `declared` (`Frames:`'s count and line): `found` of them
/// (a count, or "more" at the first line past it), reported at `line`.
fn frame_count_error(path: &Path, line: usize, declared: (u64, usize), found: &str) -> FormatError {
    let (count, header) = declared;
    FormatError::at(
        path,
        line,
        format!("expected {count} frame lines (`Frames: {count}` on line {header}), found {found}"),
    )
}

/// The value after `Frames:` or `Frame Time:`, whatever the spacing around the colon; `None`
/// when the line is not that header.
fn header_value<'a>(line: &'a str, words: &[&str]) -> Option<&'a str> {
    let mut rest = line.trim_start();
    for word in words {
        let head = rest.get(..word.len())?;
        if !head.eq_ignore_ascii_case(word) {
            return None;
        }
        rest = rest[word.len()..].trim_start();
    }
    let rest = rest.strip_prefix(':')?.trim();
    let mut tokens = rest.split_whitespace();
    let value = tokens.next()?;
    tokens.next().is_none().then_some(value)
}

/// One frame line: exactly `channel_count` finite values of plausible magnitude.
fn read_frame(
    bvh: &mut Bvh,
    line: usize,
    content: &str,
    declared: (u64, usize),
) -> Result<(), FormatError> {
    let path = bvh.path.as_path();
    if bvh.frame_lines.len() as u64 == declared.0 {
        return Err(frame_count_error(path, line, declared, "more"));
    }
    let start = bvh.values.len();
    let mut count = 0;
    for token in content.split_whitespace() {
        count += 1;
        if count > bvh.channel_count {
            continue;
        }
        let what = value_name(&bvh.joints, count - 1);
        match parse_magnitude(token, path, line, &what) {
            Ok(value) => bvh.values.push(value),
            Err(error) => {
                bvh.values.truncate(start);
                return Err(error);
            }
        }
    }
    if count != bvh.channel_count {
        bvh.values.truncate(start);
        return Err(FormatError::at(
            path,
            line,
            format!(
                "expected {} values in frame {} (one per channel of the hierarchy), found {count}",
                bvh.channel_count,
                bvh.frame_lines.len() + 1
            ),
        ));
    }
    bvh.frame_lines.push(line);
    Ok(())
}

/// "value 5 (Zrotation of `Hips`)", for messages.
fn value_name(joints: &[BvhJoint], index: usize) -> String {
    let joint = joints
        .iter()
        .rev()
        .find(|j| j.first_value <= index && index < j.first_value + j.channels.len());
    match joint {
        Some(j) => format!(
            "value {} ({} of `{}`)",
            index + 1,
            j.channels[index - j.first_value].name(),
            j.name
        ),
        None => format!("value {}", index + 1),
    }
}

/// Writes BVH text that [`Bvh::parse`] reads back to the same values: numbers in the shortest
/// form that reads back to the same `f64`, tabs for indentation, LF line ends.
pub fn write_bvh(bvh: &Bvh) -> String {
    use super::text::number;
    let vec = |v: DVec3| format!("{} {} {}", number(v.x), number(v.y), number(v.z));
    let mut out = String::with_capacity(bvh.values.len() * 12 + bvh.joints.len() * 120);
    out.push_str("HIERARCHY\n");
    // Depth-first with an explicit stack: (joint, depth, whether its body is written).
    let mut stack: Vec<(usize, usize, bool)> = Vec::new();
    if !bvh.joints.is_empty() {
        stack.push((0, 0, false));
    }
    while let Some((j, depth, done)) = stack.pop() {
        let joint = &bvh.joints[j];
        let indent = "\t".repeat(depth);
        if done {
            if let Some(end) = joint.end_site {
                let _ = writeln!(out, "{indent}\tEnd Site");
                let _ = writeln!(out, "{indent}\t{{");
                let _ = writeln!(out, "{indent}\t\tOFFSET {}", vec(end));
                let _ = writeln!(out, "{indent}\t}}");
            }
            let _ = writeln!(out, "{indent}}}");
            continue;
        }
        let keyword = if joint.parent.is_none() {
            "ROOT"
        } else {
            "JOINT"
        };
        let _ = writeln!(out, "{indent}{keyword} {}", joint.name);
        let _ = writeln!(out, "{indent}{{");
        let _ = writeln!(out, "{indent}\tOFFSET {}", vec(joint.offset));
        let names: Vec<&str> = joint.channels.iter().map(|c| c.name()).collect();
        let _ = writeln!(
            out,
            "{indent}\tCHANNELS {} {}",
            names.len(),
            names.join(" ")
        );
        stack.push((j, depth, true));
        for &child in joint.children.iter().rev() {
            stack.push((child, depth + 1, false));
        }
    }
    let _ = writeln!(out, "MOTION");
    let _ = writeln!(out, "Frames: {}", bvh.frame_count());
    let _ = writeln!(out, "Frame Time: {}", number(bvh.frame_time));
    for i in 0..bvh.frame_count() {
        let values: Vec<String> = bvh.frame(i).iter().map(|&v| number(v)).collect();
        out.push_str(&values.join(" "));
        out.push('\n');
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    const SMALL: &str = "HIERARCHY\r\nROOT Hips\r\n{\r\n\tOFFSET 0 0 0\r\n\tCHANNELS 6 Xposition Yposition Zposition Zrotation Yrotation Xrotation\r\n\tJOINT Leg\r\n\t{\r\n\t\tOFFSET 1 -2 0\r\n\t\tCHANNELS 6 Xposition Yposition Zposition Xrotation Yrotation Zrotation\r\n\t\tEnd Site\r\n\t\t{\r\n\t\t\tOFFSET 0 -3 0\r\n\t\t}\r\n\t}\r\n}\r\nMOTION\r\nFrames: 2\r\nFrame Time: 0.0333333\r\n1 2 3 10 20 30 1 -2 0 0 0 45\r\n4 5 6 0 0 0 1 -2 0 0 0 0\r\n\r\n\r\n";

    fn path() -> &'static Path {
        Path::new("t.bvh")
    }

    #[test]
    fn reads_tabs_crlf_six_channel_joints_and_trailing_blank_lines() {
        let bvh = Bvh::parse(SMALL, path()).unwrap();
        assert_eq!(bvh.joints.len(), 2);
        assert_eq!(bvh.joints[1].parent, Some(0));
        assert_eq!(bvh.joints[1].offset, DVec3::new(1.0, -2.0, 0.0));
        assert_eq!(bvh.joints[1].end_site, Some(DVec3::new(0.0, -3.0, 0.0)));
        assert_eq!(bvh.joints[1].first_value, 6);
        assert_eq!(bvh.joints[1].channels[3], Channel::Xrotation);
        assert_eq!(bvh.channel_count, 12);
        assert_eq!(bvh.frame_count(), 2);
        assert_eq!(bvh.frame(1)[0], 4.0);
        assert_eq!(bvh.frame_lines, vec![19, 20]);
        // 1 / 0.0333333 = 30.00003: a whole rate written to six digits.
        assert_eq!(bvh.frame_rate(), 30.0);
    }

    #[test]
    fn written_text_reads_back_to_the_same_values() {
        let bvh = Bvh::parse(SMALL, path()).unwrap();
        let again = Bvh::parse(&write_bvh(&bvh), path()).unwrap();
        assert_eq!(again.joints, bvh.joints);
        assert_eq!(again.values, bvh.values);
        assert_eq!(again.frame_time, bvh.frame_time);
    }

    fn error(text: &str) -> FormatError {
        Bvh::parse(text, path()).unwrap_err()
    }

    /// `SMALL` with `from` replaced by `to` is refused at `line` with a message that contains
    /// each of `words`.
    fn assert_refused(from: &str, to: &str, line: usize, words: &[&str]) {
        let e = error(&SMALL.replace(from, to));
        assert_eq!(e.line, Some(line), "{e}");
        for word in words {
            assert!(e.message.contains(word), "{e}");
        }
    }

    #[test]
    fn a_missing_brace_names_the_open_one() {
        let (from, to) = ("\t}\r\n}\r\nMOTION", "\t}\r\nMOTION");
        assert_refused(from, to, 15, &["closing the `{` of line 3"]);
    }

    #[test]
    fn an_unknown_channel_is_named() {
        let (from, to) = ("Zrotation Yrotation Xrotation", "Zrotation Wrotation X");
        assert_refused(from, to, 5, &["`Wrotation`"]);
    }

    #[test]
    fn a_frame_short_by_one_value_names_both_counts() {
        let (from, to) = ("4 5 6 0 0 0 1 -2 0 0 0 0", "4 5 6 0 0 0 1 -2 0 0 0");
        assert_refused(from, to, 20, &["expected 12 values", "found 11"]);
    }

    #[test]
    fn fewer_frame_lines_than_declared_is_an_error() {
        let words = ["expected 3 frame lines", "found 2"];
        assert_refused("Frames: 2", "Frames: 3", 20, &words);
        assert_refused("Frames: 2", "Frames: 1", 20, &[]);
    }

    #[test]
    fn a_zero_or_negative_frame_time_is_an_error() {
        for bad in ["0", "-0.01", "1e-9"] {
            assert_refused("0.0333333", bad, 18, &["positive frame time"]);
        }
    }

    #[test]
    fn implausible_values_are_errors() {
        assert_refused("OFFSET 1 -2 0", "OFFSET 1e300 -2 0", 8, &[]);
        let e = error(&SMALL.replace("4 5 6", "4 1e30 6"));
        assert!(e.message.contains("Yposition of `Hips`"), "{e}");
    }

    #[test]
    fn a_second_root_and_a_missing_motion_are_errors() {
        let two = SMALL.replace("MOTION", "ROOT B\r\n{\r\nOFFSET 0 0 0\r\n}\r\nMOTION");
        assert!(error(&two).message.contains("second `ROOT`"));
        let cut = &SMALL[..SMALL.find("MOTION").unwrap()];
        assert!(error(cut).message.contains("expected `MOTION`"));
    }

    #[test]
    fn an_asf_gets_a_hint() {
        let e = error(":version 1.10\n:name x\n:bonedata\n");
        assert!(e.hint.is_some_and(|h| h.contains("ASF")));
    }
}
