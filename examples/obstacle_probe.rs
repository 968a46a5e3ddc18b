//! Probe: hybrid A* around a headland obstacle, its path and its projection.
use furrow::planner::hybrid::footprint::{Footprint, HEADING_BINS};
use furrow::planner::hybrid::grid::Grid;
use furrow::planner::hybrid::search::{Options, Search};
use furrow::planner::{Astar, Destination, Goal, Heading, Pose};

fn main() {
    let field = furrow::field::resolve("yard-12").expect("field");
    let robot = furrow::mission::Robot::default();
    let grid = Grid::of(&field, &robot, 0.05).expect("grid");
    let fp = Footprint::new(&robot, 0.05, HEADING_BINS);
    let astar = Astar::new(&field.without_obstacles());
    let start = Pose { lane: 3, y: 10.0, heading: Heading::Down };
    let dest = Destination::Sample(Goal { row: 11, y: 5.0 });
    let t = std::time::Instant::now();
    let cells = furrow::planner::hybrid::coarse::Cells::new(&field, &robot);
    let goals: Vec<(f64, f64)> = [11u32, 10].iter().map(|&l| (field.lane_x_m(l), 5.0)).collect();
    let coarse = cells.distances(&goals);
    println!(
        "coarse {:?} h(start) {:.2} h(-1) {:.2} h(under) {:.2}",
        t.elapsed(),
        coarse.h(1.9, 10.0),
        coarse.h(1.9, -1.0),
        coarse.h(4.5, -5.5)
    );
    let lanes = furrow::planner::hybrid::footprint::LaneTable::new(&field, &grid, &fp);
    let search = Search::new(&field, &grid, &fp, &astar, Options::default())
        .with_coarse(&coarse)
        .with_lanes(&lanes);
    let t = std::time::Instant::now();
    let r = search.run(start, dest);
    println!("{:?}", t.elapsed());
    match r {
        Ok(found) => {
            println!("expanded {} driven {}", found.expanded, found.driven_m);
            for p in &found.poses {
                println!("{:.3} {:.3} {:.1}", p.x_m, p.y_m, p.yaw_rad.to_degrees());
            }
        }
        Err(e) => println!("{e}"),
    }
}
