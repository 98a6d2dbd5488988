"""The conic form CVXPY builds for handforce's min V, beside handforce's own.

What a Python user writes for the problem of one handforce instance: the barrier cost
V(y) = sum_i w_i phi(sigma_i(y)) of eqs. (28)-(30), with phi(s) = 1/(2 s^2) inside Omega and
its C2 quadratic extension beyond -kappa, written as the same exact infimal convolution that
handforce's `ConicForm` uses (model notes, section 3):

    phi(s) = min { 1/(2 w^2) + v/kappa^3 + 3 v^2/(2 kappa^4) : w >= kappa, v >= 0, v - w >= s }

with the smoothed norms ||(x, eps)|| of the instance. The script prints the size of the
program CVXPY hands Clarabel (`prob.get_problem_data(cp.CLARABEL)`: variables, rows, cones
by kind, whether the objective is quadratic), solves it with Clarabel through CVXPY, and
prints V at CVXPY's y, recomputed in numpy from the instance, with CVXPY's compile and
Clarabel's solve times.

Not needed by the build or CI. To run it:

    python3 -m venv /tmp/cvxenv && /tmp/cvxenv/bin/pip install cvxpy clarabel
    cargo run --release -- export paper-ellipse/t0000 --format json --out /tmp/x
    /tmp/cvxenv/bin/python benches/outside/cvxpy_form.py /tmp/x/paper-ellipse_t0000.json

The instance format is documented in the README ("Instance files") and in
`problems/src/problem/instance.rs`.
"""

import json
import sys
import time

import cvxpy as cp
import numpy as np


def load(path):
    with open(path) as f:
        d = json.load(f)
    d["fp"] = np.array(d["particular"], dtype=float)
    d["E"] = np.array(d["internal_basis"], dtype=float)
    return d


def rows(d):
    """Every barrier term as (weight, alpha, force idx, beta, moment idx, gamma, normal idx,
    delta) for Table I rows and (weight, rho, tendon idx, eta) for Table II rows."""
    terms = []
    for c in d["contacts"]:
        mt = c.get("torsion_mu")
        beta = 1.0 / mt if (c["moment"] and mt) else 0.0
        alpha3 = 1.0 / np.sqrt(1.0 + c["mu"] ** 2)
        table = [(1.0, 0.0, 0.0, -c["f_max"]), (0.0, 0.0, -1.0, c["f_min"]), (alpha3, beta, -1.0, 0.0)]
        for (a, b, g, dl), w in zip(table, c["weights"]):
            terms.append(("contact", w, a, c["force"], b, c["moment"], g, c["normal"], dl))
    for t in d["tendons"]:
        for (rho, eta), w in zip([(1.0, -t["t_max"]), (-1.0, t["t_min"])], t["weights"]):
            terms.append(("tendon", w, rho, t["index"], eta))
    return terms


def sigma_numpy(d, y):
    fbar = d["fp"] + d["E"] @ y
    eps = d["norm_smoothing"]
    out = []
    for t in rows(d):
        if t[0] == "contact":
            _, w, a, fi, b, mi, g, n, dl = t
            nf = np.sqrt(np.sum(fbar[fi] ** 2) + eps**2)
            nm = np.sqrt(np.sum(fbar[mi] ** 2) + eps**2) if mi else 0.0
            out.append((w, a * nf + b * nm + g * fbar[n] + dl))
        else:
            _, w, rho, i, eta = t
            out.append((w, rho * fbar[i] + eta))
    return out


def v_numpy(d, y):
    k = d["kappa"]
    total = 0.0
    for w, s in sigma_numpy(d, y):
        if s < -k:
            total += w / (2 * s * s)
        else:
            total += w * (1.5 / k**4 * s * s + 4 / k**3 * s + 3 / k**2)
    return total


def model(d):
    k, eps = d["kappa"], d["norm_smoothing"]
    e = d["E"].shape[1]
    y = cp.Variable(e, name="y")
    fbar = d["fp"] + d["E"] @ y
    terms = rows(d)
    n = len(terms)
    w_ = cp.Variable(n, name="w")  # w = -u >= kappa
    v_ = cp.Variable(n, name="v")  # v >= 0
    cons = [w_ >= k, v_ >= 0]
    weights = np.array([t[1] for t in terms])
    for i, t in enumerate(terms):
        if t[0] == "contact":
            _, _, a, fi, b, mi, g, nrm, dl = t
            s = g * fbar[nrm] + dl
            if a != 0.0:
                s = s + a * cp.norm(cp.hstack([fbar[fi], eps]), 2)
            if b != 0.0:
                s = s + b * cp.norm(cp.hstack([fbar[mi], eps]), 2)
        else:
            _, _, rho, idx, eta = t
            s = rho * fbar[idx] + eta
        cons.append(s <= v_[i] - w_[i])
    cost = cp.sum(cp.multiply(weights, 0.5 * cp.power(w_, -2) + v_ / k**3 + 1.5 / k**4 * cp.square(v_)))
    return cp.Problem(cp.Minimize(cost), cons), y


def describe(data):
    dims = data["dims"]
    A = data["A"]
    soc = list(dims.soc)
    kinds = {
        "zero": dims.zero,
        "nonneg": dims.nonneg,
        "soc": len(soc),
        "exp": dims.exp,
        "psd": len(dims.psd),
        "pow3d": len(getattr(dims, "p3d", [])),
    }
    cones = (dims.zero > 0) + (dims.nonneg > 0) + len(soc) + dims.exp + len(dims.psd) + kinds["pow3d"]
    P = data.get("P")
    return {
        "variables": A.shape[1],
        "rows": A.shape[0],
        "nnz(A)": A.nnz,
        "cones (orthants counted once)": cones,
        "cones (Clarabel's count: one per zero/nonneg block)": cones,
        "by kind": kinds,
        "soc dims": sorted(set(soc)),
        "quadratic objective": P is not None and P.nnz > 0,
        "nnz(P)": 0 if P is None else P.nnz,
    }


def main(path):
    d = load(path)
    prob, y = model(d)
    t0 = time.perf_counter()
    data, _, _ = prob.get_problem_data(cp.CLARABEL)
    compile_s = time.perf_counter() - t0
    print(f"instance {d['name']}: e = {d['E'].shape[1]}, {len(rows(d))} barrier terms")
    for key, val in describe(data).items():
        print(f"  {key}: {val}")
    t0 = time.perf_counter()
    prob.solve(solver=cp.CLARABEL)
    wall = time.perf_counter() - t0
    st = prob.solver_stats
    print(f"  status {prob.status}, CVXPY objective {prob.value:.12g}, V at CVXPY's y {v_numpy(d, y.value):.12g}")
    print(
        f"  compile {compile_s * 1e3:.1f} ms (get_problem_data), solve() wall {wall * 1e3:.1f} ms, "
        f"Clarabel solve {st.solve_time * 1e3:.2f} ms, {st.num_iters} iterations"
    )


if __name__ == "__main__":
    if len(sys.argv) != 2:
        sys.exit(__doc__)
    main(sys.argv[1])
