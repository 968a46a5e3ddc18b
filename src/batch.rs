//! The plan-query JSON lines contract of `furrow plan --batch`.
//!
//! Input: one [`Query`] per line (blank lines are skipped). Output: one [`Answer`] per query
//! line, in order. A malformed line gets an `ok:false` answer naming the line; the batch
//! goes on. `plan_us` is the planner's own time for that query, excluding parsing and I/O.

use std::io::{self, BufRead, Write};
use std::time::Instant;

use serde::{Deserialize, Serialize};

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

/// Reads queries from `input` and writes one answer line per query to `output`.
pub fn run(
    planner: &dyn Planner,
    input: impl BufRead,
    mut output: impl Write,
) -> io::Result<BatchSummary> {
    let mut summary = BatchSummary::default();
    for (i, line) in input.lines().enumerate() {
        let line = line?;
        if line.trim().is_empty() {
            continue;
        }
        let answer = answer_line(planner, &line, i + 1);
        summary.queries += 1;
        summary.planned += usize::from(matches!(answer, Answer::Planned { .. }));
        serde_json::to_writer(&mut output, &answer)?;
        output.write_all(b"\n")?;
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

/// Parses every non-blank line of `input`; the first bad one is an error naming its line.
fn read_lines<T>(
    path: &str,
    input: impl BufRead,
    parse: impl Fn(&str) -> Result<T, String>,
) -> Result<Vec<T>, BatchFileError> {
    let mut values = Vec::new();
    for (i, line) in input.lines().enumerate() {
        let line = line.map_err(|source| BatchFileError::Io { path: path.to_string(), source })?;
        if line.trim().is_empty() {
            continue;
        }
        let value = parse(&line).map_err(|problem| BatchFileError::Line {
            path: path.to_string(),
            line: i + 1,
            problem,
        })?;
        values.push(value);
    }
    Ok(values)
}
