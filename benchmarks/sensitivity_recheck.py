"""Central differences again, with a step chosen per parameter, for entries of a
``benchmarks/sensitivity.py`` result whose derivative is so small that the first difference sits
at the integration's noise (issue 15, acceptance 1: "step chosen by the test").

    python benchmarks/sensitivity_recheck.py FRICTION NAME=STEP[,STEP...] ... [--file JSON]

For every NAME the two runs at value x (1 +- STEP) from the same held start, per step, as
``sensitivity.py`` does them (same tolerances, same cycles as the file), on 2 worker processes;
the sensitivities are those stored in the file (nothing is recomputed there).  The result goes
into the file under ``cases[FRICTION]["recheck"][NAME]``: each step's central difference and
its relative error against the stored derivative.  A derivative whose difference agrees across
steps, and with the sensitivity, was at the noise before; one that moves with the step is
curvature.
"""
from __future__ import annotations

import argparse
import concurrent.futures as cf
import json
import sys
from pathlib import Path

HERE = Path(__file__).resolve().parent
sys.path.insert(0, str(HERE))
sys.path.insert(0, str(HERE.parent))

from sensitivity import OUTPUTS, _fd_run, perturbed

from engine_model.parameters import load_parameter_set


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("friction")
    ap.add_argument("steps", nargs="+", help="NAME=STEP[,STEP...] (relative steps)")
    ap.add_argument("--file", type=Path, default=HERE / "sensitivity.json")
    ap.add_argument("--workers", type=int, default=2)
    a = ap.parse_args(argv)
    report = json.loads(a.file.read_text())
    case = report["cases"][a.friction]
    cycles = report["cycles"]
    wanted = {}
    for item in a.steps:
        name, _, steps = item.partition("=")
        if name not in case["parameters"]:
            raise SystemExit(f"{name}: not in {a.file} ({a.friction})")
        wanted[name] = [float(s) for s in steps.split(",")]
    # the file's own tolerances (sensitivity.py --rtol/--atol may have set others)
    tol = (report.get("rtol"), report.get("atol"))
    jobs = [(a.friction, cycles, n, sign, h, *tol) for n, hs in wanted.items() for h in hs
            for sign in (+1, -1)]
    fd = {}
    with cf.ProcessPoolExecutor(a.workers) as pool:
        for job, out, _ in pool.map(_fd_run, jobs):
            fd[job[2:5]] = out
    params = load_parameter_set()
    recheck = case.setdefault("recheck", {})
    for n, hs in wanted.items():
        entry = recheck.setdefault(n, {})
        for o in OUTPUTS:
            d = case["parameters"][n][o]["derivative"]
            for h in hs:
                step = perturbed(params, n, +1, h)[1]
                c = (fd[(n, +1, h)][o] - fd[(n, -1, h)][o]) / (2 * step)
                entry.setdefault(o, {})[str(h)] = {"central_difference": c,
                                                   "relative_error": abs(d - c) / abs(c)}
                print(f"[{a.friction}] {n} {o}: sensitivity {d:+.5g}, step {h}: "
                      f"difference {c:+.5g}, error {100 * abs(d - c) / abs(c):.2f} %", flush=True)
    a.file.write_text(json.dumps(report, indent=1, default=float) + "\n")
    return 0


if __name__ == "__main__":
    sys.exit(main())
