//! The plan statistics panel: the planner in use (and all planners, when others planned
//! too), planning times, the samples, the mission's budget against the projected finish,
//! the metres planned, driven and to go, the cross-track error and the crop clearance.

use ratatui::buffer::Buffer;
use ratatui::layout::Rect;
use ratatui::style::{Modifier, Style};
use ratatui::text::Line;
use ratatui::widgets::{Paragraph, Widget, Wrap};

use super::app::{PlanTally, Snapshot};
use super::panel::panel;

/// The plan statistics panel's widget.
pub(super) struct PlanStatistics<'a> {
    snapshot: &'a Snapshot,
}

impl<'a> PlanStatistics<'a> {
    pub(super) fn new(snapshot: &'a Snapshot) -> PlanStatistics<'a> {
        PlanStatistics { snapshot }
    }

    /// The panel's lines at `width` columns.
    fn lines(&self, width: usize) -> Vec<Line<'static>> {
        let s = self.snapshot;
        let current = s.current_plans().cloned().unwrap_or_default();
        let counts = format!(
            "{} sampled, {} skipped, {} failed",
            s.samples_ok, s.samples_skipped, s.samples_failed
        );
        let samples = format!("samples {} of {}", s.samples_finished(), s.samples_total);
        let full = format!("{samples} finished: {counts}");
        let samples = if full.len() <= width { full } else { format!("{samples}: {counts}") };
        let now = match s.cross_track_m {
            Some(now_m) => format!("{now_m:.3} m now"),
            None => "- now (not in a lane)".to_string(),
        };
        let clearance = s.min_clearance_m.map_or("-".to_string(), |c_m| format!("{c_m:.2} m"));
        let mut lines: Vec<Line<'static>> = [
            self.plans(&current, width),
            plan_times(&current),
            samples,
            format!(
                "planned {:.0} m, driven {:.0} m, {:.0} m to go",
                s.planned_m, s.driven_m, s.remaining_m
            ),
            format!("cross-track {now}, {:.3} m max", s.cross_track_max_m),
            format!("crop clearance {clearance} min"),
        ]
        .into_iter()
        .map(Line::raw)
        .collect();
        // The budget after the samples; over it, first and bold.
        if let Some(b) = &s.budget {
            if b.over() {
                let bold = Style::default().add_modifier(Modifier::BOLD);
                lines.insert(0, Line::styled(format!("OVER {}", b.words()), bold));
            } else {
                lines.insert(3, Line::raw(b.words()));
            }
        }
        lines
    }

    /// The planner in use's plans and how many succeeded; when other planners planned too
    /// (a replan, a mission's per-sample planners), their sum apart, never mixed into the
    /// planner in use.
    fn plans(&self, current: &PlanTally, width: usize) -> String {
        let s = self.snapshot;
        let rate = |ok: usize, n: usize| if n == 0 { 0.0 } else { 100.0 * ok as f64 / n as f64 };
        let mut head = format!(
            "{}: {} plans, {:.0}% ok",
            s.planner,
            current.calls,
            rate(current.ok, current.calls)
        );
        if s.plans.iter().any(|t| t.planner != s.planner) {
            let (calls, ok) = s.plans.iter().fold((0, 0), |(c, o), t| (c + t.calls, o + t.ok));
            let all = format!("; all planners: {calls} plans, {:.0}% ok", rate(ok, calls));
            let short = format!("; all: {calls} plans, {:.0}% ok", rate(ok, calls));
            if head.chars().count() + all.len() <= width {
                head.push_str(&all);
            } else {
                head.push_str(&short);
            }
        }
        head
    }
}

/// Planning times in microseconds, or in milliseconds once they are large.
fn plan_times(t: &PlanTally) -> String {
    if t.max_us >= 10_000.0 {
        let ms = |us: f64| us / 1000.0;
        format!(
            "plan time {:.1} last, {:.1} mean, {:.1} max ms",
            ms(t.last_us),
            ms(t.mean_us),
            ms(t.max_us)
        )
    } else {
        format!("plan time {:.1} last, {:.1} mean, {:.1} max us", t.last_us, t.mean_us, t.max_us)
    }
}

impl Widget for PlanStatistics<'_> {
    fn render(self, area: Rect, buf: &mut Buffer) {
        let width = usize::from(area.width.saturating_sub(2));
        Paragraph::new(self.lines(width))
            .block(panel("plan statistics"))
            .wrap(Wrap { trim: true })
            .render(area, buf);
    }
}
