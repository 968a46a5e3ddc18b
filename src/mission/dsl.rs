//! The mission language (`*.mission`): pest grammar in `grammar/mission.pest`, parsed a line
//! at a time into [`Statement`]s, lowered into the shared [`RawMission`], and printed back in
//! one canonical layout (`furrow fmt`) or from a YAML mission (`furrow convert`).

use pest::Parser;
use pest::error::{ErrorVariant, InputLocation};
use pest::iterators::Pair;

use super::mission_error::{MissionError, MissionErrorKind as K};
use super::raw::{
    BudgetUnit, Part, RawBudget, RawFinish, RawMission, RawPose, RawSample, RawSampleFailure,
    RawSequence, RawTarget, RobotKey, Syntax, TourKey,
};
use super::source::{Source, Span, Spanned};

mod print;

pub use print::{format, format_source, statement_text, write};

#[derive(pest_derive::Parser)]
#[grammar = "../grammar/mission.pest"]
struct MissionParser;

/// A parsed mission file: its lines, in order, with comments kept.
#[derive(Debug, Clone, PartialEq)]
pub struct DslFile {
    pub lines: Vec<DslLine>,
}

/// One line: a statement, a comment, both, or neither (a blank line).
#[derive(Debug, Clone, PartialEq)]
pub struct DslLine {
    pub statement: Option<Spanned<Statement>>,
    pub comment: Option<String>,
    /// For a line that did not parse, the one-off part its first word names, if any.
    pub unreadable: Option<Part>,
}

/// The part a line that did not parse was meant to give, from its first word.
fn first_word(text: &str) -> Option<Part> {
    // The leading letters only: `start\0at` (a NUL, any junk) still names the start.
    match text.trim_start().split(|c: char| !c.is_ascii_alphabetic()).next()? {
        "mission" => Some(Part::Name),
        "start" => Some(Part::Start),
        "finish" => Some(Part::Finish),
        _ => None,
    }
}

/// One statement of the language.
#[derive(Debug, Clone, PartialEq)]
pub enum Statement {
    Mission { name: Spanned<String>, field: Spanned<String> },
    Planner(Spanned<String>),
    Robot(Vec<(RobotKey, Spanned<f64>)>),
    Start(RawPose),
    Order(Spanned<String>),
    Cost(Spanned<String>),
    OnUnreachable(Spanned<String>),
    OnSampleFailure(RawSampleFailure),
    Finish(RawFinish),
    Sample(RawSample),
    Sequence(RawSequence),
    Budget(RawBudget),
    Tour(Vec<(TourKey, Spanned<i64>)>),
}

/// Parses every line of `source`. A line that does not parse is reported and skipped, so one
/// run reports the errors of every line.
pub fn parse(source: &Source) -> (DslFile, Vec<MissionError>) {
    let mut lines = Vec::new();
    let mut errors = Vec::new();
    let mut offset = 0;
    for raw_line in split_lines(&source.text) {
        // A byte order mark is no part of the first statement.
        let (bom, text) = match raw_line.strip_prefix('\u{feff}') {
            Some(rest) if offset == 0 => ('\u{feff}'.len_utf8(), rest),
            _ => (0, raw_line),
        };
        let (at, text) = (offset + bom, text.trim_end_matches(['\n', '\r']));
        match MissionParser::parse(Rule::line, text) {
            Ok(mut pairs) => {
                let line = pairs.next().map(|p| lower_line(p, at, &mut errors));
                lines.push(line.unwrap_or(DslLine {
                    statement: None,
                    comment: None,
                    unreadable: None,
                }));
            }
            Err(e) => {
                errors.push(syntax_error(&e, text, at));
                lines.push(DslLine {
                    statement: None,
                    comment: None,
                    unreadable: first_word(text),
                });
            }
        }
        offset += raw_line.len();
    }
    (DslFile { lines }, errors)
}

/// The lines of a text, each with its ending: LF, CRLF, or a lone CR (old Mac files).
fn split_lines(text: &str) -> impl Iterator<Item = &str> {
    let mut rest = text;
    std::iter::from_fn(move || {
        if rest.is_empty() {
            return None;
        }
        let end = rest
            .find(['\n', '\r'])
            .map_or(rest.len(), |i| if rest[i..].starts_with("\r\n") { i + 2 } else { i + 1 });
        let (line, tail) = rest.split_at(end);
        rest = tail;
        Some(line)
    })
}

/// A pest error in words: what was expected here, and what was found.
fn syntax_error(e: &pest::error::Error<Rule>, text: &str, offset: usize) -> MissionError {
    let pos = match e.location {
        InputLocation::Pos(p) => p,
        InputLocation::Span((s, _)) => s,
    };
    let mut expected: Vec<&str> = match &e.variant {
        ErrorVariant::ParsingError { positives, .. } => {
            positives.iter().map(|r| words(*r)).collect()
        }
        ErrorVariant::CustomError { .. } => Vec::new(),
    };
    expected.sort_unstable();
    expected.dedup();
    let expected = match expected.as_slice() {
        [] => "the end of the line".to_string(),
        [one] => one.to_string(),
        [init @ .., last] => format!("{} or {last}", init.join(", ")),
    };
    let rest = &text[pos.min(text.len())..];
    let word = rest.split_whitespace().next().unwrap_or("");
    let len = word.chars().take(30).map(char::len_utf8).sum::<usize>();
    // Control characters are shown escaped (`\0`, `\u{1b}`), never sent to the terminal.
    let found: String = word
        .chars()
        .take(30)
        .flat_map(|c| {
            let escaped: Vec<char> =
                if c.is_control() { c.escape_default().collect() } else { vec![c] };
            escaped
        })
        .collect();
    let expected = if found.is_empty() {
        format!("{expected}, but the line ends here")
    } else {
        format!("{expected}, found `{found}`")
    };
    MissionError::new(Span::new(offset + pos, len.max(1)), K::Syntax { expected })
}

/// What a grammar rule stands for, in words.
fn words(rule: Rule) -> &'static str {
    match rule {
        Rule::statement | Rule::line => {
            "a statement (mission, planner, robot, start, order, cost, on unreachable, on sample failure, finish, sample, sequence, budget or tour)"
        }
        Rule::mission_stmt | Rule::kw_mission => "`mission`",
        Rule::planner_stmt | Rule::kw_planner => "`planner`",
        Rule::robot_stmt | Rule::kw_robot => "`robot`",
        Rule::start_stmt | Rule::kw_start => "`start`",
        Rule::order_stmt | Rule::kw_order => "`order`",
        Rule::cost_stmt | Rule::kw_cost => "`cost`",
        Rule::unreachable_stmt | Rule::kw_unreachable => "`unreachable`",
        Rule::sample_failure_stmt | Rule::kw_failure => "`failure`",
        Rule::kw_retry => "`retry` and a count, as in `retry 1 then skip`",
        Rule::kw_then => "`then skip` or `then abort`",
        Rule::finish_stmt | Rule::kw_finish => "`finish`",
        Rule::sample_stmt | Rule::kw_sample => "`sample`",
        Rule::sequence_stmt | Rule::kw_sequence => "`sequence`",
        Rule::kw_first => "`first`",
        Rule::budget_stmt | Rule::kw_budget => "`budget`",
        Rule::tour_stmt | Rule::kw_tour => "`tour`",
        Rule::tour_setting | Rule::tour_word => "a tour setting (seed or rounds)",
        Rule::budget_amount | Rule::budget_unit => {
            "a time like `45 min` (h, min or s) or a distance like `1500 m`"
        }
        Rule::comment => "a comment",
        Rule::robot_setting | Rule::robot_word => {
            "a robot setting (speed, reverse, turn, dwell, track, wheel, clearance, length, reach, accel, yaw-rate or margin)"
        }
        Rule::unit => "a unit (m, m/s, m/s2, s, deg or deg/s)",
        Rule::lane_pose | Rule::kw_lane => "`lane`",
        Rule::gps_pose | Rule::gps | Rule::latitude => "a latitude like `42.0203 N`",
        Rule::longitude => "a longitude like `93.7740 W`",
        Rule::north_south => "`N` or `S` (or a signed latitude like `-33.86`)",
        Rule::east_west => "`E` or `W` (or a signed longitude like `-93.77`)",
        Rule::order_choice => "`as listed`, `nearest` or `fastest`",
        Rule::row_target | Rule::kw_row => "`row`",
        Rule::rows_target | Rule::kw_rows => "`rows`",
        Rule::gps_target => "`at` and a GPS point",
        Rule::label | Rule::kw_as => "`as \"LABEL\"`",
        Rule::using | Rule::kw_using => "`using PLANNER`",
        Rule::metres | Rule::metre_unit => "a distance like `45.2 m`",
        Rule::degrees | Rule::degree_unit => "an angle like `90 deg`",
        Rule::number => "a number",
        Rule::integer => "a whole number",
        Rule::string | Rule::string_inner => "a quoted text like \"plot-101\"",
        Rule::name => "a word",
        Rule::kw_on => "`on`",
        Rule::kw_field => "`field`",
        Rule::kw_at => "`at`",
        Rule::kw_heading => "`heading`",
        Rule::kw_stay => "`stay`",
        Rule::EOI => "the end of the line",
        _ => "something else",
    }
}

fn span(pair: &Pair<'_, Rule>, offset: usize) -> Span {
    let s = pair.as_span();
    Span::new(offset + s.start(), s.end() - s.start())
}

fn text(pair: &Pair<'_, Rule>, offset: usize) -> Spanned<String> {
    Spanned::new(pair.as_str().to_string(), span(pair, offset))
}

fn string(pair: &Pair<'_, Rule>, offset: usize) -> Spanned<String> {
    let inner = pair.as_str().trim_matches('"').replace("\\\"", "\"").replace("\\\\", "\\");
    Spanned::new(inner, span(pair, offset))
}

/// The number at the start of `pair` (a `number`, `integer`, `metres` or `degrees`). The
/// grammar admits only digits, so parsing cannot fail; a failure would read as NaN, which the
/// analyzer rejects.
fn number(pair: &Pair<'_, Rule>, offset: usize) -> Spanned<f64> {
    let digits = pair.clone().into_inner().next().map_or(pair.as_str(), |p| p.as_str());
    Spanned::new(digits.trim().parse().unwrap_or(f64::NAN), span(pair, offset))
}

fn integer(pair: &Pair<'_, Rule>, offset: usize) -> Spanned<i64> {
    // Digits beyond i64 saturate; the analyzer then reports the row or lane as missing.
    let value = pair.as_str().parse().unwrap_or(if pair.as_str().starts_with('-') {
        i64::MIN
    } else {
        i64::MAX
    });
    Spanned::new(value, span(pair, offset))
}

fn lower_line(line: Pair<'_, Rule>, offset: usize, errors: &mut Vec<MissionError>) -> DslLine {
    let mut out = DslLine { statement: None, comment: None, unreadable: None };
    for pair in line.into_inner() {
        match pair.as_rule() {
            Rule::comment => out.comment = Some(pair.as_str().to_string()),
            Rule::EOI => {}
            _ => {
                let at = span(&pair, offset);
                if let Some(stmt) = lower_statement(pair, offset, errors) {
                    out.statement = Some(Spanned::new(stmt, at));
                }
            }
        }
    }
    out
}

fn lower_statement(
    pair: Pair<'_, Rule>,
    offset: usize,
    errors: &mut Vec<MissionError>,
) -> Option<Statement> {
    let rule = pair.as_rule();
    let inner: Vec<Pair<'_, Rule>> = pair.into_inner().collect();
    let has = |r: Rule| inner.iter().any(|p| p.as_rule() == r);
    let find = |r: Rule| inner.iter().find(|p| p.as_rule() == r);
    let mut vals = inner.iter().filter(|p| !is_keyword(p.as_rule()));
    Some(match rule {
        Rule::mission_stmt => {
            let name = string(vals.next()?, offset);
            let field = string(vals.next()?, offset);
            Statement::Mission { name, field }
        }
        Rule::planner_stmt => Statement::Planner(text(vals.next()?, offset)),
        Rule::robot_stmt => {
            let mut settings = Vec::new();
            for setting in vals {
                if let Some(s) = robot_setting(setting, offset, errors) {
                    settings.push(s);
                }
            }
            Statement::Robot(settings)
        }
        Rule::start_stmt => Statement::Start(pose(vals.next()?, offset)?),
        Rule::order_stmt => {
            let choice = vals.next()?;
            let words: Vec<&str> = choice.as_str().split_whitespace().collect();
            Statement::Order(Spanned::new(words.join(" "), span(choice, offset)))
        }
        Rule::cost_stmt => Statement::Cost(text(vals.next()?, offset)),
        Rule::unreachable_stmt => Statement::OnUnreachable(text(vals.next()?, offset)),
        Rule::sample_failure_stmt => Statement::OnSampleFailure(RawSampleFailure {
            retry: Some(integer(vals.next()?, offset)),
            then: vals.next().map(|then| text(then, offset)),
        }),
        Rule::finish_stmt => Statement::Finish(match find(Rule::lane_pose) {
            Some(p) => RawFinish::Pose(pose(p, offset)?),
            None if has(Rule::kw_stay) => RawFinish::Stay,
            None => RawFinish::Start,
        }),
        Rule::sample_stmt => {
            let target = vals.next()?;
            let t: Vec<Pair<'_, Rule>> =
                target.clone().into_inner().filter(|p| !is_keyword(p.as_rule())).collect();
            let target = match target.as_rule() {
                Rule::row_target => RawTarget::Row {
                    row: integer(t.first()?, offset),
                    y_m: number(t.get(1)?, offset),
                },
                Rule::rows_target => RawTarget::Rows {
                    first: integer(t.first()?, offset),
                    last: integer(t.get(1)?, offset),
                    span: span(t.first()?, offset).to(span(t.get(1)?, offset)),
                    y_m: number(t.get(2)?, offset),
                },
                _ => {
                    let (lat, lon) = gps(t.first()?, offset)?;
                    RawTarget::Gps { lat, lon }
                }
            };
            let mut sample = RawSample { target, label: None, planner: None };
            for option in vals {
                let value = option.clone().into_inner().find(|p| !is_keyword(p.as_rule()))?;
                let slot = match option.as_rule() {
                    Rule::label => (&mut sample.label, string(&value, offset)),
                    _ => (&mut sample.planner, text(&value, offset)),
                };
                if slot.0.replace(slot.1).is_some() {
                    let what =
                        if option.as_rule() == Rule::label { "the label" } else { "the planner" };
                    errors.push(MissionError::new(span(option, offset), K::Repeated { what }));
                }
            }
            Statement::Sample(sample)
        }
        Rule::sequence_stmt => Statement::Sequence(RawSequence {
            first: has(Rule::kw_first),
            labels: vals.map(|v| string(v, offset)).collect(),
        }),
        Rule::budget_stmt => {
            let amount = vals.next()?;
            let unit = match amount.clone().into_inner().nth(1)?.as_str() {
                "h" => BudgetUnit::Hours,
                "min" => BudgetUnit::Minutes,
                "s" => BudgetUnit::Seconds,
                _ => BudgetUnit::Metres,
            };
            Statement::Budget(RawBudget { amount: number(amount, offset), unit })
        }
        Rule::tour_stmt => Statement::Tour(
            vals.filter_map(|setting| {
                let mut inner = setting.clone().into_inner();
                let (word, value) = (inner.next()?, inner.next()?);
                let key = TourKey::ALL.into_iter().find(|k| k.word() == word.as_str())?;
                Some((key, integer(&value, offset)))
            })
            .collect(),
        ),
        _ => return None,
    })
}

fn is_keyword(rule: Rule) -> bool {
    matches!(
        rule,
        Rule::kw_mission
            | Rule::kw_on
            | Rule::kw_field
            | Rule::kw_planner
            | Rule::kw_robot
            | Rule::kw_start
            | Rule::kw_at
            | Rule::kw_lane
            | Rule::kw_heading
            | Rule::kw_order
            | Rule::kw_cost
            | Rule::kw_unreachable
            | Rule::kw_failure
            | Rule::kw_retry
            | Rule::kw_then
            | Rule::kw_finish
            | Rule::kw_stay
            | Rule::kw_sample
            | Rule::kw_row
            | Rule::kw_rows
            | Rule::kw_as
            | Rule::kw_using
            | Rule::kw_sequence
            | Rule::kw_first
            | Rule::kw_budget
            | Rule::kw_tour
    )
}

fn robot_setting(
    setting: &Pair<'_, Rule>,
    offset: usize,
    errors: &mut Vec<MissionError>,
) -> Option<(RobotKey, Spanned<f64>)> {
    let mut inner = setting.clone().into_inner();
    let (word, value, unit) = (inner.next()?, inner.next()?, inner.next()?);
    let key = RobotKey::ALL.into_iter().find(|k| k.dsl_word().0 == word.as_str())?;
    let wanted = key.dsl_word().1;
    if unit.as_str() != wanted {
        let expected = format!("`{wanted}` after `{}`, found `{}`", word.as_str(), unit.as_str());
        errors.push(MissionError::new(span(&unit, offset), K::Syntax { expected }));
        return None;
    }
    Some((key, Spanned::new(number(&value, offset).value, span(&value, offset))))
}

fn pose(pair: &Pair<'_, Rule>, offset: usize) -> Option<RawPose> {
    let vals: Vec<Pair<'_, Rule>> =
        pair.clone().into_inner().filter(|p| !is_keyword(p.as_rule())).collect();
    Some(match pair.as_rule() {
        Rule::lane_pose => RawPose::Lane {
            lane: integer(vals.first()?, offset),
            y_m: number(vals.get(1)?, offset),
            heading: text(vals.get(2)?, offset),
        },
        _ => {
            let (lat, lon) = gps(vals.first()?, offset)?;
            RawPose::Gps { lat, lon, heading_deg: number(vals.get(1)?, offset) }
        }
    })
}

/// Latitude and longitude, signed: north and east positive. A number written without its
/// hemisphere keeps its sign.
fn gps(pair: &Pair<'_, Rule>, offset: usize) -> Option<(Spanned<f64>, Spanned<f64>)> {
    let mut inner = pair.clone().into_inner();
    let signed = |p: Pair<'_, Rule>| {
        let mut value = number(&p, offset);
        let hemisphere = p.into_inner().nth(1).map(|h| h.as_str().to_string());
        if matches!(hemisphere.as_deref(), Some("S" | "W")) {
            value.value = -value.value;
        }
        value
    };
    Some((signed(inner.next()?), signed(inner.next()?)))
}

/// Lowers statements into the shared raw form; repeated one-off statements are errors.
pub fn lower(file: &DslFile) -> (RawMission, Vec<MissionError>) {
    let mut raw = RawMission::empty(Syntax::Dsl);
    let mut errors = Vec::new();
    let once = |errors: &mut Vec<MissionError>, slot_taken: bool, span: Span, what| {
        if slot_taken {
            errors.push(MissionError::new(span, K::Repeated { what }));
        }
    };
    raw.unreadable = file.lines.iter().filter_map(|l| l.unreadable).collect();
    for stmt in file.lines.iter().filter_map(|l| l.statement.as_ref()) {
        let at = stmt.span;
        match &stmt.value {
            Statement::Mission { name, field } => {
                // The first `mission` line counts; a second is an error, never a silent winner.
                once(&mut errors, raw.name.is_some(), at, "the `mission` line");
                for (what, text) in [("the mission's name", name), ("the field's name", field)] {
                    unprintable(&mut errors, what, text);
                }
                if raw.name.is_none() {
                    raw.name = Some(name.clone());
                    raw.field = Some(field.clone());
                }
            }
            Statement::Planner(p) => {
                once(&mut errors, raw.planner.is_some(), at, "the planner");
                raw.planner = Some(p.clone());
            }
            Statement::Robot(settings) => {
                for (key, value) in settings {
                    once(
                        &mut errors,
                        raw.robot.iter().any(|(k, _)| k == key),
                        value.span,
                        "a robot setting",
                    );
                    raw.robot.push((*key, value.clone()));
                }
            }
            Statement::Start(pose) => {
                once(&mut errors, raw.start.is_some(), at, "the start");
                raw.start = Some(Spanned::new(pose.clone(), at));
            }
            Statement::Order(o) => {
                once(&mut errors, raw.order.is_some(), at, "the order");
                raw.order = Some(o.clone());
            }
            Statement::Cost(c) => {
                once(&mut errors, raw.cost.is_some(), at, "the cost");
                raw.cost = Some(c.clone());
            }
            Statement::OnUnreachable(u) => {
                once(&mut errors, raw.on_unreachable.is_some(), at, "`on unreachable`");
                raw.on_unreachable = Some(u.clone());
            }
            Statement::OnSampleFailure(f) => {
                once(&mut errors, raw.on_sample_failure.is_some(), at, "`on sample failure`");
                raw.on_sample_failure = Some(Spanned::new(f.clone(), at));
            }
            Statement::Finish(f) => {
                once(&mut errors, raw.finish.is_some(), at, "the finish");
                raw.finish = Some(Spanned::new(f.clone(), at));
            }
            Statement::Sample(s) => {
                if let Some(label) = &s.label {
                    unprintable(&mut errors, "the label", label);
                }
                raw.samples.push(Spanned::new(s.clone(), at));
            }
            Statement::Sequence(q) => {
                for label in &q.labels {
                    unprintable(&mut errors, "the label", label);
                }
                raw.sequences.push(Spanned::new(q.clone(), at));
            }
            Statement::Budget(b) => {
                once(&mut errors, raw.budget.is_some(), at, "the budget");
                raw.budget = Some(Spanned::new(b.clone(), at));
            }
            Statement::Tour(settings) => {
                for (key, value) in settings {
                    let again = raw.tour.iter().any(|(k, _)| k == key);
                    once(&mut errors, again, value.span, "a tour setting");
                    raw.tour.push((*key, value.clone()));
                }
            }
        }
    }
    (raw, errors)
}

/// An error for a control character in a quoted text: it would reach a terminal as is.
fn unprintable(errors: &mut Vec<MissionError>, what: &str, text: &Spanned<String>) {
    if let Some(c) = crate::field::limits::unprintable(&text.value) {
        let code = crate::field::limits::code_point(c);
        errors.push(MissionError::new(text.span, K::Unprintable { what: what.to_string(), code }));
    }
}
