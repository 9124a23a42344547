//! Seeded mutations of input files, shared by the reader-level and the CLI-level robustness
//! tests: a small deterministic generator and the mutations a hostile or careless user makes.

/// SplitMix64: small, fast and good enough to pick mutations.
pub struct Rng(pub u64);

impl Rng {
    pub fn next(&mut self) -> u64 {
        self.0 = self.0.wrapping_add(0x9e37_79b9_7f4a_7c15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xbf58_476d_1ce4_e5b9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94d0_49bb_1331_11eb);
        z ^ (z >> 31)
    }

    /// Uniform in 0..n (n > 0).
    pub fn below(&mut self, n: usize) -> usize {
        (self.next() % n as u64) as usize
    }
}

/// Tokens that replace a random token: text for numbers, non-finite and out-of-range values,
/// huge integers, and words that mean something to some reader.
pub const REPLACEMENTS: &[&str] = &[
    "abc",
    "NaN",
    "nan",
    "inf",
    "-inf",
    "1e400",
    "-1e400",
    "1e-400",
    "1e30",
    "1e308",
    "99999999999999999999999999",
    "9223372036854775808",
    "-9223372036854775809",
    "18446744073709551616",
    "4294967296",
    "0",
    "-1",
    "-0",
    "",
    "(",
    ")",
    ",",
    ":",
    "#",
    "root",
    "begin",
    "end",
    ":root",
    ":hierarchy",
    "dof",
    "limits",
    "f",
    "v",
    "1/2/3/4",
    "//",
    "é",
];

pub fn lines(bytes: &[u8]) -> Vec<&[u8]> {
    bytes.split_inclusive(|&b| b == b'\n').collect()
}

/// One random mutation; returns its description.
pub fn mutate(rng: &mut Rng, bytes: &mut Vec<u8>) -> String {
    if bytes.is_empty() {
        bytes.push(b'1');
        return "filled an empty input".into();
    }
    match rng.below(9) {
        0 => {
            let at = rng.below(bytes.len());
            bytes.truncate(at);
            format!("truncated at byte {at}")
        }
        1 => {
            let mut all = lines(bytes);
            let at = rng.below(all.len());
            all.remove(at);
            *bytes = all.concat();
            format!("deleted line {}", at + 1)
        }
        2 => {
            let mut all = lines(bytes);
            let at = rng.below(all.len());
            let to = rng.below(all.len() + 1);
            all.insert(to, all[at]);
            *bytes = all.concat();
            format!("duplicated line {} before line {}", at + 1, to + 1)
        }
        3 => {
            let mut all = lines(bytes);
            let (a, b) = (rng.below(all.len()), rng.below(all.len()));
            all.swap(a, b);
            *bytes = all.concat();
            format!("swapped lines {} and {}", a + 1, b + 1)
        }
        4 | 5 => {
            // Replace the token that covers a random byte.
            let at = rng.below(bytes.len());
            let is_sep = |b: u8| b.is_ascii_whitespace() || b == b'(' || b == b')';
            let mut start = at;
            while start > 0 && !is_sep(bytes[start - 1]) {
                start -= 1;
            }
            let mut end = at;
            while end < bytes.len() && !is_sep(bytes[end]) {
                end += 1;
            }
            let with = REPLACEMENTS[rng.below(REPLACEMENTS.len())];
            bytes.splice(start..end, with.bytes());
            format!("replaced bytes {start}..{end} with {with:?}")
        }
        6 => {
            let at = rng.below(bytes.len());
            let value = rng.next() as u8;
            bytes[at] = value;
            format!("set byte {at} to 0x{value:02x}")
        }
        7 => {
            let at = rng.below(bytes.len() + 1);
            let count = 1 + rng.below(8);
            let inserted: Vec<u8> = (0..count).map(|_| rng.next() as u8).collect();
            bytes.splice(at..at, inserted.iter().copied());
            format!("inserted {inserted:02x?} at byte {at}")
        }
        _ => {
            // Invalid UTF-8 sequences at a random place.
            const INVALID: &[&[u8]] =
                &[b"\xff", b"\xc3", b"\xe2\x82", b"\xed\xa0\x80", b"\xc0\xaf"];
            let at = rng.below(bytes.len() + 1);
            let bad = INVALID[rng.below(INVALID.len())];
            bytes.splice(at..at, bad.iter().copied());
            format!("inserted invalid UTF-8 {bad:02x?} at byte {at}")
        }
    }
}
