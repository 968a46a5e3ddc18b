//! Reading the text files users hand furrow (missions, fields) with a bound on their size.
//!
//! `std::fs::read_to_string` reads until the end of the stream, and some streams have none:
//! `furrow check /dev/zero` once read 2 GB before it gave up. Here a regular file over the
//! limit is refused from its metadata, without reading it, and any other file (a FIFO, a
//! device) is read through `take(limit + 1)`, so no read goes past the limit.
//!
//! How deep a field's YAML flow collections (`[...]`, `{...}`) nest is limited too, before
//! serde_yaml sees them: libyaml re-checks every open level at every token, so a
//! 100,000-deep `[[[...]]]` took 40 s to refuse. (Missions are read by yaml-rust2, which
//! stops at 256 levels by itself.)

use std::fs::File;
use std::io::{self, Read};
use std::path::Path;

/// The largest mission or field file furrow reads: 64 MB. The largest shipped field is under
/// 1 kB and a 100,000-sample mission under 3 MB.
pub const MAX_FILE_BYTES: u64 = 64 * 1024 * 1024;

/// Why a text file was not read.
#[derive(Debug, thiserror::Error)]
pub enum ReadError {
    #[error("{0}")]
    Io(#[from] io::Error),
    #[error("the file is larger than {}, the most furrow reads", size(*limit_bytes))]
    TooLarge { limit_bytes: u64 },
}

/// A size for people: whole megabytes as `64 MB`, anything else in bytes.
pub fn size(bytes: u64) -> String {
    const MB: u64 = 1024 * 1024;
    if bytes >= MB && bytes.is_multiple_of(MB) {
        format!("{} MB", bytes / MB)
    } else {
        format!("{bytes} bytes")
    }
}

/// Reads `path` as UTF-8 text of at most `limit_bytes` bytes.
pub fn read_text(path: &Path, limit_bytes: u64) -> Result<String, ReadError> {
    let file = File::open(path)?;
    let metadata = file.metadata()?;
    if metadata.is_file() && metadata.len() > limit_bytes {
        return Err(ReadError::TooLarge { limit_bytes });
    }
    let mut bytes = Vec::new();
    file.take(limit_bytes.saturating_add(1)).read_to_end(&mut bytes)?;
    if bytes.len() as u64 > limit_bytes {
        return Err(ReadError::TooLarge { limit_bytes });
    }
    String::from_utf8(bytes).map_err(|_| {
        // The words `read_to_string` uses, which the diagnostics have always shown.
        ReadError::Io(io::Error::new(
            io::ErrorKind::InvalidData,
            "stream did not contain valid UTF-8",
        ))
    })
}

/// The deepest YAML nesting a field may have: serde_yaml's own limit, past which it refuses
/// the file anyway. A field nests four levels (an obstacle's polygon).
pub const MAX_YAML_DEPTH: usize = 128;

/// The byte offset of the first `[` or `{` that leaves more than `max_depth` of them open in
/// `text`, if one does. Every bracket counts, in quoted scalars and comments too: a scan that
/// skipped quotes would have to know, as the YAML parser does, where a quote opens a scalar
/// and where it is just a character, or a file could hide its nesting from the scan. Only a
/// file with more than `max_depth` unclosed brackets in its names and comments is refused
/// for nothing.
pub fn yaml_too_deep(text: &str, max_depth: usize) -> Option<usize> {
    let mut depth = 0usize;
    for (i, b) in text.bytes().enumerate() {
        match b {
            b'[' | b'{' => {
                depth += 1;
                if depth > max_depth {
                    return Some(i);
                }
            }
            b']' | b'}' => depth = depth.saturating_sub(1),
            _ => {}
        }
    }
    None
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn regression_check_dev_zero_reads_without_bound() {
        // /dev/zero never ends and its metadata says nothing of its size: the read must stop.
        let e = read_text(Path::new("/dev/zero"), 1024).expect_err("refused");
        assert!(matches!(e, ReadError::TooLarge { limit_bytes: 1024 }), "{e:?}");
        assert_eq!(size(MAX_FILE_BYTES), "64 MB");
    }

    #[test]
    fn flow_depth_counts_every_open_bracket() {
        assert_eq!(yaml_too_deep("a: [[1]]\n", 2), None);
        assert_eq!(yaml_too_deep("a: [[[1]]]\n", 2), Some(5));
        assert_eq!(yaml_too_deep("a: {b: [c, {d: 1}]}\n# [[\n", 3), None);
        assert_eq!(yaml_too_deep(&"[".repeat(100_000), MAX_YAML_DEPTH), Some(MAX_YAML_DEPTH));
    }

    #[test]
    fn reads_up_to_the_limit_and_refuses_past_it() {
        let dir = tempfile::tempdir().expect("temp dir");
        let path = dir.path().join("m.mission");
        std::fs::write(&path, "x".repeat(10)).expect("written");
        assert_eq!(read_text(&path, 10).expect("at the limit"), "x".repeat(10));
        let e = read_text(&path, 9).expect_err("past the limit");
        assert_eq!(e.to_string(), "the file is larger than 9 bytes, the most furrow reads");
        std::fs::write(&path, [0xff, 0xfe]).expect("written");
        let e = read_text(&path, 10).expect_err("not UTF-8");
        assert_eq!(e.to_string(), "stream did not contain valid UTF-8");
    }
}
