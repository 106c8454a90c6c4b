"""How fast is a closed-loop evaluation? Paper-style loop vs the numpy and numba backends.

Run: ``python benchmarks/sim_speed.py`` (a few minutes on 2 cores). Prints, for N = 10, 50,
100 candidates on dc_motor, auv and cstr (cstr has 10,000 steps), evaluations per second of

- (a) ``paper``: the per-candidate loop of the paper's reference implementation, written
  here as the baseline: one candidate at a time, numpy scalar arithmetic per time step,
  the plant's ``f`` called with 1-D state arrays, the response recorded in lists and the
  metrics computed afterwards (same conventions as metatune, case-studies.md section A);
  it does not depend on N, so it is time-boxed: one candidate, best of three runs;
- (b) ``numpy``: metatune's numpy batch backend;
- (c) ``numba``: metatune's numba backend, warm (compile excluded);

with the ratios to the paper loop; then the numba first-call time in a fresh subprocess
with a warm kernel cache, and the peak memory of N = 1000 on cstr for both backends, each in
its own subprocess. ``--quick`` shortens everything (a smoke run).
"""

from __future__ import annotations

import argparse
import json
import os
import platform
import subprocess
import sys
import textwrap
import time

import numpy as np

import metatune
from metatune import config
from metatune.sim import evaluate, signal_metrics
from metatune.sim._setup import Setup

CASES = ("dc_motor", "auv", "cstr")
SIZES = (10, 50, 100)
#: Fresh processes timed for the first call (the median is reported).
FRESH_PROCESSES = 5


def paper_evaluate(case: metatune.Case, plant: metatune.Plant, gains: np.ndarray) -> list:
    """The paper-style baseline: candidates one by one, a Python loop over time each."""
    s = Setup.of(case, plant)
    f, p = plant.dynamics, s.params
    out = []
    for kp, ki, kd in gains:
        x = s.x0.copy()
        integral = 0.0
        e_prev = s.reference - x[s.output]
        ys, us = [], []
        diverged = False
        for k in range(s.n_steps):
            t = k * s.dt
            e = s.reference - x[s.output]
            integral += e * s.dt
            d = (e - e_prev) / s.dt
            u = np.clip(kp * e + ki * integral + kd * d + s.trim[s.input], s.u_min, s.u_max)
            u_vec = s.trim.copy()
            u_vec[s.input] = u
            x = x + s.dt * np.array(f(t, x, u_vec, p))
            if not np.all(np.isfinite(x)) or np.any(np.abs(x) > config.STATE_LIMIT):
                diverged = True
                break
            ys.append(x[s.output])
            us.append(u)
            e_prev = e
        if diverged:
            out.append(None)
            continue
        out.append(signal_metrics(np.array(ys), np.array(us), reference=s.reference,
                                  y_initial=s.x0[s.output], dt=s.dt, u_scale=s.u_scale))
    return out


def gains_for(n: int, seed: int = 0) -> np.ndarray:
    rng = np.random.default_rng(seed)
    return np.column_stack([rng.uniform(0, 200, n), rng.uniform(0, 50, n),
                            rng.uniform(0, 50, n)])


def best_time(fn, repeat: int, min_total: float = 0.0) -> float:  # type: ignore[no-untyped-def]
    """Best of `repeat` timings of fn() (more repeats until min_total seconds are spent)."""
    times: list[float] = []
    spent = 0.0
    while len(times) < repeat or spent < min_total:
        t0 = time.perf_counter()
        fn()
        dt = time.perf_counter() - t0
        times.append(dt)
        spent += dt
    return min(times)


def run_subprocess(code: str) -> dict:
    env = dict(os.environ)
    res = subprocess.run([sys.executable, "-c", textwrap.dedent(code)], capture_output=True,
                         text=True, env=env, check=True)
    return json.loads(res.stdout.strip().splitlines()[-1])


FIRST_CALL = """
import json, time
t0 = time.perf_counter()
import numpy as np
import metatune
from metatune.sim import evaluate
case = metatune.get_case({case!r})
t1 = time.perf_counter()
import numba
t2 = time.perf_counter()
from numba.core.registry import cpu_target
cpu_target.target_context.refresh()  # numba's own one-time set-up, which any first call pays
t3 = time.perf_counter()
evaluate(case, np.array([[3.7, 2.15, 0.011]]), backend="numba")  # metatune: load the kernel
t4 = time.perf_counter()
evaluate(case, np.array([[3.7, 2.15, 0.011]]), backend="numba")
t5 = time.perf_counter()
print(json.dumps({{"import": t1 - t0, "numba_import": t2 - t1, "numba_init": t3 - t2,
                  "kernel": t4 - t3, "first": t4 - t1, "second": t5 - t4}}))
"""


PEAK_MEMORY = """
import json, resource, tracemalloc
import numpy as np
import metatune
from metatune.sim import evaluate
case = metatune.get_case("cstr")
rng = np.random.default_rng(0)
g = np.column_stack([rng.uniform(0, 200, {n}), rng.uniform(0, 50, {n}), rng.uniform(0, 50, {n})])
evaluate(case, g[:1], backend={backend!r})  # load the kernel / warm up
before = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss
tracemalloc.start()
evaluate(case, g, backend={backend!r})
_, peak = tracemalloc.get_traced_memory()
tracemalloc.stop()
after = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss
print(json.dumps({{"maxrss_mb": after / 1024, "maxrss_before_mb": before / 1024,
                  "traced_peak_mb": peak / 2**20}}))
"""


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--quick", action="store_true", help="a short smoke run")
    ap.add_argument("--json", action="store_true", help="also print the results as JSON")
    args = ap.parse_args()
    sizes = (10,) if args.quick else SIZES
    paper_repeats = 1 if args.quick else 3

    load = os.getloadavg()[0] if hasattr(os, "getloadavg") else float("nan")
    print(f"metatune sim benchmark  python {platform.python_version()}  numpy {np.__version__}"
          f"  cpus {os.cpu_count()}  load {load:.2f}  {time.strftime('%Y-%m-%d')}")
    rows = []
    for name in CASES:
        case = metatune.get_case(name)
        plant = metatune.get_plant(case.plant)
        if args.quick:
            case = case.with_changes(horizon=case.horizon / 10)
        # (a) the paper loop does not depend on N: time one candidate, best of a few runs
        g = gains_for(1, seed=1)
        t_paper = best_time(lambda g=g, c=case, p=plant: paper_evaluate(c, p, g),
                            repeat=paper_repeats)
        paper_eps = 1.0 / t_paper
        evaluate(case, gains_for(2), backend="numba")  # compile / load, excluded
        for n in sizes:
            g = gains_for(n, seed=n)
            t_np = best_time(lambda g=g, c=case: evaluate(c, g, backend="numpy"),
                             repeat=2 if name == "cstr" else 3)
            t_nb = best_time(lambda g=g, c=case: evaluate(c, g, backend="numba"),
                             repeat=5, min_total=1.0)
            rows.append({"case": name, "steps": case.n_steps, "N": n,
                         "paper_eps": paper_eps, "numpy_eps": n / t_np, "numba_eps": n / t_nb})
            r = rows[-1]
            print(f"  {name:9s} N={n:4d}  paper {r['paper_eps']:9.1f}/s  numpy "
                  f"{r['numpy_eps']:9.1f}/s ({r['numpy_eps'] / paper_eps:6.1f}x)  numba "
                  f"{r['numba_eps']:10.1f}/s ({r['numba_eps'] / paper_eps:7.1f}x)", flush=True)

    print()
    print("| case | steps | N | paper loop eval/s | numpy eval/s | numpy / paper | "
          "numba eval/s | numba / paper |")
    print("|---|---:|---:|---:|---:|---:|---:|---:|")
    for r in rows:
        print(f"| {r['case']} | {r['steps']} | {r['N']} | {r['paper_eps']:.1f} | "
              f"{r['numpy_eps']:.0f} | {r['numpy_eps'] / r['paper_eps']:.1f}x | "
              f"{r['numba_eps']:.0f} | {r['numba_eps'] / r['paper_eps']:.0f}x |")

    first = {}
    fresh = 1 if args.quick else FRESH_PROCESSES
    for name in CASES:
        run_subprocess(FIRST_CALL.format(case=name))  # make sure the cache is warm
        runs = [run_subprocess(FIRST_CALL.format(case=name)) for _ in range(fresh)]
        first[name] = {key: float(np.median([r[key] for r in runs])) for key in runs[0]}
        first[name]["first_max"] = max(r["first"] for r in runs)
    print()
    print(f"numba first call in a fresh process, warm kernel cache (seconds, median of {fresh} "
          "processes); first evaluate = numba import + numba set-up + kernel load:")
    print("| case | import metatune | first evaluate | (numba import | numba set-up | "
          "kernel load) | slowest first | second evaluate |")
    print("|---|---:|---:|---:|---:|---:|---:|---:|")
    for name, t in first.items():
        print(f"| {name} | {t['import']:.3f} | {t['first']:.3f} | {t['numba_import']:.3f} | "
              f"{t['numba_init']:.3f} | {t['kernel']:.3f} | {t['first_max']:.3f} | "
              f"{t['second']:.5f} |")

    memory = {}
    n_mem = 100 if args.quick else 1000
    for backend in ("numba", "numpy"):
        memory[backend] = run_subprocess(PEAK_MEMORY.format(n=n_mem, backend=backend))
    print()
    print(f"peak memory, cstr, N = {n_mem} (MB):")
    print("| backend | process max RSS | max RSS before the call | traced peak of the call |")
    print("|---|---:|---:|---:|")
    for backend, m in memory.items():
        print(f"| {backend} | {m['maxrss_mb']:.0f} | {m['maxrss_before_mb']:.0f} | "
              f"{m['traced_peak_mb']:.2f} |")

    by = {(r["case"], r["N"]): r for r in rows}
    checks = []
    if not args.quick:
        nb50 = min(by[(c, 50)]["numba_eps"] / by[(c, 50)]["paper_eps"] for c in CASES)
        np100 = min(by[(c, 100)]["numpy_eps"] / by[(c, 100)]["paper_eps"] for c in CASES)
        checks = [
            ("numba >= 300x paper at N=50 (worst case)", nb50 >= 300, f"{nb50:.0f}x"),
            ("numpy >= 20x paper at N=100 (worst case)", np100 >= 20, f"{np100:.1f}x"),
        ]
    worst_first = max(t["first"] for t in first.values())
    worst_kernel = max(t["kernel"] for t in first.values())
    worst_mem = max(m["maxrss_mb"] for m in memory.values())
    checks += [
        ("numba first call < 1 s (warm cache, median)", worst_first < 1.0,
         f"{worst_first:.3f} s, of which loading metatune's kernel {worst_kernel:.3f} s"),
        ("peak memory < 200 MB", worst_mem < 200, f"{worst_mem:.0f} MB"),
    ]
    print()
    for label, ok, value in checks:
        print(f"  [{'ok' if ok else 'MISSED'}] {label}: {value}")
    if args.json:
        print(json.dumps({"rows": rows, "first_call": first, "memory": memory}))


if __name__ == "__main__":
    main()
