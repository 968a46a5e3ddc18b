//! The `furrow` command line: the plan contract on stdin/stdout, exit codes, messages.

use furrow::batch::Answer;
use furrow::planner::{Query, validate};

use crate::support::{furrow, shipped, stderr, stdout};
use furrow::robot::Robot;

#[test]
fn batch_answers_every_line_in_order() {
    let input = r#"{"start":{"lane":3,"y":10.5,"heading":"up"},"goal":{"row":12,"y":45.0}}
{"start":{"lane":3,"y":10.5,"heading":"sideways"},"goal":{"row":12,"y":45.0}}

{"start":{"lane":99,"y":10.5,"heading":"up"},"goal":{"row":12,"y":45.0}}
not json
{"start":{"lane":1,"y":0,"heading":"down"},"goal":{"row":65,"y":207}}
"#;
    for planner in ["heuristic", "astar"] {
        let out = furrow(
            &["plan", "--field", "fields/paper-65.yaml", "--planner", planner, "--batch", "-"],
            input,
        );
        assert!(out.status.success(), "{}", stderr(&out));
        let lines: Vec<String> = stdout(&out).lines().map(String::from).collect();
        assert_eq!(lines.len(), 5, "one answer per query line, blank lines skipped");
        let answers: Vec<Answer> =
            lines.iter().map(|l| serde_json::from_str(l).expect("JSON answer")).collect();
        let field = shipped("paper-65");
        let queries: Vec<Option<Query>> = input
            .lines()
            .filter(|l| !l.trim().is_empty())
            .map(|l| serde_json::from_str(l).ok())
            .collect();
        for (answer, query) in answers.iter().zip(&queries) {
            if let Answer::Planned { ok, length_m, legs, actions, plan_us } = answer {
                assert!(*ok && *plan_us >= 0.0);
                let plan = furrow::planner::Plan { length_m: *length_m, legs: legs.clone() };
                let query = query.expect("only valid queries are planned");
                assert!(validate(&field, &Robot::AMIGA, &query, &plan).is_ok());
                assert_eq!(actions, &plan.actions());
            }
        }
        assert!(
            matches!(&answers[0], Answer::Planned { length_m, .. } if (length_m - 74.54).abs() < 1e-9)
        );
        assert!(
            matches!(&answers[1], Answer::Failed { ok: false, error } if error.starts_with("line 2, column 48: malformed query") && error.contains("sideways"))
        );
        assert!(
            matches!(&answers[2], Answer::Failed { error, .. } if error.contains("lane 99 does not exist"))
        );
        assert!(
            matches!(&answers[3], Answer::Failed { error, .. } if error.starts_with("line 5, column 2: malformed query"))
        );
        assert!(
            matches!(&answers[4], Answer::Planned { length_m, .. } if (length_m - (63.0 * 2.38 + 207.0)).abs() < 1e-9)
        );
    }
}

#[test]
fn batch_json_has_the_contract_keys() {
    let out = furrow(
        &["plan", "--field", "paper-65", "--batch", "-"],
        r#"{"start":{"lane":32,"y":78,"heading":"up"},"goal":{"row":47,"y":30}}"#,
    );
    let value: serde_json::Value = serde_json::from_str(stdout(&out).trim()).expect("JSON");
    let keys: Vec<&str> = value.as_object().expect("object").keys().map(String::as_str).collect();
    assert_eq!(keys, ["actions", "legs", "length_m", "ok", "plan_us"]);
    let mut value = value;
    value["plan_us"] = serde_json::json!(0.0);
    insta::assert_json_snapshot!(value);
}

#[test]
fn single_query_in_words_and_json() {
    let out = furrow(
        &[
            "plan",
            "--field",
            "paper-65",
            "--from",
            "lane=3,y=10.5,heading=up",
            "--to",
            "row=12,y=45",
        ],
        "",
    );
    assert!(out.status.success());
    let text = stdout(&out);
    assert!(text.contains("length 74.54 m"), "{text}");
    assert!(text.contains("switch at 0 m from lane 3 to lane 11, facing down"), "{text}");
    let out = furrow(
        &[
            "plan",
            "--field",
            "paper-65",
            "--from",
            "lane=3,y=10.5,heading=up",
            "--to",
            "row=12,y=45",
            "--json",
        ],
        "",
    );
    let answer: Answer = serde_json::from_str(stdout(&out).trim()).expect("JSON");
    assert!(matches!(answer, Answer::Planned { ok: true, .. }));
}

#[test]
fn exit_codes() {
    // 1: the query cannot be planned.
    let out = furrow(
        &["plan", "--field", "paper-65", "--from", "lane=3,y=10,heading=up", "--to", "row=99,y=4"],
        "",
    );
    assert_eq!(out.status.code(), Some(1));
    assert!(stderr(&out).contains("goal row 99 does not exist; this field has rows 1..=65"));
    // 64: bad command line, with the reason.
    let out =
        furrow(&["plan", "--field", "paper-65", "--from", "lane=3,y=10", "--to", "row=9,y=4"], "");
    assert_eq!(out.status.code(), Some(64));
    assert!(stderr(&out).contains("missing `heading`"), "{}", stderr(&out));
    let out = furrow(&["plan", "--field", "paper-65", "--planner", "dijkstra", "--batch", "-"], "");
    assert_eq!(out.status.code(), Some(64));
    assert!(stderr(&out).contains("unknown planner `dijkstra`"));
    // 3: bad input file, named.
    let out = furrow(&["plan", "--field", "no-such-field", "--batch", "-"], "");
    assert_eq!(out.status.code(), Some(3));
    assert!(stderr(&out).contains("no-such-field"));
    let out = furrow(&["bench", "--batch", "/no/such/queries.jsonl"], "");
    assert_eq!(out.status.code(), Some(3));
    assert!(stderr(&out).contains("/no/such/queries.jsonl"));
}

#[test]
fn bad_field_file_is_drawn_with_its_line() {
    let dir = tempfile::tempdir().expect("temp dir");
    let path = dir.path().join("bad.yaml");
    std::fs::write(&path, "name: bad\nrows: 4\nrow_spacing_m: 1\nrow_length_m: 50\nblocked: [{lane: 7, from_y_m: 1, to_y_m: 2}]\n").expect("written");
    let out = furrow(&["plan", "--field", path.to_str().expect("utf-8"), "--batch", "-"], "");
    assert_eq!(out.status.code(), Some(3));
    let err = stderr(&out);
    assert!(err.contains("bad.yaml"), "{err}");
    assert!(err.contains("`blocked[0].lane` is 7; this field's lanes are 0..=4"), "{err}");
    assert!(err.contains("blocked: [{lane: 7"), "the source line is shown: {err}");
}

#[test]
fn bench_reports_every_planner_validated() {
    let dir = tempfile::tempdir().expect("temp dir");
    let plot = dir.path().join("box.svg");
    let out = furrow(
        &[
            "bench",
            "--field",
            "iowa-corn",
            "--queries",
            "300",
            "--scale-queries",
            "20",
            "--hybrid-queries",
            "12",
            "--json",
            "--plot",
            plot.to_str().expect("utf-8"),
        ],
        "",
    );
    assert!(out.status.success(), "{}", stderr(&out));
    let report: serde_json::Value = serde_json::from_str(&stdout(&out)).expect("JSON report");
    let planners = report["planners"].as_array().expect("planners");
    assert_eq!(planners.len(), 5);
    for p in planners {
        let n = if p["planner"] == "hybrid-astar" { 12 } else { 300 };
        assert_eq!(p["queries"], n);
        assert_eq!(p["invalid"], 0, "{p}");
    }
    // Hybrid A* plans every query, through the alleys too, never longer than astar's.
    let hybrid = &planners[4];
    assert_eq!(
        (hybrid["success_rate"].as_f64(), hybrid["ratio_mean"].as_f64()),
        (Some(1.0), Some(1.0))
    );
    let table = report["hybrid"].as_array().expect("hybrid table");
    assert_eq!(table.len(), 5);
    assert_eq!((&table[3]["search"], &table[3]["queries"]), (&"naive".into(), &12.into()));
    assert!(table[3]["mean_nodes"].as_f64() > table[2]["mean_nodes"].as_f64());
    // Around the yard's obstacles: every query planned, some around one, and shorter
    // on the mean than astar's on the lane graph, which cannot go around.
    let yard = &table[4];
    assert_eq!((&yard["field"], &yard["success_rate"]), (&"yard-12".into(), &1.0.into()));
    assert!(yard["around"].as_u64() > Some(0) && yard["ratio_mean"].as_f64() < Some(1.0), "{yard}");
    // Every path it returns passes the exact pose check. (Its success at coarse cells on this
    // narrow field is a figure, not a promise: the masks' inflation grows with the cell.)
    assert!(table.iter().all(|h| h["bad_poses"] == 0), "{table:?}");
    // The DQN planners cannot plan on a field with alleys: no plan, and no mean length.
    for p in &planners[2..4] {
        assert_eq!(p["success_rate"], 0.0, "{p}");
        assert!(p["mean_length_m"].is_null(), "{p}");
    }
    let astar = &planners[1];
    assert_eq!(astar["planner"], "astar");
    assert_eq!(astar["success_rate"], 1.0);
    assert_eq!(astar["optimal_rate"], 1.0);
    assert!(planners[0]["ratio_mean"].as_f64().expect("ratio") >= 1.0);
    assert_eq!(report["scaling"].as_array().expect("scaling").len(), 6);
    let svg = std::fs::read_to_string(&plot).expect("plot written");
    assert!(svg.starts_with("<svg") && svg.contains("heuristic") && svg.contains("astar"));
    // The text table names every planner and the paper's figures.
    let out = furrow(
        &[
            "bench",
            "--field",
            "demo-8",
            "--queries",
            "200",
            "--scale-queries",
            "0",
            "--hybrid-queries",
            "5",
        ],
        "",
    );
    let text = stdout(&out);
    assert!(
        text.contains("heuristic") && text.contains("astar") && text.contains("96.33%"),
        "{text}"
    );
}

#[test]
fn plan_poses_prints_the_checked_path_of_hybrid_astar() {
    let args = [
        "plan",
        "--field",
        "yard-12",
        "--planner",
        "hybrid-astar",
        "--from",
        "lane=3,y=10,heading=down",
        "--to",
        "row=11,y=5",
        "--poses",
    ];
    let out = furrow(&[&args[..], &["--json"]].concat(), "");
    assert!(out.status.success(), "{}", stderr(&out));
    let answer: serde_json::Value = serde_json::from_str(&stdout(&out)).expect("JSON");
    let poses = answer["poses"].as_array().expect("poses");
    assert!(poses.len() > 4);
    // The path starts at the query's start and goes around the trailer (beyond y -4.5).
    assert_eq!((poses[0]["x_m"].as_f64(), poses[0]["y_m"].as_f64()), (Some(1.9), Some(10.0)));
    assert!(poses.iter().any(|p| p["y_m"].as_f64().is_some_and(|y| y < -5.3)));
    // The legs in the same answer are the plan contract, valid on the field.
    let plan: furrow::planner::Plan = serde_json::from_value(answer.clone()).expect("a plan");
    let q = crate::support::query(3, 10.0, furrow::planner::Heading::Down, 11, 5.0);
    assert!(validate(&shipped("yard-12"), &Robot::AMIGA, &q, &plan).is_ok());
    let text = furrow(&args, "");
    assert!(stdout(&text).contains("every pose clear by the exact footprint check"));
    // The lane-graph planners have no poses to give.
    let mut astar = args.to_vec();
    astar[4] = "astar";
    let out = furrow(&astar, "");
    assert_eq!(out.status.code(), Some(3));
    assert!(stderr(&out).contains("--poses needs the hybrid-astar planner"), "{}", stderr(&out));
}
