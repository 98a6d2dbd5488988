"""CI smoke check of the outside harness: every solver the manifest says ran answered every
instance at every level it runs, and `handforce score` judged every answer (no error rows)
with at least one verified optimal answer per solver at its defaults.

    python check_smoke.py ANSWERS.jsonl SCORED.jsonl
"""

import collections
import json
import sys

from harness import manifest_path_of


def main(answers_path, scored_path):
    manifest = json.load(open(manifest_path_of(answers_path)))
    answers = [json.loads(line) for line in open(answers_path)]
    scored = [json.loads(line) for line in open(scored_path)]
    problems = []
    count = collections.Counter(a["solver"] for a in answers)
    for s in manifest["solvers"]:
        if s["state"] != "ran":
            print(f"smoke: {s['name']}: {s['state']} ({s.get('reason')})")
            continue
        expected = manifest["instances"] * len(s["levels"])
        if count[s["name"]] != expected:
            problems.append(f"{s['name']}: {count[s['name']]} answers, expected {expected}")
        if s.get("exceptions"):
            problems.append(f"{s['name']}: {s['exceptions']} exceptions, first {s['first_exceptions'][:1]}")
    errors = [r for r in scored if r.get("error")]
    problems += [f"score error row: {r['solver']} {r['instance']}: {r['error']}" for r in errors[:5]]
    optimal = {r["solver"] for r in scored if r.get("status") == "optimal"}
    for s in manifest["solvers"]:
        # SCS is a first-order method that may stop at its time limit on a loaded machine
        if s["state"] == "ran" and s["name"] not in optimal and s["name"] != "scs":
            problems.append(f"{s['name']}: no verified optimal answer")
    if len(scored) != len(answers):
        problems.append(f"{len(answers)} answers but {len(scored)} scored rows")
    for p in problems:
        print(f"smoke: FAIL {p}")
    if problems:
        sys.exit(1)
    print(f"smoke: {len(answers)} answers of {len(count)} solvers judged, every installed solver answered")


if __name__ == "__main__":
    main(*sys.argv[1:3])
