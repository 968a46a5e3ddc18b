//! Mission source text and byte spans into it.

use std::path::{Path, PathBuf};

use line_index::{LineCol, LineIndex, TextSize, WideEncoding, WideLineCol};

/// A mission file as read: where it came from and its text, with a line index built once so
/// that every span lookup is a binary search, not a scan of the file (a YAML mission looks up
/// a span per node; 100,000 samples once took minutes).
///
/// Build it with [`Source::new`] or [`Source::read`]; `text` is public to read, and a changed
/// text needs a new `Source`, since the index would not follow it.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Source {
    pub path: PathBuf,
    pub text: String,
    index: LineIndex,
}

/// Mission files larger than this are refused, before they are parsed.
pub const MAX_MISSION_BYTES: u64 = crate::input::MAX_FILE_BYTES;

impl Source {
    /// A mission's text. A text of 4 GiB or more is cut below 4 GiB.
    pub fn new(path: impl Into<PathBuf>, text: impl Into<String>) -> Source {
        let mut text = text.into();
        if text.len() >= u32::MAX as usize {
            // The line index counts in u32; no file read by `Source::read` comes near this.
            let mut end = u32::MAX as usize - 1;
            while !text.is_char_boundary(end) {
                end -= 1;
            }
            text.truncate(end);
        }
        let index = LineIndex::new(&text);
        Source { path: path.into(), text, index }
    }

    /// Reads a mission file of at most [`MAX_MISSION_BYTES`], reading no more than that from a
    /// device or a pipe either.
    pub fn read(path: &Path) -> Result<Source, crate::input::ReadError> {
        let text = crate::input::read_text(path, MAX_MISSION_BYTES)?;
        Ok(Source::new(path, text))
    }

    /// The name shown in diagnostics.
    pub fn name(&self) -> String {
        self.path.display().to_string()
    }

    /// The folder the mission lives in, for resolving the field it names.
    pub fn dir(&self) -> &Path {
        self.path.parent().unwrap_or(Path::new(""))
    }

    /// The line index of the text.
    pub fn index(&self) -> &LineIndex {
        &self.index
    }

    /// 1-based line and column (in characters) of a byte offset; an offset inside a
    /// character counts as that character.
    pub fn line_col(&self, offset: usize) -> (usize, usize) {
        let mut offset = offset.min(self.text.len());
        while !self.text.is_char_boundary(offset) {
            offset -= 1;
        }
        let utf8 = self.index.line_col(text_size(offset));
        let column = self.index.to_wide(WideEncoding::Utf32, utf8).map_or(utf8.col, |w| w.col);
        (utf8.line as usize + 1, column as usize + 1)
    }

    /// The byte offset of a 1-based line and character column; clamped to the text: a column
    /// past the line's break is the next line's start, a line past the last the text's end.
    pub fn offset_of(&self, line: usize, column: usize) -> usize {
        let Some(line) = line.checked_sub(1).and_then(|l| u32::try_from(l).ok()) else {
            return self.text.len();
        };
        let Some(start) = self.index.offset(LineCol { line, col: 0 }) else {
            return self.text.len();
        };
        let start = usize::from(start).min(self.text.len());
        let next = self
            .index
            .offset(LineCol { line: line + 1, col: 0 })
            .map_or(self.text.len(), usize::from)
            .min(self.text.len());
        let col = u32::try_from(column.saturating_sub(1)).unwrap_or(u32::MAX);
        let within = self
            .index
            .to_utf8(WideEncoding::Utf32, WideLineCol { line, col })
            .map_or(usize::MAX, |lc| lc.col as usize);
        start + within.min(next - start)
    }
}

fn text_size(offset: usize) -> TextSize {
    TextSize::try_from(offset).unwrap_or(TextSize::new(u32::MAX))
}

/// A byte range of a mission's source text.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct Span {
    pub offset: usize,
    pub len: usize,
}

impl Span {
    pub fn new(offset: usize, len: usize) -> Span {
        Span { offset, len }
    }

    /// The smallest span covering both.
    pub fn to(self, other: Span) -> Span {
        let start = self.offset.min(other.offset);
        let end = (self.offset + self.len).max(other.offset + other.len);
        Span { offset: start, len: end - start }
    }
}

impl From<Span> for miette::SourceSpan {
    fn from(span: Span) -> Self {
        (span.offset, span.len).into()
    }
}

/// A value and where it was written.
#[derive(Debug, Clone, PartialEq)]
pub struct Spanned<T> {
    pub value: T,
    pub span: Span,
}

impl<T> Spanned<T> {
    pub fn new(value: T, span: Span) -> Spanned<T> {
        Spanned { value, span }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn lines_and_columns_count_characters() {
        let s = Source::new("m", "ab\nçd e\n");
        assert_eq!(s.line_col(0), (1, 1));
        assert_eq!(s.line_col(3), (2, 1));
        assert_eq!(s.line_col(s.text.find('e').unwrap()), (2, 4));
        assert_eq!(s.offset_of(2, 4), s.text.find('e').unwrap());
        assert_eq!(s.offset_of(9, 1), s.text.len());
    }
}
