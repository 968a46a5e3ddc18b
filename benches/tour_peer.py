"""furrow's tour against PyVRP on the same cost matrix.

For each sample count, writes a seeded random mission (`order fastest`, samples at random on
the field, from lane 1's bottom, home at the end), has `furrow plan MISSION --matrix FILE`
write its tour problem (every sample's two arm states, the lane graph's costs between them)
with furrow's tour and solve time, gives the same matrix to PyVRP (a state-of-the-art VRP
solver: one vehicle from the start depot to the finish depot, each sample a required
mutually exclusive group of its states, costs in milliseconds) for --seconds, and prints both
costs side by side. Runs in the peers' virtual environment (tests/peers/requirements.txt):

    target/peers/bin/python benches/tour_peer.py --furrow target/release/furrow \\
        --field paper-65 --samples 100 200 --seconds 60
"""

import argparse
import json
import os
import random
import subprocess
import sys
import tempfile
import time

from pyvrp import Model
from pyvrp.stop import MaxRuntime

FIELDS = {"paper-65": (65, 207.0), "iowa-corn": (48, 180.0), "demo-8": (8, 30.0)}
# A cost PyVRP takes for "no way there": large, and still an integer it can add.
NO_WAY = 10**12


def mission(field, n, seed, rounds):
    rows, length = FIELDS[field]
    rng = random.Random(seed)
    lines = [f'mission "tour-{n}" on field "{field}"', "order fastest", "start at lane 1, 0 m, heading up", "finish at start", ""]
    if rounds is not None:
        lines.append(f"tour rounds {rounds}")
    seen = set()  # a sample twice is an error
    while len(seen) < n:
        sample = (rng.randint(1, rows), round(rng.uniform(0, length), 1))
        if sample not in seen:
            seen.add(sample)
            lines.append(f"sample row {sample[0]} at {sample[1]} m")
    return "\n".join(lines) + "\n"


def pyvrp_cost(problem, seconds, seed):
    m = problem["matrix"]
    scale = 1000  # seconds (or metres) to whole milliseconds (millimetres)
    as_int = lambda c: NO_WAY if c is None else round(c * scale)
    model = Model()
    start_at, finish_at = model.add_location(x=0, y=0), model.add_location(x=0, y=0)
    start = model.add_depot(start_at, name="start")
    finish = model.add_depot(finish_at, name="finish")
    model.add_vehicle_type(num_available=1, start_depot=start, end_depot=finish)
    at = {}  # node -> its location
    for nodes in m["groups"]:
        if not nodes:
            continue
        group = model.add_client_group(required=True)
        for node in nodes:
            at[node] = model.add_location(x=0, y=0)
            model.add_client(at[node], required=False, group=group)
    sources = {0: start_at, **at}
    for a, frm in sources.items():
        for b, to in at.items():
            if a != b:
                model.add_edge(frm, to, distance=as_int(m["costs"][a][b]))
        model.add_edge(frm, finish_at, distance=as_int(m["to_finish"][a]))
    for to in [start_at, *at.values()]:
        model.add_edge(finish_at, to, distance=NO_WAY)
    for frm in at.values():
        model.add_edge(frm, start_at, distance=NO_WAY)
    model.add_edge(start_at, finish_at, distance=NO_WAY)
    started = time.monotonic()
    result = model.solve(stop=MaxRuntime(seconds), seed=seed, display=False)
    return result.cost() / scale, time.monotonic() - started, result.is_feasible()


def main():
    parser = argparse.ArgumentParser()
    parser.add_argument("--furrow", default="target/release/furrow")
    parser.add_argument("--field", default="paper-65", choices=sorted(FIELDS))
    parser.add_argument("--samples", type=int, nargs="+", default=[20, 50, 100, 200])
    parser.add_argument("--seconds", type=float, default=60.0)
    parser.add_argument("--seed", type=int, default=1)
    parser.add_argument("--rounds", type=int, default=None, help="furrow's rounds of local search (the mission's `tour rounds`; default 3000)")
    parser.add_argument("--max-gap", type=float, default=None, help="exit 1 when furrow's tour is this many percent above PyVRP's")
    args = parser.parse_args()
    worst = float("-inf")
    print(f"field {args.field}, PyVRP for {args.seconds:g} s a mission; costs in the mission's unit (time: s, travel only)")
    print(f"{'samples':>7}  {'furrow':>10} {'proven':>6} {'solve s':>8} {'matrix s':>8}  {'PyVRP':>10}  {'gap %':>6}")
    with tempfile.TemporaryDirectory() as tmp:
        for n in args.samples:
            path = os.path.join(tmp, f"tour-{n}.mission")
            with open(path, "w") as f:
                f.write(mission(args.field, n, args.seed + n, args.rounds))
            out = os.path.join(tmp, f"tour-{n}.json")
            subprocess.run([args.furrow, "plan", path, "--matrix", out], check=True, stdout=subprocess.DEVNULL)
            with open(out) as f:
                problem = json.load(f)
            ours = problem["furrow"]
            theirs, took, feasible = pyvrp_cost(problem, args.seconds, args.seed)
            gap = 100.0 * (ours["cost"] - theirs) / theirs
            worst = max(worst, gap)
            flag = "" if feasible else " (PyVRP infeasible)"
            print(
                f"{n:>7}  {ours['cost']:>10.1f} {str(ours['proven_optimal']):>6} {ours['solve_s']:>8.3f} "
                f"{ours['matrix_s']:>8.3f}  {theirs:>10.1f}  {gap:>6.2f}{flag}",
                flush=True,
            )
    if args.max_gap is not None and worst > args.max_gap:
        print(f"furrow's tour is {worst:.2f} % above PyVRP's (at most {args.max_gap} % allowed)")
        return 1
    return 0


if __name__ == "__main__":
    sys.exit(main())
