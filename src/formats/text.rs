//! Text handling shared by the readers: decoding with a line number for invalid UTF-8, line
//! iteration that tolerates CRLF, number parsing with messages that say what was found, and
//! a guess at what kind of file a text is, for hints when a user passes the wrong file.

use std::path::Path;

use super::error::FormatError;

/// The longest token quoted in a message; longer ones are cut (a 10 MB line stays readable).
const MAX_QUOTED_CHARS: usize = 40;

/// Reads a file as text. Errors name the file; invalid UTF-8 names the line it is on.
pub fn read_text(path: &Path) -> Result<String, FormatError> {
    use std::io::Read;
    let cannot = |error: std::io::Error| {
        FormatError::whole_file(path, format!("cannot read the file: {error}"))
    };
    let file = std::fs::File::open(path).map_err(cannot)?;
    // At most MAX_FILE_BYTES are read: a device such as /dev/zero, or a runaway file, is an
    // error instead of an allocation without bound.
    let mut bytes = Vec::new();
    file.take(MAX_FILE_BYTES + 1)
        .read_to_end(&mut bytes)
        .map_err(cannot)?;
    if bytes.len() as u64 > MAX_FILE_BYTES {
        return Err(FormatError::whole_file(
            path,
            format!(
                "expected a text file of at most {} MiB, found more",
                MAX_FILE_BYTES >> 20
            ),
        ));
    }
    decode(&bytes, path).map(str::to_owned)
}

/// The largest input file read (1 GiB; the largest real inputs are under 1 MiB).
pub const MAX_FILE_BYTES: u64 = 1 << 30;

/// Bytes to text: UTF-8, a leading byte-order mark dropped. Invalid UTF-8 is an error on the
/// line holding the first bad byte.
pub fn decode<'a>(bytes: &'a [u8], path: &Path) -> Result<&'a str, FormatError> {
    let bytes = bytes.strip_prefix(b"\xEF\xBB\xBF").unwrap_or(bytes);
    std::str::from_utf8(bytes).map_err(|error| {
        let good = &bytes[..error.valid_up_to()];
        let line = 1 + good.iter().filter(|&&b| b == b'\n').count();
        FormatError::at(
            path,
            line,
            format!(
                "expected UTF-8 text, found the byte 0x{:02x} (column {})",
                bytes.get(error.valid_up_to()).copied().unwrap_or(0),
                1 + good.iter().rev().take_while(|&&b| b != b'\n').count()
            ),
        )
    })
}

/// Lines numbered from 1, with a trailing `\r` removed (CRLF files read like LF ones).
pub fn numbered_lines(text: &str) -> impl Iterator<Item = (usize, &str)> {
    text.split('\n')
        .enumerate()
        .map(|(i, line)| (i + 1, line.strip_suffix('\r').unwrap_or(line)))
}

/// The number of the last line that holds anything, at least 1: where "the file ended before
/// ..." errors point.
pub fn last_line(text: &str) -> usize {
    let trimmed = text.trim_end();
    1 + trimmed.bytes().filter(|&b| b == b'\n').count()
}

/// The text before a `#` comment.
pub fn strip_comment(line: &str) -> &str {
    match line.find('#') {
        Some(at) => &line[..at],
        None => line,
    }
}

/// A token for a message: back-quoted, cut to a readable length.
pub fn quote(token: &str) -> String {
    let mut chars = token.char_indices();
    match chars.nth(MAX_QUOTED_CHARS) {
        None => format!("`{token}`"),
        Some((cut, _)) => format!(
            "`{}...` ({} characters)",
            &token[..cut],
            token.chars().count()
        ),
    }
}

/// A finite number, or an error saying what was there instead.
pub fn parse_finite(token: &str, path: &Path, line: usize, what: &str) -> Result<f64, FormatError> {
    match token.parse::<f64>() {
        Ok(value) if value.is_finite() => Ok(value),
        Ok(_) => Err(FormatError::at(
            path,
            line,
            format!("expected {what} (a finite number), found {}", quote(token)),
        )),
        Err(_) => Err(FormatError::at(
            path,
            line,
            format!("expected {what} (a number), found {}", quote(token)),
        )),
    }
}

/// The largest coordinate, length or translation magnitude a reader accepts, in the file's own
/// units (docs/formats.md, "Plausibility"). The renderer works in f32, whose spacing at 1e6 is
/// 1/16 of a unit: beyond it a character of ordinary size (a few units) is quantised to a few
/// f32 steps, and framing a scene that holds such a value leaves the character a dot or the
/// frame one flat colour. No capture, rig or mesh we know comes within four orders of it.
pub const MAX_MAGNITUDE: f64 = 1.0e6;

/// A finite number whose magnitude is at most [`MAX_MAGNITUDE`]: a coordinate, length or
/// translation. Beyond it is an error naming the line and the value.
pub fn parse_magnitude(
    token: &str,
    path: &Path,
    line: usize,
    what: &str,
) -> Result<f64, FormatError> {
    let value = parse_finite(token, path, line, what)?;
    if value.abs() <= MAX_MAGNITUDE {
        Ok(value)
    } else {
        Err(FormatError::at(
            path,
            line,
            format!(
                "expected {what} of magnitude at most 1e6 (what f32 rendering can represent), found {}",
                quote(token)
            ),
        ))
    }
}

/// A number that may be infinite (`inf`, `-inf`, as in ASF limits) but not NaN.
pub fn parse_extended(
    token: &str,
    path: &Path,
    line: usize,
    what: &str,
) -> Result<f64, FormatError> {
    match token.parse::<f64>() {
        Ok(value) if !value.is_nan() => Ok(value),
        _ => Err(FormatError::at(
            path,
            line,
            format!("expected {what} (a number or inf), found {}", quote(token)),
        )),
    }
}

/// An integer, or an error saying what was there instead.
pub fn parse_integer(
    token: &str,
    path: &Path,
    line: usize,
    what: &str,
) -> Result<i64, FormatError> {
    token.parse::<i64>().map_err(|_| {
        FormatError::at(
            path,
            line,
            format!("expected {what} (an integer), found {}", quote(token)),
        )
    })
}

/// A number as the writers print it: the shortest text that reads back to the same `f64`,
/// in exponent form only for very small or very large magnitudes.
pub fn number(value: f64) -> String {
    let value = value + 0.0; // -0 prints as 0
    if value != 0.0 && (value.abs() < 1e-4 || value.abs() >= 1e15) {
        format!("{value:e}")
    } else {
        format!("{value}")
    }
}

/// Splits ASF-style text into tokens: whitespace, parentheses and commas separate them.
pub fn asf_tokens(line: &str) -> impl Iterator<Item = &str> + Clone {
    line.split(|c: char| c.is_whitespace() || c == '(' || c == ')' || c == ',')
        .filter(|token| !token.is_empty())
}

/// What a text looks like, judged from its first lines. Used only for hints.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum FileKind {
    Asf,
    Amc,
    FittedSkeleton,
    Attachment,
    InputSkeleton,
    JointMap,
    Obj,
    Bvh,
}

impl FileKind {
    pub fn describe(self) -> &'static str {
        match self {
            FileKind::Asf => "an ASF file",
            FileKind::Amc => "an AMC file",
            FileKind::FittedSkeleton => "Pinocchio's skeleton.out (index x y z parent)",
            FileKind::Attachment => "Pinocchio's attachment.out (a row of weights per vertex)",
            FileKind::InputSkeleton => "a Pinocchio input skeleton (name x y z parentName)",
            FileKind::JointMap => "a joint map (joint bone_name bone_id parent)",
            FileKind::Obj => "an OBJ mesh",
            FileKind::Bvh => "a BVH file (HIERARCHY, MOTION)",
        }
    }
}

/// A guess at what `text` is, from its first meaningful lines; `None` when nothing fits.
pub fn sniff(text: &str) -> Option<FileKind> {
    let mut lines = text
        .split('\n')
        .take(200)
        .map(|line| strip_comment(line).trim())
        .filter(|line| !line.is_empty());
    let first = lines.next()?;
    let sections = std::iter::once(first).chain(lines.clone());
    for line in sections.take(100) {
        let lower = line.to_ascii_lowercase();
        if lower == "hierarchy" || lower.starts_with("root ") {
            return Some(FileKind::Bvh);
        }
        if lower.starts_with(":bonedata") || lower.starts_with(":hierarchy") || lower == ":root" {
            return Some(FileKind::Asf);
        }
        if lower.starts_with(":fully-specified")
            || lower.starts_with(":degrees")
            || lower.starts_with(":radians")
        {
            return Some(FileKind::Amc);
        }
    }
    let tokens: Vec<&str> = first.split_ascii_whitespace().collect();
    let numeric = |t: &&str| t.parse::<f64>().is_ok();
    match tokens.first().copied() {
        Some("v" | "vn" | "vt" | "f" | "o" | "g" | "mtllib" | "usemtl" | "s") => {
            Some(FileKind::Obj)
        }
        _ if tokens.len() == 5 && tokens.iter().all(numeric) && tokens[4] == "-1" => {
            Some(FileKind::FittedSkeleton)
        }
        _ if tokens.len() >= 6 && tokens.iter().all(numeric) => Some(FileKind::Attachment),
        _ if tokens.len() == 5 && !numeric(&tokens[0]) && tokens[4] == "-1" => {
            Some(FileKind::InputSkeleton)
        }
        _ if tokens.len() == 4 && tokens[0] == "0" && tokens[3] == "-1" => Some(FileKind::JointMap),
        _ if tokens.len() == 1 && tokens[0].parse::<u64>().is_ok() => Some(FileKind::Amc),
        _ => None,
    }
}

/// Adds a "this looks like ..." hint to an error when the text looks like another kind of file
/// than the reader expected, unless the error already has a hint.
pub fn hint_wrong_kind(error: FormatError, text: &str, expected: FileKind) -> FormatError {
    if error.hint.is_some() {
        return error;
    }
    match sniff(text) {
        Some(found) if found != expected => {
            let swap = match (expected, found) {
                (FileKind::Asf, FileKind::Amc) | (FileKind::Amc, FileKind::Asf) => {
                    "; did you swap --asf and --amc?"
                }
                (FileKind::FittedSkeleton, FileKind::Attachment)
                | (FileKind::Attachment, FileKind::FittedSkeleton) => {
                    "; did you swap skeleton.out and attachment.out?"
                }
                _ => "",
            };
            let hint = if swap.is_empty() {
                format!(
                    "this looks like {}, not {}",
                    found.describe(),
                    expected.describe()
                )
            } else {
                format!("this looks like {}{swap}", found.describe())
            };
            error.with_hint(hint)
        }
        _ => error,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn invalid_utf8_is_reported_on_its_line() {
        let error = decode(b"ok\nfine\nbad \xff here\n", Path::new("x.asf")).unwrap_err();
        assert_eq!(error.line, Some(3));
        assert!(error.message.contains("0xff"), "{}", error.message);
    }

    #[test]
    fn long_tokens_are_cut_in_messages() {
        let long = "9".repeat(10_000_000);
        let quoted = quote(&long);
        assert!(quoted.len() < 100, "{quoted}");
        assert!(quoted.contains("10000000 characters"));
    }

    #[test]
    fn crlf_lines_lose_their_carriage_return() {
        let lines: Vec<_> = numbered_lines("a\r\nb\n").collect();
        assert_eq!(lines, vec![(1, "a"), (2, "b"), (3, "")]);
    }
}
