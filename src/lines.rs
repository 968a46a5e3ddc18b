//! Reading lines of untrusted streams with a bound on each line's length, so a file without
//! newlines (`/dev/zero`, a binary file passed by mistake) costs a fixed amount of memory.
//!
//! `BufRead::lines` and `read_line` grow their buffer until a newline comes and fail a whole
//! stream on one invalid UTF-8 line; the journal and the batch contract need to know, per line,
//! whether it ended with a newline, whether it was too long and whether it is text, and to go
//! on past a bad one. No crate found does that, so this is written here.

use std::io::{self, BufRead};

/// The longest line a journal or a batch query may have: 1 MiB. A real one is a few hundred
/// bytes; anything longer is not a journal line or a query.
pub const MAX_LINE_BYTES: usize = 1 << 20;

/// One line as read.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum RawLine {
    /// The line's bytes, without the newline; `terminated` says whether a newline ended it
    /// (only a stream's last line may lack one).
    Line { bytes: Vec<u8>, terminated: bool },
    /// A line longer than the bound, reported as soon as the bound is passed, without
    /// keeping its bytes; the next read skips the rest of it, so a caller that stops here
    /// (a journal refusing it) reads no further into an endless stream.
    TooLong,
}

/// The lines of a stream, numbered from 1, each bounded to `max` bytes.
#[derive(Debug)]
pub struct BoundedLines<R> {
    reader: R,
    max: usize,
    line_no: usize,
    /// In the middle of a line too long to keep: skip to its newline first.
    skipping: bool,
    done: bool,
}

impl<R: BufRead> BoundedLines<R> {
    pub fn new(reader: R, max: usize) -> BoundedLines<R> {
        BoundedLines { reader, max, line_no: 0, skipping: false, done: false }
    }

    /// The buffered bytes, retrying interrupted reads; empty at the end of the stream.
    fn fill(&mut self) -> io::Result<&[u8]> {
        loop {
            match self.reader.fill_buf() {
                Ok(_) => break,
                Err(e) if e.kind() == io::ErrorKind::Interrupted => continue,
                Err(e) => return Err(e),
            }
        }
        self.reader.fill_buf()
    }

    /// Skips the rest of a long line, through its newline.
    fn skip_line(&mut self) -> io::Result<()> {
        loop {
            let available = self.fill()?;
            if available.is_empty() {
                self.done = true;
                return Ok(());
            }
            let newline = available.iter().position(|&b| b == b'\n');
            let used = newline.map_or(available.len(), |i| i + 1);
            self.reader.consume(used);
            if newline.is_some() {
                return Ok(());
            }
        }
    }

    /// Reads the next line: `Ok(None)` at the end of the stream.
    fn next_line(&mut self) -> io::Result<Option<RawLine>> {
        if self.skipping {
            self.skipping = false;
            self.skip_line()?;
            if self.done {
                return Ok(None);
            }
        }
        let mut bytes = Vec::new();
        loop {
            let max = self.max;
            let available = self.fill()?;
            if available.is_empty() {
                self.done = true;
                if bytes.is_empty() {
                    return Ok(None);
                }
                return Ok(Some(RawLine::Line { bytes, terminated: false }));
            }
            let newline = available.iter().position(|&b| b == b'\n');
            let chunk = &available[..newline.unwrap_or(available.len())];
            if bytes.len() + chunk.len() > max {
                // Keep nothing of it; the rest (from here) is skipped on the next read.
                self.skipping = true;
                return Ok(Some(RawLine::TooLong));
            }
            bytes.extend_from_slice(chunk);
            let used = newline.map_or(available.len(), |i| i + 1);
            self.reader.consume(used);
            if newline.is_some() {
                return Ok(Some(RawLine::Line { bytes, terminated: true }));
            }
        }
    }
}

impl<R: BufRead> Iterator for BoundedLines<R> {
    /// The line's number (from 1) and the line.
    type Item = io::Result<(usize, RawLine)>;

    fn next(&mut self) -> Option<Self::Item> {
        if self.done {
            return None;
        }
        match self.next_line() {
            Ok(Some(line)) => {
                self.line_no += 1;
                Some(Ok((self.line_no, line)))
            }
            Ok(None) => None,
            Err(e) => {
                self.done = true;
                Some(Err(e))
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn lines(input: &[u8], max: usize) -> Vec<(usize, RawLine)> {
        // A tiny buffer, so lines span many fills.
        let reader = io::BufReader::with_capacity(3, input);
        BoundedLines::new(reader, max).collect::<io::Result<_>>().expect("in memory")
    }

    fn line(text: &str, terminated: bool) -> RawLine {
        RawLine::Line { bytes: text.as_bytes().to_vec(), terminated }
    }

    #[test]
    fn lines_are_numbered_and_say_whether_a_newline_ended_them() {
        assert_eq!(
            lines(b"ab\n\ncdef\ngh", 10),
            vec![
                (1, line("ab", true)),
                (2, line("", true)),
                (3, line("cdef", true)),
                (4, line("gh", false))
            ]
        );
        assert_eq!(lines(b"", 10), vec![]);
        assert_eq!(lines(b"x\n", 10), vec![(1, line("x", true))]);
    }

    #[test]
    fn a_long_line_is_skipped_to_its_newline_and_reading_goes_on() {
        let input = [b"ok\n".as_slice(), &[b'z'; 50], b"\nnext\n", &[b'y'; 20]].concat();
        assert_eq!(
            lines(&input, 10),
            vec![
                (1, line("ok", true)),
                (2, RawLine::TooLong),
                (3, line("next", true)),
                (4, RawLine::TooLong),
            ]
        );
        // Exactly the bound is still a line.
        assert_eq!(lines(&[b'a'; 10], 10), vec![(1, line(&"a".repeat(10), false))]);
    }

    #[test]
    fn an_endless_line_is_reported_without_reading_it_to_the_end() {
        // /dev/zero: no newline, ever. The first item comes back after about the bound.
        let zeros = io::BufReader::new(io::repeat(0));
        let mut lines = BoundedLines::new(zeros, 1000);
        assert_eq!(lines.next().expect("an item").expect("read"), (1, RawLine::TooLong));
    }

    #[test]
    fn invalid_utf8_is_kept_as_bytes_for_the_caller_to_judge() {
        assert_eq!(
            lines(b"\xff\xfe\nok\n", 10),
            vec![
                (1, RawLine::Line { bytes: vec![0xff, 0xfe], terminated: true }),
                (2, line("ok", true))
            ]
        );
    }
}
