"""The field's solvers on handforce's exported instances; writes the ANSWERS.jsonl that
`handforce score` and `handforce report --external` take, and a manifest beside it.

Usage (README.md here; `run.sh` makes the virtual environment and runs everything):

    python harness.py --instances DIR --out ANSWERS.jsonl [--repeat 3] [--solvers a,b] [--levels default,low,mid,high]

DIR holds, per instance, the three exports of `handforce export` with the same stem:
`<stem>.json` (the instance), `<stem>.clarabel.json` (the exact conic form of min V, with
the `handforce` metadata key naming the instance and the indices of y) and `<stem>.npz`
(osqp-qp's polyhedral QP, qpsolvers' `Problem.save` container).

Every answer line carries `problem` ("min-v" or "qp"), `tolerance` (null at the solver's
defaults, else 1e-3 / 1e-6 / 1e-9), `solve_seconds` (median of the repeats) and
`time_source` ("solver": the solver's own reported solve time, setup apart; "wall": a
perf_counter around the call, for solvers that report no time, and for CVXPY end to end,
which is timed whole on purpose). The manifest (`<out stem>.manifest.json`) lists every
solver: package, version, problem, time source, the settings of each level, and whether it
ran, did not install, or cannot take the form (with the reason). Nothing is dropped silently.
"""

import argparse
import glob
import importlib
import importlib.metadata
import json
import math
import os
import statistics
import sys
import time
import traceback

import numpy as np
import scipy.sparse as sp

HERE = os.path.dirname(os.path.abspath(__file__))
sys.path.insert(0, HERE)

# qpbenchmark's accuracy levels
LEVELS = {"default": None, "low": 1e-3, "mid": 1e-6, "high": 1e-9}
# generous caps: a solver stopped by them is a failure, charged at the time limit in the report
TIME_LIMIT = 1.0
MAX_ITER_FIRST_ORDER = 100_000


# ------------------------------------------------------------------ data


def csc(d):
    return sp.csc_matrix((np.array(d["nzval"], float), np.array(d["rowval"], int), np.array(d["colptr"], int)),
                         shape=(d["m"], d["n"]))


class Conic:
    """The exact conic form of min V from a clarabel-json export: min 1/2 x'Px + q'x,
    b - Ax in K (Clarabel's convention), cones in file order, and the indices of y."""

    def __init__(self, path):
        with open(path) as f:
            d = json.load(f)
        meta = d["handforce"]
        self.instance = meta["instance"]
        # the digest of the instance this form was built from; every answer carries it, so that
        # `handforce score` can tell an answer to an older version of the instance
        self.digest = meta.get("instance_digest")
        self.y_indices = np.array(meta["y_indices"], int)
        self.P, self.A = csc(d["P"]), csc(d["A"])
        self.q, self.b = np.array(d["q"], float), np.array(d["b"], float)
        self.cones = [(kind, dim) for c in d["cones"] for kind, dim in c.items()]
        rows = {"ZeroConeT": [], "NonnegativeConeT": [], "SecondOrderConeT": []}
        self.soc = []
        at = 0
        for kind, dim in self.cones:
            if kind not in rows:
                raise ValueError(f"{path}: cone {kind} is not one the harness maps")
            rows[kind].extend(range(at, at + dim))
            if kind == "SecondOrderConeT":
                self.soc.append(dim)
            at += dim
        self.zero, self.nonneg, self.socrows = rows["ZeroConeT"], rows["NonnegativeConeT"], rows["SecondOrderConeT"]
        A = self.A.tocsr()
        # ECOS / QOCO: equalities apart, then the orthant rows and the cones in order
        self.Aeq, self.beq = A[self.zero].tocsc(), self.b[self.zero]
        order = self.nonneg + self.socrows
        self.G, self.h = A[order].tocsc(), self.b[order]
        # SCS: zero, nonnegative, second-order rows in that order
        scs_order = self.zero + order
        self.A_scs, self.b_scs = A[scs_order].tocsc(), self.b[scs_order]

    def y(self, x):
        return [float(v) if math.isfinite(v) else None for v in np.asarray(x)[self.y_indices]]


class Qp:
    """osqp-qp's polyhedral QP from a qp export: min 1/2 y'Py + q'y s.t. Gy <= h."""

    def __init__(self, path):
        import qpsolvers

        z = np.load(path, allow_pickle=False)
        self.instance = str(z["instance"])
        self.digest = str(z["instance_digest"]) if "instance_digest" in z.files else None
        self.problem = qpsolvers.Problem.load(path)
        self.P, self.q, self.G, self.h = self.problem.P, self.problem.q, self.problem.G, self.problem.h


def count_or_none(n):
    """An iteration count as the answers file takes it: a nonnegative integer, else None
    (HiGHS reports -1 when its solve failed)."""
    try:
        n = int(n)
    except (TypeError, ValueError):
        return None
    return n if n >= 0 else None


def finite_y(x):
    return [float(v) if math.isfinite(v) else None for v in np.asarray(x, float)]


# ------------------------------------------------------------------ solvers
#
# Each solver is one function (data, tol) -> dict(y, seconds, iterations, status, raw) and
# one row of SOLVERS: name, problem, package, time source, settings per level (the table
# of the README). `tol` is None at defaults.


def status_of(raw, ok, iters=(), infeasible=()):
    """Map a solver's status text to handforce's claim."""
    s = str(raw).lower()
    # limits first: SCS says "solved (inaccurate - reached time_limit_secs)"
    if any(k.lower() in s for k in iters):
        return "max_iterations"
    if any(k.lower() in s for k in infeasible):
        return "infeasible"
    if any(k.lower() in s for k in ok):
        return "optimal"
    return "numerical_error"


def clarabel_settings(tol):
    import clarabel

    s = clarabel.DefaultSettings()
    s.verbose = False
    s.time_limit = TIME_LIMIT
    if tol is not None:
        s.tol_gap_abs = s.tol_gap_rel = s.tol_feas = tol
    return s


def clarabel_cones(cones):
    import clarabel

    return [getattr(clarabel, kind)(dim) for kind, dim in cones]


def run_clarabel_conic(c, tol):
    import clarabel

    solver = clarabel.DefaultSolver(c.P, c.q, c.A, c.b, clarabel_cones(c.cones), clarabel_settings(tol))
    r = solver.solve()
    return dict(y=c.y(r.x), seconds=r.solve_time, iterations=r.iterations, raw=str(r.status),
                status=status_of(r.status, ["Solved"], ["MaxIter", "MaxTime"], ["Infeasible"]))


def run_ecos(c, tol):
    import ecos

    kw = dict(verbose=False)
    if tol is not None:
        kw.update(abstol=tol, reltol=tol, feastol=tol)
    dims = {"l": len(c.nonneg), "q": c.soc}
    if len(c.zero):
        r = ecos.solve(c.q, c.G, c.h, dims, c.Aeq, c.beq, **kw)
    else:
        r = ecos.solve(c.q, c.G, c.h, dims, **kw)
    info = r["info"]
    return dict(y=c.y(r["x"]), seconds=info["timing"]["tsolve"], iterations=info["iter"], raw=info["infostring"],
                status=status_of(info["infostring"], ["Optimal solution found", "Close to optimal"],
                                 ["Maximum number of iterations"], ["infeasib"]))


def run_scs(c, tol):
    import scs

    kw = dict(verbose=False, time_limit_secs=TIME_LIMIT, max_iters=MAX_ITER_FIRST_ORDER)
    if tol is not None:
        kw.update(eps_abs=tol, eps_rel=tol)
    data = dict(P=c.P if c.P.nnz else None, A=c.A_scs, b=c.b_scs, c=c.q)
    data = {k: v for k, v in data.items() if v is not None}
    cone = dict(z=len(c.zero), l=len(c.nonneg), q=c.soc)
    solver = scs.SCS(data, cone, **kw)
    r = solver.solve()
    info = r["info"]
    return dict(y=c.y(r["x"]), seconds=info["solve_time"] / 1e3, iterations=info["iter"], raw=info["status"],
                status=status_of(info["status"], ["solved"], ["reached"], ["infeasible"]))


def run_qoco(c, tol):
    import qoco

    kw = dict(verbose=False)
    if tol is not None:
        kw.update(abstol=tol, reltol=tol)
    solver = qoco.QOCO()
    n, m, p = c.A.shape[1], c.G.shape[0], c.Aeq.shape[0]
    solver.setup(n, m, p, c.P if c.P.nnz else None, c.q, c.Aeq if p else None, c.beq if p else None, c.G, c.h,
                 len(c.nonneg), len(c.soc), np.array(c.soc, int), **kw)
    r = solver.solve()
    return dict(y=c.y(r.x), seconds=r.solve_time_sec, iterations=r.iters, raw=str(r.status),
                status=status_of(r.status, ["QOCO_SOLVED"], ["MAX_ITER"], ["INFEAS"]))


def run_cvxpy(path, tol):
    """CVXPY + Clarabel end to end from the instance JSON: model build, canonicalisation and
    solve, timed whole (the route a Python user takes)."""
    import cvxpy as cp
    from cvxpy_form import load, model

    t0 = time.perf_counter()
    d = load(path)
    prob, y = model(d)
    kw = dict(time_limit=TIME_LIMIT)
    if tol is not None:
        kw.update(tol_gap_abs=tol, tol_gap_rel=tol, tol_feas=tol)
    prob.solve(solver=cp.CLARABEL, **kw)
    seconds = time.perf_counter() - t0
    ok = prob.status in ("optimal", "optimal_inaccurate")
    return dict(y=finite_y(y.value) if y.value is not None else [None] * d["E"].shape[1], seconds=seconds,
                iterations=prob.solver_stats.num_iters, raw=prob.status,
                status="optimal" if ok else status_of(prob.status, [], ["iteration"], ["infeasible"]))


def run_clarabel_qp(q, tol):
    import clarabel

    m = q.G.shape[0]
    solver = clarabel.DefaultSolver(sp.triu(sp.csc_matrix(q.P), format="csc"), q.q, sp.csc_matrix(q.G), q.h,
                                    [clarabel.NonnegativeConeT(m)], clarabel_settings(tol))
    r = solver.solve()
    return dict(y=finite_y(r.x), seconds=r.solve_time, iterations=r.iterations, raw=str(r.status),
                status=status_of(r.status, ["Solved"], ["MaxIter", "MaxTime"], ["Infeasible"]))


def run_piqp(q, tol):
    import piqp

    solver = piqp.DenseSolver()
    solver.settings.verbose = False
    solver.settings.compute_timings = True
    if tol is not None:
        solver.settings.eps_abs = solver.settings.eps_rel = tol
    solver.setup(q.P, q.q, G=q.G, h_u=q.h)
    raw = solver.solve()
    info = solver.result.info
    return dict(y=finite_y(solver.result.x), seconds=info.solve_time, iterations=info.iter, raw=str(raw),
                status=status_of(raw, ["PIQP_SOLVED"], ["MAX_ITER"], ["INFEASIBLE"]))


def run_proxqp(q, tol):
    from proxsuite import proxqp

    n, m = q.P.shape[0], q.G.shape[0]
    solver = proxqp.dense.QP(n, 0, m)
    solver.settings.verbose = False
    solver.settings.compute_timings = True
    if tol is not None:
        solver.settings.eps_abs, solver.settings.eps_rel = tol, 0.0
    solver.init(q.P, q.q, None, None, q.G, np.full(m, -1e20), q.h)
    solver.solve()
    info = solver.results.info
    return dict(y=finite_y(solver.results.x), seconds=info.solve_time * 1e-6, iterations=info.iter,
                raw=str(info.status),
                status=status_of(info.status, ["PROXQP_SOLVED"], ["MAX_ITER"], ["INFEASIBLE"]))


def run_daqp(q, tol):
    import daqp

    m = q.G.shape[0]
    kw = {}
    if tol is not None:
        kw.update(primal_tol=tol)
    x, fval, flag, info = daqp.solve(np.ascontiguousarray(q.P), q.q, np.ascontiguousarray(q.G), q.h,
                                     np.full(m, -1e30), np.zeros(m, dtype=np.int32), **kw)
    # exitflag 1 optimal, 2 soft optimal; -1 infeasible; -2 cycling; -3 unbounded; -4 iteration limit
    status = {1: "optimal", 2: "optimal", -1: "infeasible", -4: "max_iterations"}.get(flag, "numerical_error")
    return dict(y=finite_y(x), seconds=info["solve_time"], iterations=info["iterations"], raw=str(flag),
                status=status)


def run_quadprog(q, tol):
    import quadprog

    # quadprog: min 1/2 x'Gx - a'x s.t. C'x >= b; no tolerance setting, wall-clock timed
    t0 = time.perf_counter()
    try:
        x, *_, iters, _, _ = quadprog.solve_qp(q.P, -q.q, -q.G.T, -q.h, 0)
        iterations = int(iters[0])
        status = "optimal"
    except ValueError as e:
        x, iterations, status = np.full(q.P.shape[0], np.nan), 0, (
            "infeasible" if "constraints are inconsistent" in str(e) else "numerical_error")
    return dict(y=finite_y(x), seconds=time.perf_counter() - t0, iterations=iterations, raw=status, status=status)


def run_osqp(q, tol):
    import osqp

    m = q.G.shape[0]
    kw = dict(verbose=False, time_limit=TIME_LIMIT)
    if tol is not None:
        kw.update(eps_abs=tol, eps_rel=tol, polishing=True, max_iter=MAX_ITER_FIRST_ORDER)
    solver = osqp.OSQP()
    solver.setup(sp.triu(sp.csc_matrix(q.P), format="csc"), q.q, sp.csc_matrix(q.G), np.full(m, -np.inf), q.h, **kw)
    r = solver.solve()
    return dict(y=finite_y(r.x), seconds=r.info.solve_time, iterations=r.info.iter, raw=r.info.status,
                status=status_of(r.info.status, ["solved"], ["maximum iterations", "time limit"], ["infeasible"]))


def run_highs(q, tol):
    import highspy

    n, m = q.P.shape[0], q.G.shape[0]
    h = highspy.Highs()
    h.setOptionValue("output_flag", False)
    h.setOptionValue("time_limit", TIME_LIMIT)
    if tol is not None:
        h.setOptionValue("primal_feasibility_tolerance", max(tol, 1e-10))
        h.setOptionValue("dual_feasibility_tolerance", max(tol, 1e-10))
        # HiGHS's QP solver adds qp_regularization_value (default 1e-7) to the Hessian, which
        # moves J by ~1e-8 (measured on finger/000: -4.0136793023 against -4.0136793229 with
        # it at 1e-10, quadprog's value): keep it well below the asked accuracy
        h.setOptionValue("qp_regularization_value", min(1e-7, tol / 100))
    inf = highspy.kHighsInf
    G = sp.csc_matrix(q.G)
    lp = highspy.HighsLp()
    lp.num_col_, lp.num_row_ = n, m
    lp.col_cost_ = q.q
    lp.col_lower_, lp.col_upper_ = np.full(n, -inf), np.full(n, inf)
    lp.row_lower_, lp.row_upper_ = np.full(m, -inf), q.h
    lp.a_matrix_.format_ = highspy.MatrixFormat.kColwise
    lp.a_matrix_.start_, lp.a_matrix_.index_, lp.a_matrix_.value_ = G.indptr, G.indices, G.data
    hess = highspy.HighsHessian()
    P = sp.tril(sp.csc_matrix(q.P), format="csc")  # HiGHS takes the lower triangle, column-wise
    hess.dim_ = n
    hess.format_ = highspy.HessianFormat.kTriangular
    hess.start_, hess.index_, hess.value_ = P.indptr, P.indices, P.data
    model = highspy.HighsModel()
    model.lp_, model.hessian_ = lp, hess
    h.passModel(model)
    t0 = h.getRunTime()
    h.run()
    seconds = h.getRunTime() - t0
    raw = h.modelStatusToString(h.getModelStatus())
    x = np.array(h.getSolution().col_value, float)
    return dict(y=finite_y(x), seconds=seconds, iterations=h.getInfo().qp_iteration_count, raw=raw,
                status=status_of(raw, ["Optimal"], ["limit"], ["Infeasible"]))


def lvl(fmt):
    """Settings text of the three matched levels from one template."""
    return {k: fmt.format(t=f"{v:.0e}") for k, v in LEVELS.items() if v is not None}


# name, problem, package, function, input, time source, defaults text, matched-levels template
SOLVERS = [
    ("clarabel", "min-v", "clarabel", run_clarabel_conic, "conic", "solver",
     "Clarabel defaults (gap 1e-8, feas 1e-8), equilibration on", "tol_gap_abs = tol_gap_rel = tol_feas = {t}"),
    ("ecos", "min-v", "ecos", run_ecos, "conic", "solver",
     "ECOS defaults (abstol 1e-8, reltol 1e-8, feastol 1e-8)", "abstol = reltol = feastol = {t}"),
    ("scs", "min-v", "scs", run_scs, "conic", "solver",
     "SCS defaults (eps_abs = eps_rel = 1e-4), acceleration and scaling on", "eps_abs = eps_rel = {t}"),
    ("qoco", "min-v", "qoco", run_qoco, "conic", "solver",
     "QOCO defaults (abstol 1e-7, reltol 1e-7), Ruiz equilibration", "abstol = reltol = {t}"),
    ("cvxpy+clarabel", "min-v", "cvxpy", run_cvxpy, "instance", "wall",
     "CVXPY 1.x model of the infimal convolution (cvxpy_form.py), Clarabel defaults",
     "Clarabel tol_gap_abs = tol_gap_rel = tol_feas = {t}"),
    ("piqp", "qp", "piqp", run_piqp, "qp", "solver", "PIQP defaults (eps_abs 1e-8, eps_rel 1e-9), dense",
     "eps_abs = eps_rel = {t}"),
    ("proxqp", "qp", "proxsuite", run_proxqp, "qp", "solver", "ProxQP defaults (eps_abs 1e-5, eps_rel 0), dense",
     "eps_abs = {t}, eps_rel = 0"),
    ("daqp", "qp", "daqp", run_daqp, "qp", "solver", "DAQP defaults (primal_tol 1e-6, dual_tol 1e-12)",
     "primal_tol = {t}"),
    ("quadprog", "qp", "quadprog", run_quadprog, "qp", "wall",
     "quadprog (Goldfarb-Idnani, dense; no tolerance setting)", "no tolerance setting: the same run at every level"),
    ("osqp", "qp", "osqp", run_osqp, "qp", "solver",
     "OSQP 1.x defaults (eps_abs = eps_rel = 1e-3, max_iter 4000, no polishing)",
     "eps_abs = eps_rel = {t}, polishing on, max_iter 1e5"),
    ("highs", "qp", "highspy", run_highs, "qp", "solver",
     "HiGHS QP defaults (feasibility tolerances 1e-7, Hessian regularisation 1e-7)",
     "primal/dual_feasibility_tolerance = {t} (1e-10 floor), qp_regularization_value = {t} / 100"),
    ("clarabel-qp", "qp", "clarabel", run_clarabel_qp, "qp", "solver",
     "Clarabel defaults on the polyhedral QP (one nonnegative cone)", "tol_gap_abs = tol_gap_rel = tol_feas = {t}"),
]

# solvers the issue names that have no usable Python wheel here; listed, never dropped
NOT_RUN = [
    ("hpipm", "qp", "hpipm_python", "no wheel on PyPI for Python 3.11 (hpipm's Python interface builds from source)"),
]


# ------------------------------------------------------------------ driver


def version(package):
    try:
        return importlib.metadata.version(package)
    except importlib.metadata.PackageNotFoundError:
        return None


def availability(name, package):
    """None when the solver's package imports, else why not."""
    module = {"highspy": "highspy", "proxsuite": "proxsuite", "cvxpy": "cvxpy"}.get(package, package)
    try:
        importlib.import_module(module)
        if package == "cvxpy":
            import cvxpy

            if "CLARABEL" not in cvxpy.installed_solvers():
                return "cvxpy installed without its Clarabel interface"
        return None
    except Exception as e:  # an ImportError or a broken wheel: say which
        return f"does not import: {type(e).__name__}: {e}"


def stems(directory):
    out = []
    for path in sorted(glob.glob(os.path.join(directory, "*.clarabel.json"))):
        stem = path[: -len(".clarabel.json")]
        out.append(stem)
    return out


# as handforce's bench: a solve slower than this is timed once
REPEAT_BELOW_SECONDS = 0.01
# CVXPY end to end is timed once (its model build dominates) and at two levels only
LEVELS_OF = {"cvxpy+clarabel": ("default", "high")}
REPEAT_OF = {"cvxpy+clarabel": 1}


def load_input(source, stem):
    """The data a solver of input kind `source` takes, and the instance's conic export."""
    conic = Conic(stem + ".clarabel.json")
    data = {"conic": lambda: conic, "instance": lambda: stem + ".json", "qp": lambda: Qp(stem + ".npz")}[source]()
    if isinstance(data, Qp) and data.digest != conic.digest:
        raise ValueError(f"{stem}: the .npz and .clarabel.json exports are of different versions of the instance "
                         f"({data.digest} and {conic.digest}): export them again together")
    return conic, data


def warm_up(fn, source, stem):
    """One untimed solve: the first call of a wheel pays for lazy loading and allocation."""
    try:
        fn(load_input(source, stem)[1], None)
    except Exception:
        pass  # the timed runs will report it


def median_run(fn, data, tol, repeat):
    runs = [fn(data, tol)]
    if runs[0]["seconds"] is not None and runs[0]["seconds"] < REPEAT_BELOW_SECONDS:
        runs += [fn(data, tol) for _ in range(repeat - 1)]
    first = runs[0]
    first["seconds"] = statistics.median(r["seconds"] for r in runs)
    return first


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--instances", required=True, help="folder of exports (json, clarabel-json, qp)")
    ap.add_argument("--out", required=True, help="ANSWERS.jsonl to write")
    ap.add_argument("--repeat", type=int, default=3, help="solves per (solver, instance, level); median time")
    ap.add_argument("--solvers", default="all", help="comma-separated names, or all")
    ap.add_argument("--levels", default="default,low,mid,high")
    args = ap.parse_args(argv)
    levels = [x.strip() for x in args.levels.split(",")]
    unknown = [x for x in levels if x not in LEVELS]
    if unknown:
        sys.exit(f"harness: unknown level {unknown[0]!r} (one of {', '.join(LEVELS)})")
    chosen = SOLVERS if args.solvers == "all" else [s for s in SOLVERS if s[0] in args.solvers.split(",")]
    instance_stems = stems(args.instances)
    if not instance_stems:
        sys.exit(f"harness: {args.instances}: no *.clarabel.json exports")
    manifest = {"levels": {k: v for k, v in LEVELS.items() if k in levels}, "repeat": args.repeat,
                "time_limit_seconds": TIME_LIMIT, "python": sys.version.split()[0],
                "numpy": version("numpy"), "qpsolvers": version("qpsolvers"), "instances": len(instance_stems),
                "solvers": []}
    for name, problem, package, reason in NOT_RUN:
        manifest["solvers"].append(dict(name=name, problem=problem, package=package, version=None, state="not run",
                                        reason=reason))
    lines = 0
    with open(args.out + ".tmp", "w") as out:
        for name, problem, package, fn, source, time_source, defaults, template in chosen:
            row = dict(name=name, problem=problem, package=package, version=version(package),
                       time_source=time_source, settings=dict(default=defaults, **lvl(template)),
                       levels=[x for x in levels if x in LEVELS_OF.get(name, LEVELS)],
                       repeat=REPEAT_OF.get(name, args.repeat))
            why = availability(name, package)
            if why is not None:
                row.update(state="not installed", reason=why)
                manifest["solvers"].append(row)
                print(f"harness: {name}: {why}", file=sys.stderr)
                continue
            failures = []
            t_solver = time.perf_counter()
            warm_up(fn, source, instance_stems[0])
            for stem in instance_stems:
                try:
                    conic, data = load_input(source, stem)
                except Exception as e:
                    failures.append(f"{os.path.basename(stem)}: cannot read the export: {e}")
                    continue
                for level in [x for x in levels if x in LEVELS_OF.get(name, LEVELS)]:
                    tol = LEVELS[level]
                    try:
                        r = median_run(fn, data, tol, REPEAT_OF.get(name, args.repeat))
                    except Exception as e:
                        # the solver refused the data or crashed: an answer with no point
                        failures.append(f"{conic.instance} ({level}): {type(e).__name__}: {e}")
                        r = dict(y=[None] * len(conic.y_indices), seconds=None, iterations=None,
                                 status="numerical_error", raw=f"exception: {e}")
                    answer = dict(instance=conic.instance, instance_digest=conic.digest,
                                  solver=name, problem=problem, tolerance=tol,
                                  y=r["y"], solve_seconds=r["seconds"], iterations=count_or_none(r["iterations"]),
                                  status=r["status"], solver_status=r["raw"], time_source=time_source)
                    out.write(json.dumps(answer) + "\n")
                    lines += 1
            row.update(state="ran", wall_seconds=round(time.perf_counter() - t_solver, 2),
                       exceptions=len(failures), first_exceptions=failures[:3])
            if failures and len(failures) == len(instance_stems) * len(row["levels"]):
                row.update(state="cannot take the form", reason=failures[0])
            manifest["solvers"].append(row)
            print(f"harness: {name} {row['version']}: {row['state']} in {row.get('wall_seconds')} s"
                  f"{f', {len(failures)} exceptions' if failures else ''}", file=sys.stderr)
    os.replace(args.out + ".tmp", args.out)
    manifest_path = manifest_path_of(args.out)
    with open(manifest_path, "w") as f:
        json.dump(manifest, f, indent=1)
    print(f"harness: {lines} answers to {args.out}, manifest {manifest_path}", file=sys.stderr)


def manifest_path_of(answers):
    base = answers[: -len(".jsonl")] if answers.endswith(".jsonl") else answers
    return base + ".manifest.json"


if __name__ == "__main__":
    try:
        main()
    except SystemExit:
        raise
    except Exception:
        traceback.print_exc()
        sys.exit(1)
