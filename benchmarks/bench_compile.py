"""First-run compile time: how long Numba takes to compile the kernels a case needs, from an empty cache.

Each run starts a fresh Python with its own empty ``NUMBA_CACHE_DIR``, listens to Numba's
``numba:compile`` events and runs a built-in case for a short physical time. It prints the wall
time, the summed compile time (each function's own share: the time spent compiling the functions
it calls is counted with them), the number of compiles, the functions compiled more than once
(one copy per argument-type signature) and the slowest ones.

    python benchmarks/bench_compile.py                              # cylinder-entry to 2 ms
    python benchmarks/bench_compile.py --src /path/a/src --src /path/b/src --rounds 2

``--src`` runs the code of another checkout (put first on ``PYTHONPATH``); several of them
alternate, round after round, so that an A/B comparison sees the same machine load. Results
are written to benchmarks/results/compile_<case>.json (or ``--json PATH``).

    python benchmarks/bench_compile.py --smoke --json out.json      # warm cache, tiny dam break

``--smoke`` runs the same child once, but on the kernels already in Numba's cache (no empty
``NUMBA_CACHE_DIR``; those loaded from it are not compiles and are not counted), on the built-in
dam-break case on 24 x 12 cells to 10 ms (``--case``, ``--end``, ``--src`` and ``--rounds`` are
ignored): it checks that the script works, its numbers mean nothing.
"""
from __future__ import annotations

import argparse
import json
import os
import subprocess
import sys
import tempfile
from pathlib import Path

RESULTS = Path(__file__).resolve().parent / "results"

# The child: listen to the compile events, run the case, print one JSON line.
_CHILD = r"""
import json, sys, time
from numba.core import event

stack, own, count = [], {}, {}

class Listener(event.Listener):
    def on_start(self, ev):
        stack.append([time.perf_counter(), 0.0])

    def on_end(self, ev):
        start, inner = stack.pop()
        spent = time.perf_counter() - start
        fn = ev.data["dispatcher"].py_func
        name = f"{fn.__module__}.{fn.__qualname__}"
        own[name] = own.get(name, 0.0) + spent - inner
        count[name] = count.get(name, 0) + 1
        if stack:
            stack[-1][1] += spent

event.register("numba:compile", Listener())
case_name, end, out = sys.argv[1], sys.argv[2], sys.argv[3]
extra = json.loads(sys.argv[4]) if len(sys.argv) > 4 else []
t0 = time.perf_counter()
import hydroelastic
from hydroelastic.config.loader import load_case
from pathlib import Path
from hydroelastic.simulation import run_case
case = load_case(case_name, [f"time.end={end}", "output.figures=false", *extra])
run_case(case, Path(out), progress=False)
wall = time.perf_counter() - t0
print(json.dumps({"wall_s": wall, "own_s": own, "compiles": count, "package": hydroelastic.__file__}))
"""


def run_once(case: str, end: float, src: str | None, overrides: list[str] = (), empty_cache: bool = True) -> dict:
    """One run from an empty cache (``empty_cache=False``: Numba's own cache); returns the child's
    JSON plus the summary numbers."""
    with tempfile.TemporaryDirectory(prefix="bench-compile-") as tmp:
        env = dict(os.environ, MPLBACKEND="Agg")
        if empty_cache:
            env["NUMBA_CACHE_DIR"] = str(Path(tmp) / "cache")
        if src:
            env["PYTHONPATH"] = src + os.pathsep + env.get("PYTHONPATH", "")
        proc = subprocess.run([sys.executable, "-c", _CHILD, case, repr(end), str(Path(tmp) / "run"),
                               json.dumps(list(overrides))], env=env, capture_output=True, text=True, check=False)
    if proc.returncode != 0:
        sys.exit(f"the run failed (exit {proc.returncode}):\n{proc.stderr[-3000:]}")
    result = json.loads(proc.stdout.strip().splitlines()[-1])
    result["src"] = src
    result["empty_cache"] = empty_cache
    result["compile_s"] = sum(result["own_s"].values())
    result["n_compiles"] = sum(result["compiles"].values())
    return result


def main() -> None:
    """Run the case from an empty cache (per --src, --rounds times) and print the compile times."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--case", default="cylinder-entry", help="built-in case (default cylinder-entry)")
    parser.add_argument("--end", type=float, default=0.002, help="physical end time, s (default 0.002)")
    parser.add_argument("--src", action="append", default=None,
                        help="source folder to import hydroelastic from (repeat to alternate checkouts)")
    parser.add_argument("--rounds", type=int, default=1, help="runs per --src, alternated (default 1)")
    parser.add_argument("--top", type=int, default=12, help="slowest functions to list (default 12)")
    parser.add_argument("--json", type=Path, default=None, help="results file (default benchmarks/results/)")
    parser.add_argument("--smoke", action="store_true",
                        help="one run on Numba's warm cache, dam-break on 24 x 12 cells to 10 ms (for the tests)")
    args = parser.parse_args()

    sources = args.src or [None]
    overrides = []
    if args.smoke:
        args.case, args.end, sources, args.rounds = "dam-break", 0.01, [None], 1
        overrides = ["grid.dx=0.0142875"]  # a / 4: 24 x 12 cells
    runs = []
    for r in range(args.rounds):
        for src in sources:
            res = run_once(args.case, args.end, src, overrides, empty_cache=not args.smoke)
            runs.append(res)
            print(f"round {r + 1}  {res['package'].rsplit('/hydroelastic/', 1)[0]}: wall {res['wall_s']:.1f} s, "
                  f"compile {res['compile_s']:.1f} s in {res['n_compiles']} compiles of "
                  f"{len(res['compiles'])} functions", flush=True)
    last = runs[-1]
    twice = {k: n for k, n in last["compiles"].items() if n > 1}
    print(f"\nfunctions compiled more than once (last run): {len(twice)}")
    for name, n in sorted(twice.items(), key=lambda kv: -last["own_s"][kv[0]])[:args.top]:
        print(f"  {n} x {last['own_s'][name]:6.1f} s  {name}")
    print("slowest to compile (last run), s:")
    for name, s in sorted(last["own_s"].items(), key=lambda kv: -kv[1])[:args.top]:
        print(f"  {s:6.1f}  {name}")
    out = args.json or RESULTS / f"compile_{args.case}.json"
    out.parent.mkdir(parents=True, exist_ok=True)
    out.write_text(json.dumps({"case": args.case, "end_s": args.end, "smoke": args.smoke, "overrides": overrides,
                               "runs": runs}, indent=1))
    print(f"wrote {out}")


if __name__ == "__main__":
    main()
