//! The training log: one CSV line per episode, and learning curves drawn from it.

use std::io::Write;
use std::path::Path;

use plotters::coord::types::RangedCoordf64;
use plotters::prelude::*;

use super::dqn::EpisodeLog;

pub const CSV_HEADER: &str = "episode,stage_rows,reward,success,steps,loss,epsilon,total_steps";

/// One episode as a CSV line (without the newline).
pub fn csv_line(e: &EpisodeLog) -> String {
    format!(
        "{},{},{:.3},{},{},{:.6},{:.4},{}",
        e.episode,
        e.rows,
        e.reward,
        u8::from(e.success),
        e.steps,
        e.loss,
        e.epsilon,
        e.total_steps
    )
}

/// Appends episodes to a CSV log, writing the header to a new file.
#[derive(Debug)]
pub struct CsvLog {
    file: std::io::BufWriter<std::fs::File>,
}

impl CsvLog {
    pub fn open(path: &Path) -> std::io::Result<CsvLog> {
        let new = !path.exists();
        let file = std::fs::OpenOptions::new().create(true).append(true).open(path)?;
        let mut log = CsvLog { file: std::io::BufWriter::new(file) };
        if new {
            writeln!(log.file, "{CSV_HEADER}")?;
        }
        Ok(log)
    }

    pub fn write(&mut self, e: &EpisodeLog) -> std::io::Result<()> {
        writeln!(self.file, "{}", csv_line(e))
    }

    pub fn flush(&mut self) -> std::io::Result<()> {
        self.file.flush()
    }
}

/// Moving averages over `window` episodes: (episode, mean reward, success rate).
pub fn smooth(episodes: &[EpisodeLog], window: usize) -> Vec<(f64, f64, f64)> {
    let window = window.max(1);
    let mut out = Vec::with_capacity(episodes.len());
    let (mut reward, mut success) = (0.0, 0.0);
    for (i, e) in episodes.iter().enumerate() {
        reward += f64::from(e.reward);
        success += f64::from(u8::from(e.success));
        if i >= window {
            reward -= f64::from(episodes[i - window].reward);
            success -= f64::from(u8::from(episodes[i - window].success));
        }
        let n = (i + 1).min(window) as f64;
        out.push((e.episode as f64, reward / n, success / n));
    }
    out
}

/// Where each curriculum stage starts: (first episode, rows), in order.
pub fn stage_starts(episodes: &[EpisodeLog]) -> Vec<(f64, u32)> {
    let mut starts: Vec<(f64, u32)> = Vec::new();
    for e in episodes {
        if starts.last().is_none_or(|&(_, rows)| rows != e.rows) {
            starts.push((e.episode as f64, e.rows));
        }
    }
    starts
}

/// Draws the learning curves (mean reward and success rate over the last 100 episodes) as
/// an SVG, with a vertical line and the rows where each curriculum stage starts.
pub fn plot_svg(episodes: &[EpisodeLog]) -> Result<String, String> {
    let mut svg = String::new();
    draw(episodes, &mut svg).map_err(|e| format!("cannot draw the curves: {e}"))?;
    Ok(svg)
}

fn draw(episodes: &[EpisodeLog], svg: &mut String) -> Result<(), Box<dyn std::error::Error>> {
    let points = smooth(episodes, 100);
    let root = SVGBackend::with_string(svg, (1100, 500)).into_drawing_area();
    root.fill(&WHITE)?;
    let panels = root.split_evenly((1, 2));
    let last = points.last().map_or(1.0, |p| p.0.max(1.0));
    let (lo, hi) = points.iter().fold((0.0_f64, 1.0_f64), |(lo, hi), p| (lo.min(p.1), hi.max(p.1)));
    let mut chart = ChartBuilder::on(&panels[0])
        .caption("mean reward (100 episodes)", ("sans-serif", 18))
        .margin(10)
        .x_label_area_size(35)
        .y_label_area_size(50)
        .build_cartesian_2d(0.0..last, lo..hi)?;
    chart.configure_mesh().x_desc("episode").light_line_style(WHITE).draw()?;
    chart.draw_series(LineSeries::new(points.iter().map(|p| (p.0, p.1)), &BLUE))?;
    let stages = stage_starts(episodes);
    draw_stages(&mut chart, &stages, (lo, hi))?;
    let mut chart = ChartBuilder::on(&panels[1])
        .caption("success rate (100 episodes)", ("sans-serif", 18))
        .margin(10)
        .x_label_area_size(35)
        .y_label_area_size(50)
        .build_cartesian_2d(0.0..last, 0.0..1.0)?;
    chart.configure_mesh().x_desc("episode").light_line_style(WHITE).draw()?;
    chart.draw_series(LineSeries::new(points.iter().map(|p| (p.0, p.2)), &RED))?;
    draw_stages(&mut chart, &stages, (0.0, 1.0))?;
    root.present()?;
    Ok(())
}

type Chart<'a, 'b> = ChartContext<'a, SVGBackend<'b>, Cartesian2d<RangedCoordf64, RangedCoordf64>>;

/// A grey line at each stage's first episode, labelled with its rows.
fn draw_stages(
    chart: &mut Chart<'_, '_>,
    stages: &[(f64, u32)],
    (lo, hi): (f64, f64),
) -> Result<(), Box<dyn std::error::Error>> {
    let grey = RGBColor(170, 170, 170);
    for &(x, rows) in stages {
        chart.draw_series(LineSeries::new([(x, lo), (x, hi)], grey))?;
        let label = Text::new(format!("{rows} rows"), (x, hi), ("sans-serif", 11).into_font());
        chart.draw_series(std::iter::once(label))?;
    }
    Ok(())
}

/// Reads episodes back from a CSV log (for curves of a resumed run).
pub fn read_csv(path: &Path) -> std::io::Result<Vec<EpisodeLog>> {
    let text = std::fs::read_to_string(path)?;
    Ok(text
        .lines()
        .skip(1)
        .filter_map(|line| {
            let f: Vec<&str> = line.split(',').collect();
            Some(EpisodeLog {
                episode: f.first()?.parse().ok()?,
                rows: f.get(1)?.parse().ok()?,
                reward: f.get(2)?.parse().ok()?,
                success: f.get(3)? == &"1",
                steps: f.get(4)?.parse().ok()?,
                loss: f.get(5)?.parse().ok()?,
                epsilon: f.get(6)?.parse().ok()?,
                total_steps: f.get(7)?.parse().ok()?,
            })
        })
        .collect())
}

#[cfg(test)]
mod tests {
    use super::*;

    fn episode(i: usize, success: bool) -> EpisodeLog {
        EpisodeLog {
            episode: i,
            rows: 5,
            reward: if success { 20.0 } else { -20.0 },
            success,
            steps: 10,
            loss: 0.5,
            epsilon: 0.1,
            total_steps: 10 * (i + 1),
        }
    }

    #[test]
    fn the_csv_round_trips_and_the_curves_smooth() {
        let dir = tempfile::tempdir().expect("tempdir");
        let path = dir.path().join("log.csv");
        let episodes: Vec<EpisodeLog> = (0..10).map(|i| episode(i, i % 2 == 0)).collect();
        let mut log = CsvLog::open(&path).expect("opens");
        for e in &episodes[..5] {
            log.write(e).expect("writes");
        }
        drop(log);
        let mut log = CsvLog::open(&path).expect("appends");
        for e in &episodes[5..] {
            log.write(e).expect("writes");
        }
        log.flush().expect("flushed");
        let text = std::fs::read_to_string(&path).expect("text");
        assert_eq!(text.lines().filter(|l| l.starts_with("episode,")).count(), 1);
        assert_eq!(read_csv(&path).expect("reads"), episodes);
        let s = smooth(&episodes, 4);
        assert_eq!(s[0], (0.0, 20.0, 1.0));
        assert_eq!(s[9], (9.0, 0.0, 0.5));
        let svg = plot_svg(&episodes).expect("draws");
        assert!(svg.contains("success rate"));
        // The stage boundary is drawn and labelled (one stage here).
        assert!(svg.contains("5 rows"));
        assert_eq!(stage_starts(&episodes), vec![(0.0, 5)]);
    }
}
