//! The replan box (the `p` key): what a replan with the next planner would do, asked for and
//! not yet come, or the candidate against the plan in use and the keys that answer it, and
//! when the plan in use passes the mission's budget, the plan that keeps it (`b`). Its path
//! is on the map (`+`) meanwhile.

use ratatui::buffer::Buffer;
use ratatui::layout::Rect;
use ratatui::style::{Modifier, Style};
use ratatui::text::Line;
use ratatui::widgets::{Clear, Paragraph, Widget};

use super::app::{Candidate, Fit, REPLAN_LONGER_LIMIT, ReplanStep};
use super::panel::panel;
use super::text::{clock, signed_change, wrap};
use crate::units::metres;

/// The replan box's widget.
pub(super) struct ReplanBox<'a> {
    replan: &'a ReplanStep,
    /// The planner in use.
    planner: &'a str,
}

impl<'a> ReplanBox<'a> {
    pub(super) fn new(replan: &'a ReplanStep, planner: &'a str) -> ReplanBox<'a> {
        ReplanBox { replan, planner }
    }

    /// The box's title, and its lines word-wrapped at `width` columns (inside its borders),
    /// each piece in its line's style.
    fn text(&self, width: usize) -> (&'static str, Vec<Line<'static>>) {
        let (title, lines) = self.unwrapped();
        let wrapped = lines.into_iter().flat_map(|line| {
            let text: String = line.spans.iter().map(|span| span.content.as_ref()).collect();
            let style = line.style;
            wrap(&text, width, 0).into_iter().map(move |piece| Line::styled(piece, style))
        });
        (title, wrapped.collect())
    }

    /// The box's title and lines, before wrapping: the question while the candidate is
    /// planned, then the candidate.
    fn unwrapped(&self) -> (&'static str, Vec<Line<'static>>) {
        match self.replan {
            ReplanStep::Shown(c) => ("replan? (+ on the map)", candidate_lines(c)),
            _ => (
                "replan?",
                vec![
                    Line::raw("planning the remaining samples with the next planner,"),
                    Line::raw("from where the robot is; the run goes on meanwhile."),
                    Line::raw(""),
                    Line::raw(format!("Esc: never mind (keep {})", self.planner)),
                ],
            ),
        }
    }

    /// The rows the box wants at `width` columns (its borders included): its lines, wrapped,
    /// and its borders.
    pub(super) fn rows(&self, width: u16) -> u16 {
        let lines = self.text(usize::from(width.saturating_sub(2))).1.len();
        u16::try_from(lines).unwrap_or(u16::MAX).saturating_add(2)
    }
}

impl Widget for ReplanBox<'_> {
    fn render(self, area: Rect, buf: &mut Buffer) {
        let (title, lines) = self.text(usize::from(area.width.saturating_sub(2)));
        Clear.render(area, buf);
        Paragraph::new(lines).block(panel(title)).render(area, buf);
    }
}

/// A candidate against the plan in use, and the keys that answer it.
fn candidate_lines(c: &Candidate) -> Vec<Line<'static>> {
    let row = |name: &str, length_m: f64, eta_s: f64, planned: usize| {
        format!("{name:<19} {:>9}  {}  {planned} of {}", metres(length_m), clock(eta_s), c.samples)
    };
    let mut lines = vec![
        Line::raw(format!("{:<19} {:>9}  {:<8}  samples", "from here", "length", "ETA")),
        Line::raw(row(
            &format!("{} (now)", c.current),
            c.current_m,
            c.current_eta_s,
            c.current_planned,
        )),
    ];
    match &c.refused {
        Some(why) if c.planned == 0 && c.length_m == 0.0 => {
            lines.push(Line::raw(why.clone()));
            lines.push(Line::raw(""));
            lines.push(Line::raw("Esc: close"));
        }
        Some(why) => {
            lines.push(Line::raw(row(&c.planner, c.length_m, c.eta_s, c.planned)));
            lines.push(Line::raw(why.clone()));
            lines.push(Line::raw(""));
            lines.push(Line::raw("nothing to apply; Esc: close"));
        }
        None => {
            lines.push(Line::raw(row(&c.planner, c.length_m, c.eta_s, c.planned)));
            lines.push(Line::raw(format!(
                "{}; planned in {:.0} ms",
                signed_change(c),
                c.compute_ms.ceil()
            )));
            lines.extend(answer_lines(c));
        }
    }
    if let Some(fit) = &c.fit {
        lines.extend(fit_lines(c, fit));
    }
    lines
}

/// The plan that keeps the budget, when the plan in use passes it, and the key that takes
/// it.
fn fit_lines(c: &Candidate, fit: &Fit) -> Vec<Line<'static>> {
    const NAMED: usize = 6;
    let mut names: Vec<String> = fit
        .left_out
        .iter()
        .take(NAMED)
        .map(|(index, label)| match label {
            Some(label) => format!("{index} ({label})"),
            None => index.to_string(),
        })
        .collect();
    if fit.left_out.len() > NAMED {
        names.push(format!("{} more", fit.left_out.len() - NAMED));
    }
    let samples = if fit.left_out.len() == 1 { "sample" } else { "samples" };
    let bold = Style::default().add_modifier(Modifier::BOLD);
    vec![
        Line::raw(""),
        Line::styled(format!("{} passes its budget", c.current), bold),
        Line::raw(format!(
            "b: leave out {samples} {} and keep {}: {} of {} samples, {}, ETA {}, {}",
            names.join(", "),
            c.current,
            fit.planned,
            c.samples,
            metres(fit.length_m),
            clock(fit.eta_s),
            fit.budget.margin()
        )),
    ]
}

/// The keys that answer a candidate: a much longer one is applied only with `y`.
fn answer_lines(c: &Candidate) -> Vec<Line<'static>> {
    if c.much_longer() {
        vec![
            Line::styled(
                format!(
                    "much longer (over {:.0}%): y applies it anyway",
                    100.0 * REPLAN_LONGER_LIMIT
                ),
                Style::default().add_modifier(Modifier::BOLD),
            ),
            Line::raw(format!("Esc or n: keep {}", c.current)),
        ]
    } else {
        vec![Line::raw(format!("p or Enter: apply it   Esc or n: keep {}", c.current))]
    }
}
