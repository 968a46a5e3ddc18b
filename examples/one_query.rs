//! Probe: one hybrid A* query on a shipped field, with its figures
//! (`cargo run --release --example one_query -- FIELD LANE Y up|down ROW GOAL_Y`).
use furrow::planner::hybrid::Hybrid;
use furrow::planner::{Destination, Goal, Heading, LanePose};

fn main() {
    let a: Vec<String> = std::env::args().skip(1).collect();
    let field = furrow::field::resolve(&a[0]).expect("field");
    let lane: u32 = a[1].parse().expect("lane");
    let y: f64 = a[2].parse().expect("y");
    let heading = if a[3] == "up" { Heading::Up } else { Heading::Down };
    let row: u32 = a[4].parse().expect("row");
    let gy: f64 = a[5].parse().expect("goal y");
    let h = Hybrid::new(&field, &furrow::robot::Robot::AMIGA);
    let t = std::time::Instant::now();
    match h
        .plan_found(LanePose { lane, y_m: y, heading }, Destination::Sample(Goal { row, y_m: gy }))
    {
        Ok((f, p)) => {
            println!(
                "{:?}: expanded {} driven {} plan {}",
                t.elapsed(),
                f.expanded,
                f.driven_m,
                p.length_m
            );
            for l in &p.legs {
                println!("  {l}");
            }
        }
        Err(e) => println!("{:?}: {e}", t.elapsed()),
    }
}
