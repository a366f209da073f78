"""Parameter sweeps (``hydroelastic sweep``): every combination of ``--set KEY=V1,V2,...`` values, run in parallel.

::

    from hydroelastic.sweep import plan_sweep, run_sweep
    outcome = run_sweep("dam-break", ["grid.dx=0.01143", "fluids.1.density=998,1000", "time.end=0.05"],
                        "runs/density", jobs=2)
    outcome.csv                      # runs/density/sweep.csv: the swept values, the summary numbers, the run

A ``--set`` with one value is a fixed override of every run; one with several (split on the commas
outside brackets, braces and quotes, so ``domain.upper=[0.4, 0.2]`` stays one value) is swept. Every
combination (or, with ``zip_values``, the lists taken side by side) is loaded and validated with
:func:`hydroelastic.api.load_case` before anything runs, so a bad value gives the case loader's one-line
:class:`CaseError`. Each run has a directory in ``out`` named after its swept values (``density=998``)
and runs in a process of its own, at most ``jobs`` at a time, each on at most ``max(1, cores // jobs)``
kernel threads (its NUMBA_NUM_THREADS) unless the case sets ``numerics.threads``. A sweep run again
keeps the runs that finished (same resolved case, a summary.json), resumes those with a checkpoint and
no summary, and runs the rest afresh. SIGINT / SIGTERM stop the workers, which write a checkpoint first.
"""
from __future__ import annotations

import csv
import io
import math
import os
import re
import shutil
import signal
import sys
import time
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Callable, Iterable, Mapping, Sequence

from .api import CaseError, check_output_folder, load_case
from .config.schema import Case
from .io.atomic import atomic_write_text

__all__ = ["SweepError", "SweepRun", "SweepOutcome", "split_values", "parse_sets", "plan_sweep", "run_sweep",
           "write_sweep_csv", "plot_sweep", "SWEEP_CSV"]

SWEEP_CSV = "sweep.csv"

#: a run's status: its row in sweep.csv and the exit code it asks for (cli.py's codes)
FINISHED, KEPT, INTERRUPTED, DIVERGED, DISK_FULL, FAILED, NOT_RUN = (
    "finished", "kept", "interrupted", "diverged", "disk_full", "failed", "not_run")
_WORKER_CODES = {FINISHED: 0, FAILED: 1, DIVERGED: 2, INTERRUPTED: 3, DISK_FULL: 5}


class SweepError(ValueError):
    """A bad sweep (its ``--set`` lists, ``--zip`` lengths, ``--jobs``): one line, exit code 1."""


# ---------------------------------------------------------------------------------------- values
def split_values(text: str) -> list[str]:
    """``V1,V2,...`` split on the commas outside brackets, braces and quotes, each value stripped.

    ``0.06,0.07`` -> ``['0.06', '0.07']``; ``[0.5, 0.0],[1.0, 0.0]`` -> two lists; ``"a,b"`` one text.
    """
    values, depth, quote, start = [], 0, "", 0
    for i, ch in enumerate(text):
        if quote:
            if ch == quote and text[i - 1] != "\\":
                quote = ""
        elif ch in "\"'":
            quote = ch
        elif ch in "[{":
            depth += 1
        elif ch in "]}":
            depth = max(0, depth - 1)
        elif ch == "," and depth == 0:
            values.append(text[start:i].strip())
            start = i + 1
    values.append(text[start:].strip())
    return values


@dataclass
class SweptKey:
    """One swept ``--set``: its dotted key, its values (as written) and where it stood among the --set."""

    key: str
    values: list[str]
    position: int


def parse_sets(sets: Iterable[str]) -> tuple[list[str | SweptKey], list[SweptKey]]:
    """The ``--set`` strings in order, those with several values as :class:`SweptKey`; and the swept keys.

    SweepError for a ``--set`` without ``=``, an empty value in a list, a value repeated in one list or
    a swept key given twice.
    """
    items: list[str | SweptKey] = []
    swept: list[SweptKey] = []
    keys_seen: dict[str, int] = {}
    for position, raw in enumerate(sets or ()):
        text = str(raw)
        if "=" not in text:
            raise SweepError(f"sweep: --set {text}: expected KEY=VALUE or KEY=V1,V2,...")
        key, value_text = (s.strip() for s in text.split("=", 1))
        values = split_values(value_text) if value_text else [""]
        if len(values) > 1:
            if any(not v for v in values):
                raise SweepError(f"sweep: --set {text}: an empty value in the list (write KEY=V1,V2,... "
                                 "with no empty entries)")
            repeated = sorted({v for v in values if values.count(v) > 1})
            if repeated:
                raise SweepError(f"sweep: --set {text}: {', '.join(repeated)} given twice")
            entry = SweptKey(key, values, position)
            swept.append(entry)
            items.append(entry)
        else:
            items.append(f"{key}={value_text}")
        if key in keys_seen and (len(values) > 1 or any(s.key == key for s in swept)):
            raise SweepError(f"sweep: --set {key}: given twice (sweep a key in one --set KEY=V1,V2,...)")
        keys_seen[key] = position
    return items, swept


# ---------------------------------------------------------------------------------------- plan
@dataclass
class SweepRun:
    """One run of a sweep: its name, swept values (key -> value as written), overrides, Case and directory."""

    name: str
    values: dict[str, str]
    overrides: list[str]
    case: Case
    out: Path
    state: str = "fresh"         # fresh | resume | kept (what is in its directory already)


def _safe(text: str) -> str:
    """A value as a file-name part: letters, digits, ``. + -``; anything else one ``_``."""
    return re.sub(r"[^A-Za-z0-9.+-]+", "_", text).strip("_") or "_"


def _labels(keys: Sequence[str]) -> dict[str, str]:
    """Each swept key's label in run names: its last segment, or the whole key where two would collide."""
    short = {k: k.split(".")[-1] for k in keys}
    counts = {s: list(short.values()).count(s) for s in short.values()}
    return {k: (s if counts[s] == 1 else _safe(k)) for k, s in short.items()}


def run_names(combinations: Sequence[Mapping[str, str]], keys: Sequence[str]) -> list[str]:
    """Directory names ``label=value__label=value``, file-system safe and unique (``-2``, ``-3`` on a clash)."""
    labels = _labels(keys)
    names: list[str] = []
    for values in combinations:
        name = "__".join(f"{labels[k]}={_safe(values[k])}" for k in keys)
        if len(name) > 150:
            import hashlib
            name = name[:140] + "-" + hashlib.sha1(name.encode()).hexdigest()[:8]
        base, k = name, 1
        while name in names:
            k += 1
            name = f"{base}-{k}"
        names.append(name)
    return names


def _same_case(a: Case, b: Case) -> bool:
    """Whether two cases are the same but for ``numerics.threads`` (a sweep picks it from --jobs)."""
    def plain(c: Case) -> Case:
        return c.model_copy(update={"numerics": c.numerics.model_copy(update={"threads": None})})
    return plain(a) == plain(b)


def _state(run: SweepRun) -> str:
    """What the run directory holds for this run: ``kept`` (finished), ``resume`` (a checkpoint) or ``fresh``."""
    from .io.checkpoint import latest_checkpoint
    stored = run.out / "case.toml"
    if not stored.is_file():
        return "fresh"
    try:
        same = _same_case(load_case(stored), run.case)
    except CaseError:
        same = False
    if not same:
        return "fresh"
    if (run.out / "summary.json").is_file():
        return "kept"
    return "resume" if latest_checkpoint(run.out) is not None else "fresh"


def plan_sweep(case: str | os.PathLike, sets: Iterable[str], out: str | os.PathLike,
               zip_values: bool = False) -> list[SweepRun]:
    """Every run of the sweep, each one's case loaded and validated, and what its directory holds.

    Raises SweepError (no key with several values, ``zip_values`` with lists of different lengths, a bad
    --set) and CaseError with the loader's one-line problems of every combination (each line once).
    """
    import itertools
    items, swept = parse_sets(sets)
    if not swept:
        raise SweepError("sweep: nothing to sweep: give a --set KEY=V1,V2,... with two or more values")
    keys = [s.key for s in swept]
    if zip_values:
        lengths = {s.key: len(s.values) for s in swept}
        if len(set(lengths.values())) > 1:
            raise SweepError("sweep: --zip takes lists of one length: "
                             + ", ".join(f"{k} has {n} values" for k, n in lengths.items()))
        combinations = [dict(zip(keys, row)) for row in zip(*(s.values for s in swept))]
    else:
        combinations = [dict(zip(keys, row)) for row in itertools.product(*(s.values for s in swept))]
    names = run_names(combinations, keys)
    runs: list[SweepRun] = []
    problems: list[str] = []
    for name, values in zip(names, combinations):
        overrides = [item if isinstance(item, str) else f"{item.key}={values[item.key]}" for item in items]
        try:
            loaded = load_case(case, overrides)
        except CaseError as exc:
            problems += [p for p in exc.problems if p not in problems]
            continue
        runs.append(SweepRun(name, values, overrides, loaded, Path(out) / name))
    if problems:
        raise CaseError(problems)
    for run in runs:
        run.state = _state(run)
    return runs


# ---------------------------------------------------------------------------------------- workers
def _cores() -> int:
    try:
        return len(os.sched_getaffinity(0))
    except (AttributeError, OSError):
        return os.cpu_count() or 1


def _stop_when_orphaned(parent: int) -> None:
    """SIGTERM this process (a checkpoint, then the stop) once the sweep that started it is gone."""
    import threading

    def watch():
        while os.getppid() == parent:
            time.sleep(1.0)
        os.kill(os.getpid(), signal.SIGTERM)
    threading.Thread(target=watch, name="sweep-parent-watch", daemon=True).start()


def _worker(conn, case: Case, out: str, resume: bool, threads: int, stop_after_steps: int | None,
            parent: int) -> None:
    """One run in a process of its own (its own process group: the sweep forwards Ctrl-C as SIGTERM)."""
    try:
        os.setpgrp()
    except (AttributeError, OSError):
        pass
    _stop_when_orphaned(parent)
    # the kernels' thread pool capped before numba loads (nothing here has loaded it yet), so that the run
    # picks its threads as `hydroelastic run` would on a machine of ``threads`` cores: one on small grids,
    # the SPH sub-steps on all of them; a case's own numerics.threads is left as the user set it
    numba_threads = os.environ.get("NUMBA_NUM_THREADS", "")
    if case.numerics.threads is None and not (numba_threads.isdigit() and 0 < int(numba_threads) <= threads):
        os.environ["NUMBA_NUM_THREADS"] = str(threads)
    start = time.perf_counter()
    status, message = FAILED, ""
    try:
        from .io.atomic import disk_problem
        from .simulation import DivergedError, Interrupted, run_case
        try:
            summary = run_case(case, Path(out), progress=False, resume=resume, stop_after_steps=stop_after_steps)
            status = FINISHED
            if summary.get("diverged") or summary.get("status") == "diverged":
                status, message = DIVERGED, str(summary.get("reason") or summary.get("message") or "diverged")
        except Interrupted as exc:
            status, message = INTERRUPTED, str(exc)
        except KeyboardInterrupt:
            status, message = INTERRUPTED, "interrupted"
        except DivergedError as exc:
            status, message = DIVERGED, str(exc)
        except OSError as exc:
            problem = disk_problem(exc)
            status, message = (DISK_FULL, problem) if problem else (FAILED, f"{type(exc).__name__}: {exc}")
    except BaseException as exc:  # a crashing run fails; the sweep goes on with the others
        status, message = FAILED, f"{type(exc).__name__}: {exc}"
    try:
        conn.send((status, message, time.perf_counter() - start))
        conn.close()
    except OSError:
        pass
    for stream in (sys.stdout, sys.stderr):
        try:
            stream.flush()
        except (OSError, ValueError):
            pass
    os._exit(_WORKER_CODES.get(status, 1))   # no interpreter teardown of the kernels' thread pool


@dataclass
class SweepOutcome:
    """What a sweep did: each run's status by name, sweep.csv, the figure (or None) and the exit code."""

    runs: list[SweepRun]
    status: dict[str, str] = field(default_factory=dict)
    messages: dict[str, str] = field(default_factory=dict)
    csv: Path | None = None
    figure: Path | None = None
    interrupted: bool = False    # SIGINT / SIGTERM stopped the sweep
    plot_error: str | None = None  # why the --plot figure was not drawn

    @property
    def exit_code(self) -> int:
        """cli.py's codes: 3 interrupted, 5 a full disk, 2 a run diverged, 1 a run failed or no figure, else 0."""
        values = set(self.status.values())
        if self.interrupted:
            return 3
        for status, code in ((INTERRUPTED, 3), (NOT_RUN, 3), (DISK_FULL, 5), (DIVERGED, 2), (FAILED, 1)):
            if status in values:
                return code
        return 1 if self.plot_error else 0


def _say(log: Callable[[str], None] | None, line: str) -> None:
    if log is None:
        print(f"sweep: {line}", file=sys.stderr, flush=True)
    else:
        log(line)


def run_sweep(case: str | os.PathLike, sets: Iterable[str], out: str | os.PathLike, *, jobs: int = 1,
              zip_values: bool = False, plot: str | None = None, log: Callable[[str], None] | None = None,
              stop_after_steps: Mapping[str, int] | None = None) -> SweepOutcome:
    """Plan the sweep (:func:`plan_sweep`, before anything runs), run it, write sweep.csv and the figure.

    ``jobs``: runs at a time, each in its own process; ``plot``: a summary number drawn against the first
    swept key into ``out/sweep-<plot>.png``; ``log``: where the one line per run started / finished goes
    (default stderr, ``sweep: ...``); ``stop_after_steps``: run name -> a step to stop that run at as if
    interrupted (for tests). SIGINT / SIGTERM stop the workers (each writes a checkpoint), start no more
    and return (``interrupted`` true, exit code 3) after writing sweep.csv; run the sweep again to resume.
    """
    import multiprocessing
    from multiprocessing.connection import wait

    if not isinstance(jobs, int) or jobs < 1:
        raise SweepError(f"sweep: --jobs {jobs}: must be a whole number of 1 or more")
    runs = plan_sweep(case, sets, out, zip_values)
    out = Path(out)
    for run in runs:   # every output folder, before anything runs
        if run.state == "kept":
            continue
        problem, warning = check_output_folder(run.out, run.case)
        if problem is not None:
            from .api import OutputFolderError
            raise OutputFolderError(problem.message, problem.disk_full)
        if warning is not None:
            _say(log, f"warning: {run.name}: {warning}")
    outcome = SweepOutcome(runs)
    pending = []
    for run in runs:
        if run.state == "kept":
            outcome.status[run.name] = KEPT
            _say(log, f"kept {run.name} (finished earlier)")
        else:
            outcome.status[run.name] = NOT_RUN
            pending.append(run)
    threads = max(1, _cores() // max(1, min(jobs, len(pending))))   # the cores shared by the runs at a time
    context = multiprocessing.get_context("spawn")
    active: dict[Any, tuple[SweepRun, Any, Any, float]] = {}   # sentinel -> run, process, connection, start
    stopping: list[int] = []

    def on_signal(signum, _frame):
        # to each worker: the first finishes its step, writes a checkpoint and stops; a second stops at once
        stopping.append(signum)
        for _run, process, _conn, _start in list(active.values()):
            if process.pid is not None and process.exitcode is None:
                try:
                    os.kill(process.pid, signal.SIGTERM)
                except OSError:
                    pass

    previous = {}
    import threading
    if threading.current_thread() is threading.main_thread():
        for sig in (signal.SIGINT, signal.SIGTERM):
            previous[sig] = signal.signal(sig, on_signal)
    total = len(runs)
    try:
        queue = list(pending)
        while queue or active:
            while queue and len(active) < jobs and not stopping:
                run = queue.pop(0)
                resume = run.state == "resume"
                if run.state == "fresh":   # what a different case left there
                    shutil.rmtree(run.out / "checkpoints", ignore_errors=True)
                    (run.out / "summary.json").unlink(missing_ok=True)
                receive, send = context.Pipe(duplex=False)
                steps = (stop_after_steps or {}).get(run.name)
                process = context.Process(target=_worker, name=f"sweep-{run.name}", daemon=False,
                                          args=(send, run.case, str(run.out), resume, threads, steps,
                                                os.getpid()))
                process.start()
                send.close()
                active[process.sentinel] = (run, process, receive, time.perf_counter())
                if stopping:   # the signal came while it started
                    os.kill(process.pid, signal.SIGTERM)
                index = runs.index(run) + 1
                n = run.case.numerics.threads or threads
                _say(log, f"{'resuming' if resume else 'started'} {run.name} ({index}/{total}, "
                          f"{n} thread{'s' if n > 1 else ''})")
            if not active:
                break
            for sentinel in wait(list(active), timeout=1.0):
                run, process, receive, start = active.pop(sentinel)
                process.join()
                status, message, received = FAILED, f"the worker ended with exit code {process.exitcode}", False
                try:
                    if receive.poll(0):
                        status, message, _wall = receive.recv()
                        received = True
                except (EOFError, OSError):
                    pass
                receive.close()
                if not received and (stopping or (process.exitcode or 0) < 0):
                    # killed before it could report (a signal before the run's own handlers were in place)
                    status, message = INTERRUPTED, f"stopped (exit code {process.exitcode})"
                outcome.status[run.name] = status
                if message:
                    outcome.messages[run.name] = message
                wall = time.perf_counter() - start
                detail = f": {message}" if message and status != FINISHED else ""
                _say(log, f"{status} {run.name} in {wall:.1f} s{detail}")
    finally:
        for sig, handler in previous.items():
            signal.signal(sig, handler)
        for _run, process, _conn, _start in active.values():   # an exception here: leave no worker behind
            if process.exitcode is None:
                process.terminate()
                process.join(30)
    outcome.csv = write_sweep_csv(out, runs, outcome.status)
    if plot is not None:
        try:
            outcome.figure = plot_sweep(out, plot, runs)
        except SweepError as exc:   # the runs stand; the figure's problem is reported
            outcome.plot_error = str(exc)
    outcome.interrupted = bool(stopping)
    return outcome


# ---------------------------------------------------------------------------------------- collecting
def _numbers(summary: Mapping[str, Any], prefix: str = "") -> dict[str, float | int | None]:
    """The summary's numeric entries (and None ones), nested tables flattened as ``a.b.c``."""
    found: dict[str, float | int | None] = {}
    for key, value in summary.items():
        name = f"{prefix}{key}"
        if isinstance(value, Mapping):
            found.update(_numbers(value, f"{name}."))
        elif value is None or (isinstance(value, (int, float)) and not isinstance(value, bool)):
            found[name] = value
    return found


def _summary(run: SweepRun) -> dict | None:
    import json
    try:
        return json.loads((run.out / "summary.json").read_text(encoding="utf-8"))
    except (OSError, ValueError):
        return None


def _cell(value: Any) -> str:
    if value is None:
        return ""
    return repr(float(value)) if isinstance(value, float) else str(value)


def write_sweep_csv(out: str | os.PathLike, runs: Sequence[SweepRun], status: Mapping[str, str] | None = None) -> Path:
    """``out/sweep.csv``: one row per run, the swept keys' values, the summary's numbers, status and run directory.

    Numbers as in summary.json (SI units), floats written to every bit; empty where a run has none.
    """
    keys = list(runs[0].values) if runs else []
    summaries = [_summary(run) for run in runs]
    numbers = [_numbers(s) if s is not None else {} for s in summaries]
    columns: list[str] = []
    for row in numbers:
        columns += [c for c in row if c not in columns]
    buffer = io.StringIO()
    writer = csv.writer(buffer, lineterminator="\n")
    writer.writerow(keys + columns + ["status", "run_dir"])
    for run, summary, row in zip(runs, summaries, numbers):
        state = (status or {}).get(run.name) or ("finished" if summary is not None else NOT_RUN)
        writer.writerow([run.values[k] for k in keys] + [_cell(row.get(c)) for c in columns]
                        + [state, run.name])
    path = Path(out) / SWEEP_CSV
    atomic_write_text(path, buffer.getvalue())
    return path


def _as_number(text: str) -> float | None:
    try:
        value = float(text)
    except ValueError:
        return None
    return value if math.isfinite(value) else None


def plot_sweep(out: str | os.PathLike, name: str, runs: Sequence[SweepRun]) -> Path:
    """``out/sweep-<name>.png``: summary number ``name`` against the first swept key, a line per other values.

    SweepError if no run's summary has ``name`` (the line lists the ones there are).
    """
    summaries = [_summary(run) for run in runs]
    numbers = [_numbers(s) if s is not None else {} for s in summaries]
    available = sorted({c for row in numbers for c in row})
    if name not in available:
        raise SweepError(f"sweep: --plot {name}: not a summary number of these runs; there are: "
                         f"{', '.join(available) or 'none (no run finished)'}")
    from .post.plotting import pyplot
    plt = pyplot()
    keys = list(runs[0].values)
    first, others = keys[0], keys[1:]
    x_values = list(dict.fromkeys(run.values[first] for run in runs))
    numeric = all(_as_number(v) is not None for v in x_values)
    position = {v: (_as_number(v) if numeric else i) for i, v in enumerate(x_values)}
    lines: dict[tuple, list[tuple[float, float]]] = {}
    for run, row in zip(runs, numbers):
        y = row.get(name)
        if y is None:
            continue
        lines.setdefault(tuple(run.values[k] for k in others), []).append((position[run.values[first]], float(y)))
    fig, ax = plt.subplots(figsize=(6, 4))
    for group, points in lines.items():
        points.sort()
        label = ", ".join(f"{k} = {v}" for k, v in zip(others, group)) or None
        ax.plot([p[0] for p in points], [p[1] for p in points], "o-", label=label)
    if not numeric:
        ax.set_xticks(range(len(x_values)), x_values)
    elif len(x_values) <= 8:
        ax.set_xticks([position[v] for v in x_values], x_values)
    ax.set_xlabel(first)
    ax.set_ylabel(name)
    ax.set_title(f"sweep of {runs[0].case.name}", fontsize=10)
    if others:
        ax.legend(fontsize="small")
    ax.grid(True, alpha=0.3)
    fig.tight_layout()
    path = Path(out) / f"sweep-{_safe(name)}.png"
    fig.savefig(path, dpi=120)
    plt.close(fig)
    return path
