//! A small window of a user's file around one span, for miette to draw: the lines of the span
//! and a few around it, each cut to a few hundred bytes around the span's column, with the
//! file's own line and column numbers.
//!
//! Why not hand miette the whole file ([`miette::NamedSource`])? Two reasons, both about
//! hostile input. miette finds a span's line by scanning the source from its start, so a file
//! with 100,000 diagnostics took 100,000 scans of the whole file (minutes); a window costs
//! what it shows. And miette pads with `format!("{:width$}")`, whose width must fit in a
//! `u16`: any label at or past column 65,535 made it panic ("Formatting argument out of
//! range"). A window's lines are never that long, so the column miette pads to is small,
//! while the header still says the real `file:line:column`.

use line_index::{LineIndex, TextSize};
use miette::{MietteError, MietteSpanContents, SourceCode, SourceSpan, SpanContents};

/// Lines shown before the span's first line and after its last (miette asks for one).
const CONTEXT_LINES: u32 = 2;
/// At most this many lines of a long span are shown; the label ends on the last of them.
const MAX_SPAN_LINES: u32 = 20;
/// Lines longer than this many bytes are cut around the span's column.
const MAX_LINE_BYTES: usize = 320;
/// A cut line keeps this many bytes before the span's column.
const KEEP_BEFORE: usize = 60;
/// Marks where a cut line goes on.
const CUT: &str = "…";

/// A window of a file, with its name, as a [`SourceCode`] miette can draw.
#[derive(Debug, Clone)]
pub struct Snippet {
    name: String,
    language: Option<&'static str>,
    text: String,
    /// The file's 0-based line number of the window's first line.
    first_line: usize,
    /// The file offset of the window's first line. Spans in the window are given as
    /// `base + offset in the window`, so where no line is cut they are the file's own.
    base: usize,
    lines: Vec<WindowLine>,
}

/// Where one window line came from.
#[derive(Debug, Clone, Copy)]
struct WindowLine {
    /// Byte offset in the window of the kept text (after a cut mark).
    window_kept: usize,
    /// Byte offset in the file of the kept text.
    file_kept: usize,
    /// Byte offset in the file of the line's start (for columns).
    file_line: usize,
    /// Bytes kept.
    kept_len: usize,
    /// Bytes after the kept text that are the file's: the line break (`\n` or `\r\n`), when
    /// the line is kept to its end. A span on the break stays on it.
    tail_len: usize,
}

/// Appends `text` with every control character (and bidirectional override, which reorders
/// what a terminal shows) replaced by a visible one of the same UTF-8 length, so a hostile
/// file cannot send ESC or BEL to the terminal through a snippet, and spans keep their
/// offsets: `?` for a one-byte control, `¿` for a two-byte one, U+FFFD for three bytes.
fn push_visible(window: &mut String, text: &str) {
    for c in text.chars() {
        let bidi = ('\u{202a}'..='\u{202e}').contains(&c) || ('\u{2066}'..='\u{2069}').contains(&c);
        let hidden = (c.is_control() && c != '\t') || bidi;
        window.push(match (hidden, c.len_utf8()) {
            (false, _) => c,
            (true, 1) => '?',
            (true, 2) => '\u{bf}',
            (true, _) => '\u{fffd}',
        });
    }
}

impl Snippet {
    /// The window of `text` around `span` (byte offsets into `text`, clamped to it), and the
    /// span in the window's coordinates, which is what a label must carry: the span itself
    /// where no line of the window is cut. `index` is the line index of `text`.
    pub fn new(
        name: impl Into<String>,
        text: &str,
        index: &LineIndex,
        span: SourceSpan,
    ) -> (Snippet, SourceSpan) {
        let start = floor_char_boundary(text, span.offset().min(text.len()));
        let end = ceil_char_boundary(text, span.offset().saturating_add(span.len())).max(start);
        let line_of = |offset: usize| line_at(index, text, offset);
        let start_line = line_of(start);
        let last_line = line_of(end.saturating_sub(1).max(start));
        let end_line = last_line.min(start_line + MAX_SPAN_LINES - 1);
        let first = start_line.saturating_sub(CONTEXT_LINES);
        let last = end_line.saturating_add(CONTEXT_LINES).min(line_of(text.len()));
        let start_line_range = line_range(index, text, start_line);
        // Every cut line keeps the same columns, so the lines above and below stay aligned.
        let anchor = start - start_line_range.0;

        let mut window = String::new();
        let mut lines = Vec::new();
        for line in first..=last {
            let (line_start, line_end) = line_range(index, text, line);
            let content = &text[line_start..line_end];
            let (from, to) = if content.len() <= MAX_LINE_BYTES {
                (0, content.len())
            } else {
                let from = floor_char_boundary(content, anchor.saturating_sub(KEEP_BEFORE));
                let to = floor_char_boundary(content, from + MAX_LINE_BYTES).max(from);
                (from, to)
            };
            if from > 0 {
                window.push_str(CUT);
            }
            let next_line = line_range(index, text, line + 1).0.max(line_end);
            let line_break = &text[line_end..next_line];
            lines.push(WindowLine {
                window_kept: window.len(),
                file_kept: line_start + from,
                file_line: line_start,
                kept_len: to - from,
                tail_len: if to == content.len() { line_break.len() } else { 0 },
            });
            push_visible(&mut window, &content[from..to]);
            if to < content.len() {
                window.push_str(CUT);
            }
            window.push_str(line_break);
        }
        let base = line_range(index, text, first).0;
        let snippet = Snippet {
            name: name.into(),
            language: None,
            text: window,
            first_line: first as usize,
            base,
            lines,
        };
        let window_start = snippet.to_window(start_line - first, start);
        let window_end = if end_line < last_line {
            let last_kept = snippet.lines[(end_line - first) as usize];
            base + last_kept.window_kept + last_kept.kept_len
        } else {
            snippet.to_window(end_line - first, end)
        };
        (snippet, SourceSpan::from((window_start, window_end.saturating_sub(window_start))))
    }

    /// For syntax highlighters: the language of the file.
    pub fn with_language(mut self, language: &'static str) -> Snippet {
        self.language = Some(language);
        self
    }

    /// A file offset on window line `line`, in the window, clamped to what the line kept.
    fn to_window(&self, line: u32, file_offset: usize) -> usize {
        let l = self.lines[line as usize];
        let within = file_offset.saturating_sub(l.file_kept).min(l.kept_len + l.tail_len);
        self.base + l.window_kept + within
    }

    /// The file's 0-based byte column of a window offset.
    fn file_column(&self, window_offset: usize) -> usize {
        let i = self.lines.partition_point(|l| l.window_kept <= window_offset).saturating_sub(1);
        let Some(l) = self.lines.get(i) else { return 0 };
        let within = window_offset.saturating_sub(l.window_kept).min(l.kept_len);
        l.file_kept + within - l.file_line
    }
}

impl SourceCode for Snippet {
    fn read_span<'a>(
        &'a self,
        span: &SourceSpan,
        context_lines_before: usize,
        context_lines_after: usize,
    ) -> Result<Box<dyn SpanContents<'a> + 'a>, MietteError> {
        let offset = span.offset().checked_sub(self.base).ok_or(MietteError::OutOfBounds)?;
        let local = SourceSpan::from((offset, span.len()));
        let inner =
            self.text.as_str().read_span(&local, context_lines_before, context_lines_after)?;
        let contents = MietteSpanContents::new_named(
            self.name.clone(),
            inner.data(),
            SourceSpan::from((self.base + inner.span().offset(), inner.span().len())),
            self.first_line + inner.line(),
            self.file_column(inner.span().offset()),
            inner.line_count(),
        );
        Ok(Box::new(match self.language {
            Some(language) => contents.with_language(language),
            None => contents,
        }))
    }
}

/// The 0-based line holding byte `offset` of `text`.
fn line_at(index: &LineIndex, text: &str, offset: usize) -> u32 {
    let offset = floor_char_boundary(text, offset.min(text.len()));
    index.try_line_col(size(offset)).map_or(0, |lc| lc.line)
}

/// Line `line`'s byte range in `text`, without its line break.
fn line_range(index: &LineIndex, text: &str, line: u32) -> (usize, usize) {
    let Some(range) = index.line(line) else { return (text.len(), text.len()) };
    let (start, end) = (usize::from(range.start()), usize::from(range.end()).min(text.len()));
    let line = &text[start..end];
    let line = line.strip_suffix('\n').unwrap_or(line);
    let content = line.strip_suffix('\r').unwrap_or(line);
    (start, start + content.len())
}

fn size(offset: usize) -> TextSize {
    TextSize::try_from(offset).unwrap_or(TextSize::new(u32::MAX))
}

/// The smallest char boundary of `text` at or above `offset`, at most its length.
fn ceil_char_boundary(text: &str, offset: usize) -> usize {
    let mut offset = offset.min(text.len());
    while !text.is_char_boundary(offset) {
        offset += 1;
    }
    offset
}

/// The largest char boundary of `text` at or below `offset` (`str::floor_char_boundary` is
/// not stable yet).
fn floor_char_boundary(text: &str, offset: usize) -> usize {
    let mut offset = offset.min(text.len());
    while !text.is_char_boundary(offset) {
        offset -= 1;
    }
    offset
}

#[cfg(test)]
mod tests {
    #[test]
    fn regression_control_bytes_in_a_snippet_reached_the_terminal() {
        let text = "mission \"a\u{1b}[2J\u{7}\u{85}\u{202e}b\"\nnext\n";
        let index = super::LineIndex::new(text);
        let (snippet, span) = super::Snippet::new("m", text, &index, (9, 3).into());
        assert_eq!(snippet.text, "mission \"a?[2J?\u{bf}\u{fffd}b\"\nnext\n");
        assert_eq!(snippet.text.len(), text.len(), "offsets unchanged");
        assert_eq!((span.offset(), span.len()), (9, 3));
    }

    use miette::{Diagnostic, GraphicalReportHandler, GraphicalTheme, LabeledSpan, NamedSource};

    use super::*;

    struct Report {
        source: Box<dyn SourceCode>,
        span: SourceSpan,
    }

    impl std::fmt::Debug for Report {
        fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
            f.write_str("Report")
        }
    }

    impl std::fmt::Display for Report {
        fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
            f.write_str("wrong")
        }
    }

    impl std::error::Error for Report {}

    impl Diagnostic for Report {
        fn source_code(&self) -> Option<&dyn SourceCode> {
            Some(&*self.source)
        }
        fn labels(&self) -> Option<Box<dyn Iterator<Item = LabeledSpan> + '_>> {
            Some(Box::new(std::iter::once(LabeledSpan::new_with_span(
                Some("here".into()),
                self.span,
            ))))
        }
    }

    fn draw(report: &dyn Diagnostic) -> String {
        let mut out = String::new();
        GraphicalReportHandler::new_themed(GraphicalTheme::unicode_nocolor())
            .with_width(200)
            .render_report(&mut out, report)
            .expect("renders");
        out
    }

    #[test]
    fn draws_short_files_as_miette_draws_the_whole_file() {
        // Every span of a small file, on lines, across them, on line breaks, at the end.
        for text in ["a: 1\nbb: [2, 3]\n\nccc: x\n", "one\r\ntwo\r\n", "ç: é\nlast", "", "\n"] {
            let index = LineIndex::new(text);
            for offset in 0..=text.len() {
                for len in 0..=(text.len() - offset).min(12) {
                    let span = SourceSpan::from((offset, len));
                    let (snippet, window_span) = Snippet::new("f.yaml", text, &index, span);
                    if !(text.is_char_boundary(offset) && text.is_char_boundary(offset + len)) {
                        // Spans inside a character are never made; they draw, somehow.
                        draw(&Report { source: Box::new(snippet), span: window_span });
                        continue;
                    }
                    assert_eq!(window_span, span, "uncut windows keep the file's offsets");
                    let whole = NamedSource::new("f.yaml", text.to_string());
                    let whole = Report { source: Box::new(whole), span };
                    let window = Report { source: Box::new(snippet), span: window_span };
                    assert_eq!(draw(&window), draw(&whole), "{text:?} at {offset}+{len}");
                }
            }
        }
    }

    #[test]
    fn cuts_long_lines_around_the_span_and_keeps_the_place() {
        let text = format!("a: 1\n{}x: 2\n", "y".repeat(100_000));
        let index = LineIndex::new(&text);
        let at = text.find('x').expect("x");
        let (snippet, span) = Snippet::new("f.yaml", &text, &index, SourceSpan::from((at, 1)));
        assert_eq!(&snippet.text[span.offset()..span.offset() + 1], "x");
        assert!(snippet.text.len() < 2 * MAX_LINE_BYTES, "{}", snippet.text.len());
        let out = draw(&Report { source: Box::new(snippet), span });
        assert!(out.contains("[f.yaml:2:100001]"), "{out}");
    }
}
