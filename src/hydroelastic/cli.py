"""The command line: ``hydroelastic run | sweep | cases | plot | verify``.

``run`` and ``plot`` go through the Python API (:mod:`hydroelastic.api`, docs/api.md): the same loading,
output-folder check, solver call and run-directory reader as ``hydroelastic.run`` / ``open_run``;
``sweep`` is :mod:`hydroelastic.sweep` (planning, validation, the worker processes, sweep.csv).
"""
from __future__ import annotations

import argparse
import json
import os
import sys
import time
import traceback
from pathlib import Path
from typing import Any, Sequence

EXIT_OK, EXIT_INPUT, EXIT_DIVERGED, EXIT_INTERRUPTED, EXIT_VERIFY_FAILED, EXIT_DISK = 0, 1, 2, 3, 4, 5

EPILOG = """\
exit codes:
  0  success (all verification metrics passed)
  1  bad input (case file, --set, arguments, an output folder that cannot be created or written) or a failed run
  2  the run diverged (time step fell below time.min_dt)
  3  interrupted (Ctrl-C or SIGTERM: a checkpoint is written; resume with --resume RUN_DIR,
     a sweep by running it again)
  4  verification failed (some metric outside its tolerance)
  5  the disk filled up (or the output became unwritable) during the run, or is full at the start:
     the last good checkpoint is kept; free some space and resume with --resume RUN_DIR

examples:
  hydroelastic cases
  hydroelastic run dam-break --set grid.dx=0.0057150 --set time.end=0.1
  hydroelastic sweep dam-break --set fluids.1.density=998,1000 --set time.end=0.1 --jobs 2 --out runs/rho
  hydroelastic verify --quick --json verify.json
  hydroelastic plot runs/dam-break
"""


class UsageError(Exception):
    """A bad command line: reported as one line, exit code 1."""


class _Parser(argparse.ArgumentParser):
    """ArgumentParser that raises UsageError instead of printing usage and exiting with 2."""

    def error(self, message: str):  # noqa: D401 - argparse API
        """Raise UsageError with argparse's message."""
        raise UsageError(f"{message} (see '{self.prog} --help')")


def _error(message: str) -> None:
    """Print each line of a message to stderr as 'error: ...'."""
    for line in str(message).splitlines() or [""]:
        print(f"error: {line}", file=sys.stderr)


def build_parser() -> argparse.ArgumentParser:
    """The argument parser of the ``hydroelastic`` command."""
    from hydroelastic import __version__

    parser = _Parser(prog="hydroelastic", description="Hydroelasticity under water impact: C-CUP multiphase "
                     "flow, free-surface particles and an SPH solid.", epilog=EPILOG,
                     formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--version", action="version", version=f"hydroelastic {__version__}")
    sub = parser.add_subparsers(dest="command", metavar="COMMAND", required=True)

    run = sub.add_parser("run", help="run a case (a built-in name or a .toml file)", epilog=EPILOG,
                         formatter_class=argparse.RawDescriptionHelpFormatter)
    run.add_argument("case", metavar="CASE", nargs="?",
                     help="built-in case name (see 'hydroelastic cases') or a .toml path")
    run.add_argument("--resume", metavar="RUN_DIR", type=Path,
                     help="continue the run in RUN_DIR from its newest checkpoint (its case.toml, plus any --set)")
    run.add_argument("--out", metavar="DIR", type=Path, help="output directory (default runs/<case name>, "
                     "or runs/<name>-2, -3, ... when that is not empty)")
    run.add_argument("--set", dest="overrides", metavar="KEY=VALUE", action="append", default=[],
                     help="override a case value, e.g. --set grid.dx=0.005 --set fluids.1.density=998 (repeatable)")
    run.add_argument("--quiet", action="store_true", help="no progress output")
    run.set_defaults(handler=cmd_run)

    sweep = sub.add_parser("sweep", help="run a case for every combination of --set values, in parallel",
                           epilog=EPILOG, formatter_class=argparse.RawDescriptionHelpFormatter,
                           description="Every combination of the --set lists (or the lists side by side with\n"
                           "--zip), one run directory each in DIR named after its values, up to --jobs at a\n"
                           "time; DIR/sweep.csv has the summary numbers against the values. Every combination\n"
                           "is validated before anything runs. Run it again to keep the finished runs and\n"
                           "resume the interrupted ones.")
    sweep.add_argument("case", metavar="CASE", help="built-in case name (see 'hydroelastic cases') or a .toml path")
    sweep.add_argument("--set", dest="overrides", metavar="KEY=V1,V2,...", action="append", default=[],
                       help="values of a case key to sweep, split on commas outside brackets and quotes "
                       "(--set bodies.0.inner_radius=0.06,0.07); one value sets it in every run (repeatable)")
    sweep.add_argument("--zip", dest="zip_values", action="store_true",
                       help="pair the swept lists (of one length) instead of taking every combination")
    sweep.add_argument("--jobs", metavar="N", type=int, default=1,
                       help="runs at a time (default 1), each on cores / N threads unless numerics.threads is set")
    sweep.add_argument("--out", metavar="DIR", type=Path, required=True, help="the sweep's directory")
    sweep.add_argument("--plot", metavar="NAME", help="draw summary number NAME (e.g. "
                       "strain_dominant_frequency_hz) against the first swept key into DIR/sweep-NAME.png")
    sweep.set_defaults(handler=cmd_sweep)

    cases = sub.add_parser("cases", help="list the built-in cases, or show one", epilog=EPILOG,
                           formatter_class=argparse.RawDescriptionHelpFormatter)
    cases.add_argument("--show", metavar="NAME", help="print the TOML file of built-in case NAME")
    cases.set_defaults(handler=cmd_cases)

    plot = sub.add_parser("plot", help="redraw the figures of a run from its files (also of an unfinished run)",
                          epilog=EPILOG, formatter_class=argparse.RawDescriptionHelpFormatter)
    plot.add_argument("run_dir", metavar="RUN_DIR", type=Path, help="a run directory")
    plot.set_defaults(handler=cmd_plot)

    verify = sub.add_parser("verify", help="run the verification problems against their references",
                            epilog=EPILOG, formatter_class=argparse.RawDescriptionHelpFormatter)
    verify.add_argument("names", metavar="NAME", nargs="*", help="problems to run (default: all)")
    verify.add_argument("--quick", action="store_true", help="coarser, faster variants")
    verify.add_argument("--json", metavar="PATH", type=Path, help="write the results as JSON")
    verify.add_argument("--plots", metavar="DIR", type=Path, help="draw each problem's figure as DIR/<name>.png")
    verify.add_argument("--list", action="store_true", help="list the problems and exit")
    verify.set_defaults(handler=cmd_verify)
    return parser


def main(argv: Sequence[str] | None = None) -> int:
    """Entry point of ``hydroelastic``: parse ``argv`` and run the command; returns the exit code."""
    parser = build_parser()
    try:
        args = parser.parse_args(list(sys.argv[1:] if argv is None else argv))
    except UsageError as exc:
        _error(exc)
        return EXIT_INPUT
    except SystemExit as exc:  # --help, --version
        return exc.code if isinstance(exc.code, int) else EXIT_OK
    try:
        return args.handler(args)
    except KeyboardInterrupt:
        print("interrupted", file=sys.stderr)
        return EXIT_INTERRUPTED
    except BrokenPipeError:
        # the reader of our output went away (`hydroelastic cases | head -1`): no traceback; the rest
        # of the output goes nowhere, so that the interpreter's last flush does not fail again
        from hydroelastic.io.progress import silence_closed_stream
        silence_closed_stream()
        return EXIT_OK


# ---------------------------------------------------------------------------------------- run
def default_out_dir(name: str, root: Path = Path("runs")) -> Path:
    """``runs/<name>``, or ``runs/<name>-2``, ``-3``, ... when that exists and is not empty."""
    candidate, k = root / name, 1
    while candidate.exists() and (not candidate.is_dir() or any(candidate.iterdir())):
        k += 1
        candidate = root / f"{name}-{k}"
    return candidate


def _diverged(summary: Any) -> bool:
    """Whether run_case's summary reports divergence (``diverged`` true or ``status == 'diverged'``)."""
    return isinstance(summary, dict) and (bool(summary.get("diverged")) or summary.get("status") == "diverged")


def _check_output_folder(out: Path, case: Any) -> int | None:
    """Create ``out`` and write-test it (io.output_folder); None when fine, else the exit code (reported).

    Exit code 1 for a folder that cannot be created or written (a bad --out), 5 for a full disk;
    a warning (no stop) when the free space looks too small for the checkpoints.
    """
    from hydroelastic.api import check_output_folder

    problem, warning = check_output_folder(out, case)
    if problem is not None:
        _error(problem.message)
        return EXIT_DISK if problem.disk_full else EXIT_INPUT
    if warning is not None:
        print(f"warning: {warning}", file=sys.stderr)
    return None


def cmd_run(args: argparse.Namespace) -> int:
    """``hydroelastic run CASE``: load, override, run, report where the results are (hydroelastic.api's steps)."""
    from hydroelastic.api import CaseError, execute, load_case

    if args.resume is not None:
        if args.case is not None or args.out is not None:
            _error("--resume RUN_DIR takes the case and the output folder from RUN_DIR: give no CASE or --out")
            return EXIT_INPUT
        source = args.resume / "case.toml"
        if not source.is_file():
            _error(f"cannot resume: {source} does not exist (is {args.resume} a run directory?)")
            return EXIT_INPUT
    elif args.case is None:
        _error("give a CASE (a built-in name or a .toml path), or --resume RUN_DIR")
        return EXIT_INPUT
    else:
        source = args.case
    try:
        case = load_case(source, args.overrides)
    except CaseError as exc:
        _error(exc)
        return EXIT_INPUT
    try:
        from hydroelastic.simulation import Interrupted
    except ImportError as exc:
        _error(f"the solver is not available ({exc})")
        return EXIT_INPUT
    if args.resume is not None:
        from hydroelastic.io.checkpoint import latest_checkpoint
        if latest_checkpoint(args.resume) is None:
            _error(f"cannot resume: no valid checkpoint in {args.resume / 'checkpoints'}")
            return EXIT_INPUT
        out = args.resume
    else:
        out = args.out if args.out is not None else default_out_dir(case.name)
    code = _check_output_folder(out, case)
    if code is not None:
        return code
    if not args.quiet:
        nx, ny, nz = case.cells
        grid = f"{nx} x {ny}" + (f" x {nz}" if case.domain.dimension == 3 else "")
        runtime = f", expected {case.expected_runtime}" if case.expected_runtime else ""
        verb = "resuming" if args.resume is not None else "running"
        print(f"{verb} {case.name}: {grid} cells, to t = {case.time.end:g} s{runtime}; output in {out}")
        from hydroelastic.fluid.poisson import solver_kernels_cached
        if solver_kernels_cached() is False:
            print("first run of this version here: compiling the numerical kernels before the first step "
                  "(once; they are cached for later runs; 1.5-2 minutes on 2 cores)", flush=True)
    start = time.perf_counter()
    try:
        summary = execute(case, out, progress=not args.quiet, resume=args.resume is not None)
    except Interrupted as exc:
        where = f"; resume with: hydroelastic run --resume {out}" if exc.checkpoint else ""
        print(f"interrupted: {exc}{where}", file=sys.stderr)
        return EXIT_INTERRUPTED
    except KeyboardInterrupt:
        print(f"interrupted: partial results in {out}", file=sys.stderr)
        return EXIT_INTERRUPTED
    except Exception as exc:  # a solver failure: one line unless HYDROELASTIC_DEBUG asks for the traceback
        if type(exc).__name__.startswith("Diverge"):
            _error(f"the run diverged: {exc} (partial results in {out})")
            return EXIT_DIVERGED
        from hydroelastic.io.atomic import disk_problem
        if disk_problem(exc):
            from hydroelastic.io.output_folder import disk_stop_message
            _error(disk_stop_message(exc, out))
            return EXIT_DISK
        if os.environ.get("HYDROELASTIC_DEBUG"):
            traceback.print_exc()
        _error(f"the run failed: {type(exc).__name__}: {exc} (set HYDROELASTIC_DEBUG=1 for the traceback)")
        return EXIT_INPUT
    if _diverged(summary):
        reason = summary.get("reason") or summary.get("message") or "time step below time.min_dt"
        _error(f"the run diverged: {reason} (partial results in {out})")
        return EXIT_DIVERGED
    if not args.quiet and isinstance(summary, dict):
        for key, value in summary.items():
            if isinstance(value, float):
                print(f"  {key}: {value:.4g}")
            elif isinstance(value, (int, str, bool)):
                print(f"  {key}: {value}")
        steps = summary.get("time_step") or {}
        if steps:
            from hydroelastic.fluid.time_step import describe_steps
            print(f"  time step: {describe_steps(steps)}")
        for body, contact in (summary.get("contact") or {}).items():
            if contact["wall_overlap_max_spacings"] > 0 or contact["body_overlap_max_spacings"] > 0:
                print(f"  contact: body '{body}' overlapped a wall by at most {contact['wall_overlap_max_spacings']:.3g}"
                      f" and another body by {contact['body_overlap_max_spacings']:.3g} of its particle spacing")
        if summary.get("references") or summary.get("profiles"):
            from hydroelastic.post.references import describe, describe_profile
            for probe, entry in (summary.get("references") or {}).items():
                print(f"  {describe(probe, entry)}")
            for name, entry in (summary.get("profiles") or {}).items():
                print(f"  {describe_profile(name, entry)}")
        print(f"  wall time: {time.perf_counter() - start:.1f} s")
    print(f"results in {out}")
    return EXIT_OK


# ---------------------------------------------------------------------------------------- sweep
def cmd_sweep(args: argparse.Namespace) -> int:
    """``hydroelastic sweep CASE --set KEY=V1,V2 --out DIR``: hydroelastic.sweep's plan, runs, sweep.csv, figure."""
    from hydroelastic.api import CaseError, OutputFolderError
    from hydroelastic.sweep import SweepError, run_sweep

    try:
        outcome = run_sweep(args.case, args.overrides, args.out, jobs=args.jobs, zip_values=args.zip_values,
                            plot=args.plot)
    except (CaseError, SweepError) as exc:
        _error(exc)
        return EXIT_INPUT
    except OutputFolderError as exc:
        _error(exc)
        return EXIT_DISK if exc.disk_full else EXIT_INPUT
    done = sum(s in ("finished", "kept") for s in outcome.status.values())
    print(f"{done} of {len(outcome.runs)} runs finished; {outcome.csv}"
          + (f"; {outcome.figure}" if outcome.figure else ""))
    if outcome.plot_error:
        _error(outcome.plot_error)
    if outcome.interrupted:
        print("interrupted: run the same sweep again to resume", file=sys.stderr)
    return outcome.exit_code


# ---------------------------------------------------------------------------------------- cases
def cmd_cases(args: argparse.Namespace) -> int:
    """``hydroelastic cases [--show NAME]``: list the built-in cases or print one."""
    import tomllib

    from hydroelastic.config.loader import CaseError, builtin_case_text, builtin_cases, case_summary

    if args.show:
        try:
            sys.stdout.write(builtin_case_text(args.show))
        except CaseError as exc:
            _error(exc)
            return EXIT_INPUT
        return EXIT_OK
    names = list(builtin_cases())
    width = max((len(n) for n in names), default=0)
    for name in names:
        try:
            runtime = tomllib.loads(builtin_case_text(name)).get("expected_runtime", "")
        except tomllib.TOMLDecodeError:
            runtime = ""
        tail = f"  ({runtime})" if runtime else ""
        print(f"{name:<{width}}  {case_summary(name)}{tail}")
    return EXIT_OK


# ---------------------------------------------------------------------------------------- plot
def cmd_plot(args: argparse.Namespace) -> int:
    """``hydroelastic plot RUN_DIR``: redraw RUN_DIR/figures/*.png from series.csv and fields/ (RunResult.make_figures)."""
    from hydroelastic.api import open_run

    run_dir = args.run_dir
    if not run_dir.is_dir():
        _error(f"{run_dir} is not a directory")
        return EXIT_INPUT
    if not (run_dir / "series.csv").exists() and not (run_dir / "fields" / "fluid.pvd").exists():
        _error(f"{run_dir} holds neither series.csv nor fields/fluid.pvd: not a run directory")
        return EXIT_INPUT
    try:
        made = open_run(run_dir).make_figures()
    except (OSError, ValueError) as exc:
        _error(f"cannot draw the figures of {run_dir}: {exc}")
        return EXIT_INPUT
    if not made:
        _error(f"{run_dir} has no data to plot yet (fewer than two output times)")
        return EXIT_INPUT
    for path in made:
        print(path)
    return EXIT_OK


# ---------------------------------------------------------------------------------------- verify
def _tolerance_text(metric: Any) -> str:
    """A metric's tolerance as text, by kind."""
    tol, kind = metric.tolerance, metric.kind
    if kind == "range":
        return f"[{tol[0]:.4g}, {tol[1]:.4g}]"
    return {"max": f"<= {tol:.4g}", "min": f">= {tol:.4g}", "rel": f"rel {tol:.3g}",
            "abs": f"+- {tol:.4g}"}.get(kind, str(tol))


def _rows(results: list[Any], errors: dict[str, str]) -> list[list[str]]:
    """Table rows: problem, metric, value, reference, tolerance, pass/fail."""
    rows = []
    for result in results:
        if result.name in errors:
            rows.append([result.name, "(error)", errors[result.name][:60], "", "", "FAIL"])
            continue
        for key, m in result.metrics.items():
            unit = f" {m.unit}" if m.unit else ""
            ref = "" if m.reference is None else f"{m.reference:.4g}{unit}"
            rows.append([result.name, key, f"{float(m.value):.4g}{unit}", ref, _tolerance_text(m),
                         "pass" if m.passed else "FAIL"])
        if not result.metrics:
            rows.append([result.name, "(no metrics)", "", "", "", "pass" if result.passed else "FAIL"])
    return rows


def _print_table(rows: list[list[str]]) -> None:
    """The results table: rich on a terminal, aligned plain text otherwise."""
    header = ["problem", "metric", "value", "reference", "tolerance", "pass/fail"]
    if sys.stdout.isatty():
        try:
            from rich.console import Console
            from rich.table import Table
        except ImportError:
            pass
        else:
            table = Table(*header)
            for row in rows:
                style = "green" if row[-1] == "pass" else "bold red"
                table.add_row(*row[:-1], f"[{style}]{row[-1]}[/{style}]")
            Console().print(table)
            return
    widths = [max(len(r[i]) for r in [header, *rows]) for i in range(len(header))]
    for row in [header, ["-" * w for w in widths], *rows]:
        print("  ".join(cell.ljust(w) for cell, w in zip(row, widths)).rstrip())


def _progress_printer(name: str, start: float):
    """A listener that prints a problem's progress lines to stderr with the seconds since it started."""
    def listener(message: str) -> None:
        print(f"verify: {name}: {message} ({time.perf_counter() - start:.1f} s)", file=sys.stderr, flush=True)
    return listener


def cmd_verify(args: argparse.Namespace) -> int:
    """``hydroelastic verify``: run verification problems, print the table, write JSON and figures."""
    import hydroelastic.verification as verification
    from hydroelastic.io.output_folder import folder_write_problem
    from hydroelastic.verification.base import PROBLEMS, VerificationResult, set_progress

    for module, message in getattr(verification, "IMPORT_ERRORS", {}).items():
        print(f"warning: verification module '{module}' failed to import: {message}", file=sys.stderr)
    if args.list:
        width = max((len(n) for n in PROBLEMS), default=0)
        for name, problem in PROBLEMS.items():
            print(f"{name:<{width}}  {problem.summary}")
        if not PROBLEMS:
            print("no verification problems are registered")
        return EXIT_OK
    unknown = [n for n in args.names if n not in PROBLEMS]
    if unknown:
        _error(f"unknown verification problem{'s' if len(unknown) > 1 else ''} {', '.join(map(repr, unknown))}; "
               f"available: {', '.join(PROBLEMS) or 'none'}")
        return EXIT_INPUT
    names = list(dict.fromkeys(args.names)) or list(PROBLEMS)
    if not names:
        print("no verification problems are registered")
        return EXIT_OK
    for folder, option in ((args.json.parent if args.json is not None else None, "--json"), (args.plots, "--plots")):
        if folder is None:
            continue
        why = folder_write_problem(folder)  # before the problems run, not after
        if why is not None:
            _error(f"{option}: cannot write in {folder}: {why}")
            return EXIT_INPUT
    from hydroelastic.simulation import Interrupted
    results, errors = [], {}
    for name in names:
        start = time.perf_counter()
        print(f"verify: {name} ...", file=sys.stderr, flush=True)
        set_progress(_progress_printer(name, start))
        try:
            result = PROBLEMS[name].run(args.quick)
        except KeyboardInterrupt:
            raise
        except Interrupted as exc:
            # Ctrl-C or SIGTERM reached a run inside the problem, which stopped it cleanly: that stops
            # verify too (not only that run, with the next problem starting), with the table so far
            print(f"verify: {name} interrupted ({exc})", file=sys.stderr, flush=True)
            if results:
                _print_table(_rows(results, errors))
            print("interrupted: the problems after it did not run; no JSON written", file=sys.stderr)
            return EXIT_INTERRUPTED
        except Exception as exc:  # a crashing problem fails verification; the others still run
            if os.environ.get("HYDROELASTIC_DEBUG"):
                traceback.print_exc()
            errors[name] = f"{type(exc).__name__}: {exc}"
            result = VerificationResult(name=name, notes=[f"error: {errors[name]}"])
        finally:
            set_progress(None)
        results.append(result)
        print(f"verify: {name} done in {time.perf_counter() - start:.1f} s", file=sys.stderr, flush=True)
    _print_table(_rows(results, errors))
    passed = not errors and all(r.passed for r in results)
    if args.json is not None:
        payload = {"results": [dict(r.as_dict(), **({"passed": False, "error": errors[r.name]}
                                                     if r.name in errors else {})) for r in results],
                   "passed": passed, "quick": bool(args.quick)}
        try:
            args.json.parent.mkdir(parents=True, exist_ok=True)
            args.json.write_text(json.dumps(payload, indent=2), encoding="utf-8")
        except OSError as exc:
            _error(f"cannot write {args.json}: {exc}")
            return EXIT_INPUT
    if args.plots is not None:
        for result in results:
            plot = PROBLEMS[result.name].plot
            if plot is None or result.name in errors:
                continue
            try:
                plot(result, str(args.plots / f"{result.name}.png"))
            except Exception as exc:  # a figure failing is reported but does not fail verification
                print(f"warning: figure of '{result.name}' failed: {type(exc).__name__}: {exc}", file=sys.stderr)
    failed = [r.name for r in results if r.name in errors or not r.passed]
    print(f"{len(results) - len(failed)} of {len(results)} problems passed"
          + (f"; failed: {', '.join(failed)}" if failed else ""))
    return EXIT_OK if passed else EXIT_VERIFY_FAILED


if __name__ == "__main__":
    sys.exit(main())
