#!/usr/bin/env bash
# The published report with the field's solvers: export the overview instances, run the
# outside harness in its own virtual environment, then the main job with the answers.
#
#   benches/outside/run.sh                 # writes reports/ (the committed report)
#   benches/outside/run.sh --smoke DIR     # a few instances, harness + score only (CI)
#
# It also runs DAQP cold and hot-started on the first 300 paper-ellipse ticks
# (hot_start.py; reports/daqp-hot-start.jsonl, 3 ticks in the smoke run).
#
# Needs python3 (3.11 here) with venv and pip reaching PyPI, and cargo; the `osqp` feature
# needs cmake. The venv is benches/outside/.venv (re-used; delete it to start afresh).
# Exit codes: 0 done; 3 the outside solvers could not be installed (no python3, no venv, or
# pip failed: a network problem, not a harness bug); anything else a real failure.
set -euo pipefail
cd "$(dirname "${BASH_SOURCE[0]}")/../.."

HERE=benches/outside
VENV=$HERE/.venv
PYTHON=${PYTHON:-python3}
SMOKE=""
if [[ ${1:-} == --smoke ]]; then
    SMOKE=${2:?--smoke needs a folder}
fi

setup_venv() {
    if ! command -v "$PYTHON" >/dev/null 2>&1; then
        echo "outside: $PYTHON not found: the outside solvers cannot run here" >&2
        return 3
    fi
    if [[ ! -x $VENV/bin/python ]]; then
        "$PYTHON" -m venv "$VENV" || { echo "outside: $PYTHON -m venv failed" >&2; rm -rf "$VENV"; return 3; }
    fi
    "$VENV/bin/python" -m pip install --quiet --disable-pip-version-check -r "$HERE/requirements.txt" </dev/null ||
        { echo "outside: pip could not install $HERE/requirements.txt" >&2; return 3; }
}

# The overview instances: every 3rd of the first 24 of sphere3, finger and paper-ellipse (the
# main job thins paper-ellipse to every 3rd; the sweep covers the first 30), and the first 2
# ticks of each scale set (the main job benchmarks the first 6).
instances() {
    local out=() k
    for k in $(seq 0 3 21); do
        out+=("sphere3/$(printf %03d "$k")" "finger/$(printf %03d "$k")" "paper-ellipse/t$(printf %04d "$k")")
    done
    for s in scale-f2 scale-f3 scale-f4 scale-f6 scale-f8 scale-f10; do
        out+=("$s/t0000" "$s/t0001")
    done
    if [[ -n $SMOKE ]]; then
        out=(sphere3/000 finger/000 paper-ellipse/t0000)
    fi
    local IFS=,
    echo "${out[*]}"
}

t0=$SECONDS
setup_venv
if [[ -n $SMOKE ]]; then
    # the debug binary CI's test steps already made: no second compile of the crate
    [[ -x target/debug/handforce ]] || cargo build --quiet
    BIN=target/debug/handforce
else
    cargo build --release --quiet --features osqp
    BIN=target/release/handforce
fi
DIR=${SMOKE:-target/outside}
rm -rf "$DIR/instances"
list=$(instances)
for format in json clarabel-json qp; do
    "$BIN" export "$list" --format "$format" --out "$DIR/instances" >/dev/null
done
# DAQP cold and hot-started along the first ticks of the motion (hot_start.py), judged by score
hot_start() {
    local ticks=$1 out=$2
    rm -rf "$DIR/ticks"
    for format in clarabel-json qp; do
        "$BIN" export paper-ellipse --limit "$ticks" --format "$format" --out "$DIR/ticks" >/dev/null
    done
    "$VENV/bin/python" "$HERE/hot_start.py" --instances "$DIR/ticks" --out "$out" --repeat "$3"
    "$BIN" score "$out" --sets paper-ellipse --json >"$DIR/hot-scored.jsonl"
    "$VENV/bin/python" "$HERE/hot_start.py" --check "$out" "$DIR/hot-scored.jsonl"
}
if [[ -n $SMOKE ]]; then
    hot_start 3 "$DIR/hot-answers.jsonl" 1
    "$VENV/bin/python" "$HERE/harness.py" --instances "$DIR/instances" --out "$DIR/answers.jsonl" --repeat 1
    "$BIN" score "$DIR/answers.jsonl" --sets "$list" --json >"$DIR/scored.jsonl"
    # every solver that installed answered every instance, and the answers were judged
    "$VENV/bin/python" "$HERE/check_smoke.py" "$DIR/answers.jsonl" "$DIR/scored.jsonl"
    echo "outside: smoke test passed in $((SECONDS - t0)) s"
    exit 0
fi
"$VENV/bin/python" "$HERE/harness.py" --instances "$DIR/instances" --out reports/outside-answers.jsonl --repeat 3
echo "outside: harness done after $((SECONDS - t0)) s"
hot_start 300 reports/daqp-hot-start.jsonl 5
cargo run --release --quiet --features osqp -- report --external reports/outside-answers.jsonl \
    --hot-start reports/daqp-hot-start.jsonl --out reports
echo "outside: report written to reports/ in $((SECONDS - t0)) s"
