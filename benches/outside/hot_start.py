"""DAQP along a trajectory, cold and hot-started: the QP route a controller would take.

Usage (run.sh's virtual environment and its last step; README.md here):

    python hot_start.py --instances DIR --out ANSWERS.jsonl [--repeat 5]
    python hot_start.py --check ANSWERS.jsonl SCORED.jsonl

DIR holds consecutive ticks of one recorded motion, exported as `harness.py` takes them
(`<stem>.npz`, osqp-qp's polyhedral QP, and `<stem>.clarabel.json` for the instance's name
and digest), in the order of their file names. Every tick is solved by DAQP at its
defaults twice: cold (an empty working set) and hot, from the previous tick's multipliers
(`dual_start`: DAQP takes its working set from their signs), the hot chain following its
own answers. Each time is the median of `repeat` solves on DAQP's own clock: `solve_seconds`
its solve time, `setup_seconds` its setup time (the factorisation of this tick's H and A,
which a controller pays every tick too). The
answers, solver names `daqp` and `daqp-hot`, go to ANSWERS.jsonl in the harness's format,
for `handforce score`, which judges each one with handforce's evaluator: a hot start that
changed an answer would show there, never hidden behind a return code. `--check` reads
score's rows (`score --json`) and fails unless every answer was judged `optimal`.
"""

import argparse
import glob
import json
import os
import statistics
import sys

import numpy as np

from harness import Conic, Qp, count_or_none, finite_y, version


def solve(q, dual_start, repeat):
    """DAQP at its defaults on the QP `q`, started from `dual_start` (None: cold): the last
    of `repeat` solves with the median of their solve times."""
    import daqp

    m = q.G.shape[0]
    args = (np.ascontiguousarray(q.P), q.q, np.ascontiguousarray(q.G), q.h, np.full(m, -1e30),
            np.zeros(m, dtype=np.int32))
    kw = {} if dual_start is None else {"dual_start": dual_start}
    times, setups = [], []
    for _ in range(repeat):
        x, _, flag, info = daqp.solve(*args, **kw)
        times.append(info["solve_time"])
        setups.append(info["setup_time"])
    status = {1: "optimal", 2: "optimal", -1: "infeasible", -4: "max_iterations"}.get(flag, "numerical_error")
    return dict(y=finite_y(x), seconds=statistics.median(times), setup=statistics.median(setups),
                iterations=info["iterations"], raw=str(flag), status=status, lam=np.array(info["lam"], float))


def check(answers_path, scored_path):
    """Fail unless `handforce score` judged every answer of `answers_path` optimal."""
    answers = [json.loads(line) for line in open(answers_path)]
    scored = [json.loads(line) for line in open(scored_path)]
    bad = [r for r in scored if r.get("error") or r.get("status") != "optimal"]
    for r in bad[:5]:
        print(f"hot_start: FAIL {r.get('solver')} {r.get('instance')}: {r.get('error') or r.get('status')}",
              file=sys.stderr)
    if bad or len(scored) != len(answers) or not answers:
        sys.exit(f"hot_start: {len(bad)} of {len(scored)} scored rows not optimal ({len(answers)} answers)")
    print(f"hot_start: all {len(scored)} answers judged optimal", file=sys.stderr)


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--instances", help="folder of consecutive ticks (npz and clarabel-json)")
    ap.add_argument("--out", help="ANSWERS.jsonl to write")
    ap.add_argument("--repeat", type=int, default=5, help="solves per tick and start; median time")
    ap.add_argument("--check", nargs=2, metavar=("ANSWERS", "SCORED"), help="only check score's verdicts")
    args = ap.parse_args(argv)
    if args.check:
        return check(*args.check)
    if not (args.instances and args.out):
        sys.exit("hot_start: --instances and --out are required (or --check ANSWERS SCORED)")
    if args.repeat < 1:
        sys.exit("hot_start: --repeat must be at least 1")
    stems = sorted(p[: -len(".npz")] for p in glob.glob(os.path.join(args.instances, "*.npz")))
    if not stems:
        sys.exit(f"hot_start: {args.instances}: no *.npz exports")
    daqp_version = version("daqp")
    rows, previous = [], None
    for stem in stems:
        q, conic = Qp(stem + ".npz"), Conic(stem + ".clarabel.json")
        if q.digest != conic.digest:
            sys.exit(f"hot_start: {stem}: the .npz and .clarabel.json exports are of different versions")
        if previous is not None and len(previous) != q.G.shape[0]:
            previous = None  # another structure: the chain starts cold again
        cold = solve(q, None, args.repeat)
        hot = solve(q, previous, args.repeat)
        previous = hot["lam"]
        for name, r in (("daqp", cold), ("daqp-hot", hot)):
            rows.append(dict(instance=conic.instance, instance_digest=conic.digest, solver=name, problem="qp",
                             tolerance=None, y=r["y"], solve_seconds=r["seconds"], setup_seconds=r["setup"],
                             iterations=count_or_none(r["iterations"]), status=r["status"], solver_status=r["raw"],
                             time_source="solver"))
    with open(args.out, "w") as out:
        for row in rows:
            out.write(json.dumps(row) + "\n")
    for name in ("daqp", "daqp-hot"):
        mine = [r for r in rows if r["solver"] == name]
        times = sorted(r["solve_seconds"] for r in mine)
        setups = [r["setup_seconds"] for r in mine]
        iters = [r["iterations"] for r in mine if r["iterations"] is not None]
        print(f"hot_start: daqp {daqp_version} {name}: {len(mine)} ticks, solve median {statistics.median(times) * 1e6:.3g} us "
              f"(p95 {times[int(0.95 * (len(times) - 1))] * 1e6:.3g} us), setup median "
              f"{statistics.median(setups) * 1e6:.3g} us, median iterations {statistics.median(iters)}", file=sys.stderr)


if __name__ == "__main__":
    main()
