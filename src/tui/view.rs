//! Drawing: the frame's layout and one widget per panel. [`layout`] says where each panel
//! goes (a small function of the terminal's size and the app's state), [`draw`] draws one
//! panel with its widget in its area, and `impl Widget for &App` does both for a whole
//! frame. Each widget draws only inside the area it is given; the panels' areas tile the
//! screen, and only a popup (help, a question, the recap) is drawn over them.
//!
//! Monochrome by design (bold and reverse only, and map symbols that differ in shape), so
//! it reads the same with NO_COLOR, on a monochrome terminal and in the sun; no mouse
//! needed.

use ratatui::buffer::Buffer;
use ratatui::layout::{Constraint, Direction, Layout, Rect};
use ratatui::widgets::{Paragraph, Widget, Wrap};

use super::app::{App, Overlay};
use super::current_action::CurrentAction;
use super::events::Events;
use super::header::Header;
use super::map::Map;
use super::panel::centered;
use super::plan_statistics::PlanStatistics;
use super::popups::{Help, QuitQuestion, Recap};
use super::replan_box::ReplanBox;
use super::robot_panel::{DriveQuestion, RobotLink};
use super::row_position::RowPosition;

pub use super::map::LEGEND;

/// The smallest terminal the UI draws in.
pub const MIN_SIZE: (u16, u16) = (60, 16);

/// A part of the frame, drawn by its own widget in its own area.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Panel {
    /// "terminal too small", in place of everything else below [`MIN_SIZE`].
    TooSmall,
    /// The header line: names, state, clock, speed, the help hint.
    Header,
    Map,
    /// Three lines when the screen is `wide`, else two.
    RowPosition {
        wide: bool,
    },
    /// The paper's action on a line of its own when the screen is `wide`.
    CurrentAction {
        wide: bool,
    },
    /// A real robot's link and localisation.
    RobotLink,
    PlanStatistics,
    /// The event log, in its panel or over the whole screen.
    Events,
    /// The replan preview (the `p` key): a panel of its own beside the map, not drawn over
    /// the others.
    ReplanBox,
    /// The keys and the map's symbols, over the panels.
    Help,
    /// The run's recap, over the panels.
    Recap,
    /// Quit a running mission?, over the panels.
    QuitQuestion,
    /// Drive the real robot?, over the panels.
    DriveQuestion,
}

impl Panel {
    /// Drawn over the other panels while open (the only areas that overlap others).
    pub fn is_popup(self) -> bool {
        matches!(self, Panel::Help | Panel::Recap | Panel::QuitQuestion | Panel::DriveQuestion)
    }
}

/// The panels of `app`'s frame in `area`, each with its area, in the order they are
/// drawn: below [`MIN_SIZE`] only the "too small" message; else the header line, the
/// panels below it (none drawn over another), and an open popup last.
pub fn layout(app: &App, area: Rect) -> Vec<(Panel, Rect)> {
    if area.width < MIN_SIZE.0 || area.height < MIN_SIZE.1 {
        return vec![(Panel::TooSmall, area)];
    }
    let [header, rest] = Layout::default()
        .direction(Direction::Vertical)
        .constraints([Constraint::Length(1), Constraint::Min(8)])
        .areas(area);
    let mut panels = vec![(Panel::Header, header)];
    let replan = (app.overlay == Overlay::Replan)
        .then(|| ReplanBox::new(&app.replan, &app.snapshot.planner));
    if app.log_full {
        // The replan box below the log, as tall as it wants (the log keeps three rows).
        let replan_rows = replan.as_ref().map_or(0, |replan| replan.rows(rest.width));
        let [log, replan_area] = Layout::default()
            .direction(Direction::Vertical)
            .constraints([Constraint::Min(3), Constraint::Length(replan_rows)])
            .areas(rest);
        panels.push((Panel::Events, log));
        if replan.is_some() {
            panels.push((Panel::ReplanBox, replan_area));
        }
    } else {
        panels.extend(tiles(app, area, rest, replan));
    }
    // Overlays keep the header in sight.
    panels.extend(popup(app, rest));
    panels
}

/// The panels below the header, `rest` of the screen `area`: the map at the left; the row
/// position, the current action, a real robot's link and the plan statistics at the
/// right, and the replan box under them when it is open; the events below them (8 rows
/// from 30 rows up, else 4).
fn tiles(app: &App, area: Rect, rest: Rect, replan: Option<ReplanBox<'_>>) -> Vec<(Panel, Rect)> {
    let [body, log] = Layout::default()
        .direction(Direction::Vertical)
        .constraints([
            Constraint::Min(8),
            Constraint::Length(if area.height >= 30 { 8 } else { 4 }),
        ])
        .areas(rest);
    let wide = area.width >= 100;
    let [left, right] = Layout::default()
        .direction(Direction::Horizontal)
        .constraints(if wide {
            [Constraint::Percentage(45), Constraint::Percentage(55)]
        } else {
            [Constraint::Length(22), Constraint::Min(30)]
        })
        .areas(body);
    let (action_rows, link_rows) = right_rows(app, right, wide, area.height >= 30);
    let position_rows = if wide { 5 } else { 4 };
    let [position, action, link, statistics, replan_area] = match &replan {
        None => {
            let [position, action, link, statistics] = Layout::default()
                .direction(Direction::Vertical)
                .constraints([
                    Constraint::Length(position_rows),
                    Constraint::Length(action_rows),
                    Constraint::Length(link_rows),
                    Constraint::Min(3),
                ])
                .areas(right);
            [position, action, link, statistics, Rect::default()]
        }
        Some(replan) => {
            let free = right.height.saturating_sub(link_rows);
            let wanted = replan.rows(right.width);
            let [position_rows, action_rows, statistics_rows, replan_rows] =
                make_room(free, wanted, position_rows, action_rows);
            Layout::default()
                .direction(Direction::Vertical)
                .constraints(
                    [position_rows, action_rows, link_rows, statistics_rows, replan_rows]
                        .map(Constraint::Length),
                )
                .areas(right)
        }
    };
    let mut panels = vec![(Panel::Map, left)];
    if link_rows > 0 {
        panels.push((Panel::RobotLink, link));
    }
    panels.extend([
        (Panel::RowPosition { wide }, position),
        (Panel::CurrentAction { wide }, action),
        (Panel::PlanStatistics, statistics),
        (Panel::Events, log),
    ]);
    if replan.is_some() {
        panels.push((Panel::ReplanBox, replan_area));
    }
    // A panel given no rows (by the replan box) is not drawn.
    panels.retain(|(_, area)| !area.is_empty());
    panels
}

/// The rows of the row position, the current action, the plan statistics and the replan
/// box when the box is open, in the `free` rows a real robot's link leaves: the box as tall
/// as it wants (`wanted`), its rows taken from the statistics first, then from the current
/// action (`action_rows` without the box), then from the row position (`position_rows`).
/// A panel left fewer than three rows (its borders and one line) gives them to the box, so
/// the box asked for is as tall as the candidate that follows it and nothing moves when it
/// comes.
fn make_room(free: u16, wanted: u16, position_rows: u16, action_rows: u16) -> [u16; 4] {
    let mut replan_rows = wanted.min(free);
    let mut left = free - replan_rows;
    let mut rows = [position_rows, action_rows, u16::MAX].map(|panel_rows| {
        let got = panel_rows.min(left);
        left -= got;
        got
    });
    for got in &mut rows {
        if *got < 3 {
            replan_rows += *got;
            *got = 0;
        }
    }
    let [position_rows, action_rows, statistics_rows] = rows;
    [position_rows, action_rows, statistics_rows, replan_rows]
}

/// The rows of the current action and of a real robot's link panel in the right column
/// `right`. The link panel is as tall as its lines need (a fault and what clears it are
/// never cut), leaving the statistics three rows; a fault takes rows from the current
/// action (the robot is at rest meanwhile), and without one the panel keeps to two lines
/// (three when the screen is `tall`).
fn right_rows(app: &App, right: Rect, wide: bool, tall: bool) -> (u16, u16) {
    let faulted = app.real_robot.is_some() && app.snapshot.fault.is_some();
    let action_rows: u16 = match (faulted, wide) {
        (true, _) => 4,
        (false, true) => 8,
        (false, false) => 7,
    };
    if app.real_robot.is_none() {
        return (action_rows, 0);
    }
    let fixed: u16 = if wide { 5 } else { 4 } + action_rows;
    let room = right.height.saturating_sub(fixed + 3).max(3);
    let most = match (faulted, tall) {
        (true, _) => room,
        (false, true) => 5,
        (false, false) => 4,
    };
    let width = usize::from(right.width.saturating_sub(2));
    let wanted = RobotLink::new(&app.snapshot).rows_wanted(width);
    let wanted = u16::try_from(wanted).unwrap_or(u16::MAX).saturating_add(2);
    (action_rows, wanted.min(most).min(room))
}

/// The box open over the panels, if any, in `rest` (the screen below the header).
fn popup(app: &App, rest: Rect) -> Option<(Panel, Rect)> {
    let area = rest;
    let fit = |rows: u16| rows.min(area.height);
    match app.overlay {
        Overlay::Help => {
            let width = 78.min(area.width);
            let lines = Help::lines(usize::from(width.saturating_sub(2))).len() as u16;
            Some((Panel::Help, centered(area, width, fit(lines + 2))))
        }
        // Not over the panels: a panel of its own (`tiles`), beside the map, so the
        // candidate's path (+) shows on the map.
        Overlay::None | Overlay::Replan => None,
        Overlay::Recap => {
            let height = fit(Recap::new(app.recap.as_deref().unwrap_or_default()).rows());
            let width = area.width.saturating_sub(4).min(100);
            Some((Panel::Recap, centered(area, width, height)))
        }
        Overlay::ConfirmDrive => {
            let height = fit(DriveQuestion::new(app).rows());
            Some((Panel::DriveQuestion, centered(area, 56.min(area.width), height)))
        }
        Overlay::ConfirmQuit => Some((Panel::QuitQuestion, centered(area, 50.min(area.width), 6))),
    }
}

/// Draws `panel` of `app` with its widget, inside `area` only.
pub fn draw(app: &App, panel: Panel, area: Rect, buf: &mut Buffer) {
    let s = &app.snapshot;
    match panel {
        Panel::TooSmall => {
            let text = format!(
                "terminal too small: furrow needs {}x{}, this one is {}x{}",
                MIN_SIZE.0, MIN_SIZE.1, area.width, area.height
            );
            Paragraph::new(text).wrap(Wrap { trim: true }).render(area, buf);
        }
        Panel::Header => Header::new(app).render(area, buf),
        Panel::Map => Map::new(app).render(area, buf),
        Panel::RowPosition { wide } => RowPosition::new(s, app.map.rows, wide).render(area, buf),
        Panel::CurrentAction { wide } => CurrentAction::new(s, wide).render(area, buf),
        Panel::RobotLink => RobotLink::new(s).render(area, buf),
        Panel::PlanStatistics => PlanStatistics::new(s).render(area, buf),
        Panel::Events => Events::new(app).render(area, buf),
        Panel::ReplanBox => ReplanBox::new(&app.replan, &s.planner).render(area, buf),
        Panel::Help => Help.render(area, buf),
        Panel::Recap => Recap::new(app.recap.as_deref().unwrap_or_default()).render(area, buf),
        Panel::QuitQuestion => QuitQuestion.render(area, buf),
        Panel::DriveQuestion => DriveQuestion::new(app).render(area, buf),
    }
}

/// The whole frame: each panel of [`layout`] drawn in its area.
impl Widget for &App {
    fn render(self, area: Rect, buf: &mut Buffer) {
        for (panel, panel_area) in layout(self, area) {
            draw(self, panel, panel_area, buf);
        }
    }
}

#[cfg(test)]
mod tests {
    use super::make_room;

    #[test]
    fn the_replan_box_takes_its_rows_from_the_statistics_then_the_action_then_the_position() {
        // 80x24: 19 rows at the right; the candidate's box (8) takes the statistics' rows.
        assert_eq!(make_room(19, 8, 4, 7), [4, 7, 0, 8]);
        // 120x40: room for every panel.
        assert_eq!(make_room(31, 8, 5, 8), [5, 8, 10, 8]);
        // The box asked for (6) gets the statistics' last two rows: as tall as a candidate.
        assert_eq!(make_room(19, 6, 4, 7), [4, 7, 0, 8]);
        // 60x16: the current action gives its rows, the row position keeps one line.
        assert_eq!(make_room(11, 8, 4, 7), [3, 0, 0, 8]);
        for free in 0..40 {
            for wanted in 0..20 {
                for (position, action) in [(4, 7), (5, 8), (4, 4), (5, 4)] {
                    let rows = make_room(free, wanted, position, action);
                    assert_eq!(rows.iter().sum::<u16>(), free, "{free} {wanted}: {rows:?}");
                    assert!(rows[3] >= wanted.min(free), "{free} {wanted}: {rows:?}");
                    assert!(rows[..3].iter().all(|&r| r == 0 || r >= 3), "{rows:?}");
                }
            }
        }
    }
}
