//! The plan-query JSON lines contract of `furrow plan --batch`.
//!
//! Input: one [`Query`] per line (blank lines are skipped). Output: one [`Answer`] per query
//! line, in order. A malformed line gets an `ok:false` answer naming the line; the batch
//! goes on. `plan_us` is the planner's own time for that query, excluding parsing and I/O.

use std::io::{self, BufRead, Write};
use std::time::Instant;

use serde::{Deserialize, Serialize};

use crate::lines::{BoundedLines, MAX_LINE_BYTES, RawLine};
use crate::planner::{Action, Leg, Plan, PlanError, Planner, Query};

/// One result line.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(untagged)]
pub enum Answer {
    Planned {
        ok: bool,
        length_m: f64,
        plan_us: f64,
        /// The paper's `[orientation, move]` encoding; `null` for plans that use lane 0.
        actions: Option<Vec<Action>>,
        legs: Vec<Leg>,
    },
    Failed {
        ok: bool,
        error: String,
    },
}

impl Answer {
    pub fn planned(plan: Plan, plan_us: f64) -> Answer {
        Answer::Planned {
            ok: true,
            length_m: plan.length_m,
            plan_us,
            actions: plan.actions(),
            legs: plan.legs,
        }
    }

    pub fn failed(error: impl ToString) -> Answer {
        Answer::Failed { ok: false, error: error.to_string() }
    }
}

/// `column C: malformed query: ...`; serde_json's own location counts lines within the one
/// JSON line, which would only confuse.
fn malformed_query(e: &serde_json::Error) -> String {
    let message = e.to_string();
    let suffix = format!(" at line {} column {}", e.line(), e.column());
    let message = message.strip_suffix(&suffix).unwrap_or(&message);
    format!("column {}: malformed query: {message}", e.column())
}

/// Plans one query and times the planner alone.
pub fn timed_plan(planner: &dyn Planner, query: &Query) -> (Result<Plan, PlanError>, f64) {
    let started = Instant::now();
    let result = planner.plan(query);
    // Whole nanoseconds, so the JSON shows `0.471`, not `0.47100000000000003`.
    (result, started.elapsed().as_nanos() as f64 / 1000.0)
}

/// Answers one input line (numbered from 1).
pub fn answer_line(planner: &dyn Planner, line: &str, line_no: usize) -> Answer {
    match serde_json::from_str::<Query>(line) {
        Err(e) => Answer::failed(format!("line {line_no}, {}", malformed_query(&e))),
        Ok(query) => match timed_plan(planner, &query) {
            (Ok(plan), plan_us) => Answer::planned(plan, plan_us),
            (Err(e), _) => Answer::failed(e),
        },
    }
}

/// What a batch did.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct BatchSummary {
    pub queries: usize,
    pub planned: usize,
}

/// How a batch writes its answers.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct BatchOptions {
    /// Flush each answer as it is written: for a caller that writes a query and waits for
    /// its answer (a pipe or a terminal), not for a file read at full speed.
    pub flush_each: bool,
}

/// Reads queries from `input` and writes one answer line per query to `output`. A line that
/// is not a query (not UTF-8, over [`MAX_LINE_BYTES`], not the JSON of a query) is answered
/// `ok:false` naming the line, and the batch goes on.
pub fn run(
    planner: &dyn Planner,
    input: impl BufRead,
    mut output: impl Write,
    options: BatchOptions,
) -> io::Result<BatchSummary> {
    let mut summary = BatchSummary::default();
    for entry in BoundedLines::new(input, MAX_LINE_BYTES) {
        let (line_no, raw) = entry?;
        let answer = match raw {
            RawLine::TooLong => Answer::failed(format!(
                "line {line_no}, malformed query: longer than {} MiB",
                MAX_LINE_BYTES >> 20
            )),
            RawLine::Line { bytes, .. } => match String::from_utf8(bytes) {
                Ok(line) if line.trim().is_empty() => continue,
                Ok(line) => answer_line(planner, &line, line_no),
                Err(e) => Answer::failed(format!(
                    "line {line_no}, column {}: malformed query: not UTF-8 text",
                    e.utf8_error().valid_up_to() + 1
                )),
            },
        };
        summary.queries += 1;
        summary.planned += usize::from(matches!(answer, Answer::Planned { .. }));
        serde_json::to_writer(&mut output, &answer)?;
        output.write_all(b"\n")?;
        if options.flush_each {
            output.flush()?;
        }
    }
    output.flush()?;
    Ok(summary)
}

/// A batch file that `furrow bench` could not read.
#[derive(Debug, thiserror::Error)]
pub enum BatchFileError {
    #[error("cannot read {path}: {source}")]
    Io { path: String, source: io::Error },
    #[error("{path}:{line}: {problem}")]
    Line { path: String, line: usize, problem: String },
}

/// Reads a whole query file (for `furrow bench`, which needs every line to be a query).
pub fn read_queries(path: &str, input: impl BufRead) -> Result<Vec<Query>, BatchFileError> {
    read_lines(path, input, |line| serde_json::from_str(line).map_err(|e| malformed_query(&e)))
}

/// Reads reference lengths, one number of metres per line.
pub fn read_lengths(path: &str, input: impl BufRead) -> Result<Vec<f64>, BatchFileError> {
    read_lines(path, input, |line| {
        line.trim().parse().map_err(|_| format!("`{}` is not a length in metres", line.trim()))
    })
}

/// Parses every non-blank line of `input`; the first bad one (not UTF-8, too long, or not
/// what `parse` takes) is an error naming its line.
fn read_lines<T>(
    path: &str,
    input: impl BufRead,
    parse: impl Fn(&str) -> Result<T, String>,
) -> Result<Vec<T>, BatchFileError> {
    let mut values = Vec::new();
    for entry in BoundedLines::new(input, MAX_LINE_BYTES) {
        let (line, raw) =
            entry.map_err(|source| BatchFileError::Io { path: path.to_string(), source })?;
        let bad = |problem: String| BatchFileError::Line { path: path.to_string(), line, problem };
        let text = match raw {
            RawLine::TooLong => {
                return Err(bad(format!("longer than {} MiB", MAX_LINE_BYTES >> 20)));
            }
            RawLine::Line { bytes, .. } => {
                String::from_utf8(bytes).map_err(|_| bad("not UTF-8 text".into()))?
            }
        };
        if text.trim().is_empty() {
            continue;
        }
        values.push(parse(&text).map_err(bad)?);
    }
    Ok(values)
}
