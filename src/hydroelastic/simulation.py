"""Simulation: the clock, time-step control, probes, writers and progress around ``Model.step``."""
from __future__ import annotations

import json
import time as _time
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from .fluid.time_step import StepHistory, describe_steps, limiting
from .grid.boundary import absorbs_liquid
from .grid.staggered import StaggeredGrid
from .io.atomic import atomic_write_text, naming
from .io.probes import Probe
from .io.progress import Progress
from .io.series import SeriesWriter
from .io.vtk import PvdCollection, write_vti, write_vtp


class DivergedError(RuntimeError):
    """The run produced a non-finite value or needed a time step below the floor."""


class Interrupted(Exception):
    """The run stopped on a signal (or a step limit) after writing a checkpoint to resume from."""

    def __init__(self, message: str, checkpoint: Path | None):
        super().__init__(message)
        self.checkpoint = checkpoint


def field_snapshot(model) -> dict[str, np.ndarray]:
    """Interior cell fields for output: velocity at centres (m/s), pressure (Pa), phases, density (kg/m^3)."""
    sl = model.grid.interior()
    uc = model.centre_velocity()
    return {
        "velocity": np.moveaxis(uc, 0, -1),
        "pressure": model.pressure[sl],
        "phi_gas": model.phi_gas[sl],
        "phi_liquid": model.phi_liquid[sl],
        "phi_solid": model.phi_solid[sl],
        "density": model.density[sl],
    }


def body_point_data(body) -> dict[str, np.ndarray]:
    """Per-particle output of a body: velocity (m/s), fluid and contact force (N), pressure and von Mises stress
    (Pa), strain."""
    p = body.particles
    data = {"velocity": p.velocities, "fluid_force": body.fluid_forces, "contact_force": body.contact_forces(),
            "density": p.density}
    if body.solid is not None:
        from .solid.materials import von_mises
        from .solid.strain import principal_strains
        strain = body.solid.strain()
        data["von_mises"] = von_mises(p.deviatoric_stress)
        data["pressure"] = body.solid.pressure
        data["max_principal_strain"] = principal_strains(strain)[:, -1]
        if p.dimension == 2:
            # hoop strain of a ring about its centre of gravity: the gauges' quantity, everywhere
            arm = p.reference_positions - p.reference_positions.mean(axis=0)
            t = np.column_stack([-arm[:, 1], arm[:, 0]])
            t /= np.maximum(np.linalg.norm(t, axis=1, keepdims=True), 1e-300)
            data["hoop_strain"] = np.einsum("ni,nij,nj->n", t, strain, t)
        data["plastic_strain"] = p.plastic_strain
    return data


@dataclass
class Simulation:
    """Runs a Model to ``end`` (s) with CFL-controlled steps, writing the run directory as it goes."""

    model: object
    end: float
    cfl: float = 0.25
    gas_cfl: float | None = None  # CFL on pure-gas faces (Model.stable_dt); None: cfl
    max_dt: float = 1e-3
    min_dt: float = 1e-10
    adaptive: bool = True
    probes: list[Probe] = field(default_factory=list)
    out_dir: Path | None = None
    output_interval: float = 0.01
    fields_interval: float | None = None
    float32_fields: bool = False
    progress: bool = True
    checkpoint_every: int | None = None        # steps between checkpoints (None: only by wall time)
    checkpoint_wall: float | None = 600.0      # s of wall time between checkpoints (None: only by steps)
    checkpoint_keep: int = 2
    resume: bool = False                        # continue from the newest valid checkpoint in out_dir
    stop_after_steps: int | None = None         # stop like an interrupt once step_count reaches it
    handle_signals: bool = True                 # SIGINT / SIGTERM finish the step, checkpoint, stop
    log_lines: list[str] = field(default_factory=list)

    def log(self, line: str) -> None:
        """Append a line to log.txt (and keep it in memory)."""
        self.log_lines.append(line)
        if self.out_dir is not None:
            path = self.out_dir / "log.txt"
            with naming(path), open(path, "a", encoding="utf-8") as f:  # a full disk names log.txt
                f.write(line.rstrip("\n") + "\n")

    def _write_fields(self, pvd: PvdCollection, index: int) -> None:
        g: StaggeredGrid = self.model.grid
        name = f"fields/fluid_{index:05d}.vti"
        write_vti(self.out_dir / name, g.origin, g.spacing, g.cells, field_snapshot(self.model), float32=self.float32_fields)
        pvd.add(self.model.time, name.split("/", 1)[1])
        particles = getattr(self.model, "particles", None)
        if particles is not None:
            # free-surface particles as polydata over the fields (part 1 of the same time step)
            pname = f"fields/particles_{index:05d}.vtp"
            write_vtp(self.out_dir / pname, particles.positions,
                      {"radius": particles.radius, "phi_p": particles.phi_p})
            pvd.add(self.model.time, pname.split("/", 1)[1], part=1)
        for number, body in enumerate(getattr(self.model, "bodies", ())):
            # each body's SPH particles as polydata (parts 2, 3, ...): velocity, stress, strain
            bname = f"fields/{body.name}_{index:05d}.vtp"
            write_vtp(self.out_dir / bname, body.particles.positions, body_point_data(body))
            pvd.add(self.model.time, bname.split("/", 1)[1], part=2 + number)

    def _check(self, model, dt: float) -> None:
        """Stop with a message naming step, time, quantity, cell and the case key to change."""
        g: StaggeredGrid = model.grid
        fields = [("pressure", model.pressure, "pressure (Pa)"), ("phi_liquid", model.phi_liquid, "liquid fraction")]
        fields += [(f"velocity_{'xyz'[c]}", model.velocity[c], f"velocity {'xyz'[c]} (m/s)") for c in range(g.dimension)]
        where = f"step {model.step_count}, t = {model.time:.6g} s"
        for _, arr, label in fields:
            bad = ~np.isfinite(arr)
            if bad.any():
                idx = tuple(int(i) - h for i, h in zip(np.argwhere(bad)[0], g.halo))
                raise DivergedError(f"{where}: {label} is not finite at cell {idx[:g.dimension]} "
                                    f"(logical index; halo cells are negative or >= the cell count); "
                                    f"likely cause: a time step too large for the flow; lower time.cfl "
                                    f"(now {self.cfl:g}) or time.max_dt (now {self.max_dt:g} s)")
        for body in getattr(model, "bodies", ()):
            self._check_body(body, where)
        particles = getattr(model, "particles", None)
        if particles is not None and particles.count:
            bad = ~np.isfinite(particles.positions).all(axis=1)
            if bad.any():
                raise DivergedError(f"{where}: free-surface particle {int(np.argmax(bad))} has a non-finite "
                                    f"position; likely cause: a time step too large for the flow; lower time.cfl "
                                    f"(now {self.cfl:g}) or time.max_dt (now {self.max_dt:g} s)")
        speed = model.max_speed(courant=True)  # on box cells: scaled to the smallest side
        courant = speed * dt / g.min_spacing
        # a fixed step must stay below 1 for the next step's CIP; an adaptive one shortens the next
        # step itself, so only a runaway counts: the fastest speed more than quadrupled in one step
        # (with the default cfl 0.25 both limits are 1)
        limit = 1.0 if not self.adaptive else max(1.0, 4.0 * max(self.cfl, self.gas_cfl or 0.0))
        if courant > limit:
            raise DivergedError(f"{where}: Courant number {courant:.3g} > {limit:g} after the step (max speed "
                                f"{speed:.4g} m/s, dt {dt:.3g} s, dx {g.min_spacing:.4g} m): CIP is unstable there; "
                                f"lower time.cfl (now {self.cfl:g}) or time.max_dt (now {self.max_dt:g} s)"
                                + ("" if self.adaptive else ", or set time.adaptive = true"))
        info = model.report.projection
        if info is not None and not info.converged:
            raise DivergedError(f"{where}: the pressure solve did not converge (relative residual "
                                f"{info.residual:.3g} after {info.iterations} iterations); raise "
                                f"numerics.poisson_maxiter or numerics.poisson_rtol, or lower time.cfl")

    def _check_body(self, body, where: str) -> None:
        """Stop when a body's particles hold non-finite values or leave the domain."""
        g: StaggeredGrid = self.model.grid
        p = body.particles
        for label, arr in (("position", p.positions), ("velocity", p.velocities), ("stress", p.deviatoric_stress)):
            bad = ~np.isfinite(arr.reshape(p.n, -1)).all(axis=1)
            if bad.any():
                raise DivergedError(f"{where}: body '{body.name}' particle {int(np.argmax(bad))} has a non-finite "
                                    f"{label}; likely cause: a fluid step too long for the coupling or the "
                                    f"solid; lower time.cfl (now {self.cfl:g}) or the body's cfl")
        lower = np.asarray(g.origin[:g.dimension])
        upper = lower + np.asarray(g.lengths[:g.dimension])
        out = ~((p.positions >= lower) & (p.positions <= upper)).all(axis=1)
        if out.any():
            k = int(np.argmax(out))
            raise DivergedError(f"{where}: body '{body.name}' particle {k} left the domain at "
                                f"{np.array2string(p.positions[k], precision=4)} m; enlarge domain.upper/lower "
                                f"or shorten time.end")

    def _diagnostic_snapshot(self) -> Path | None:
        """Write the failing state as fields/diverged_<step>.vti for a look in ParaView."""
        if self.out_dir is None:
            return None
        g: StaggeredGrid = self.model.grid
        path = self.out_dir / "fields" / f"diverged_{self.model.step_count:06d}.vti"
        path.parent.mkdir(parents=True, exist_ok=True)
        with np.errstate(all="ignore"):
            write_vti(path, g.origin, g.spacing, g.cells, field_snapshot(self.model))
        return path

    def _simulation_state(self, next_out, next_field, field_index, iterations) -> dict:
        return {"next_out": next_out, "next_field": next_field, "field_index": field_index,
                "iterations": np.asarray(iterations, dtype=np.int64), "end": self.end, **self.steps.state()}

    def checkpoint(self, next_out, next_field, field_index, iterations) -> Path | None:
        """Write a checkpoint of the model and the output schedule (no-op without a run directory)."""
        if self.out_dir is None:
            return None
        from .io.checkpoint import write_checkpoint
        return write_checkpoint(self.out_dir, self.model.step_count, self.model.checkpoint_state(),
                                self._simulation_state(next_out, next_field, field_index, iterations),
                                keep=self.checkpoint_keep)

    def run(self) -> dict:
        """Advance to the end time; returns a summary (steps, wall seconds, final time, solver stats)."""
        import signal
        import threading

        model = self.model
        series = pvd = None
        next_out, next_field, field_index = 0.0, 0.0, 0
        iterations: list[int] = []
        self.steps = StepHistory()
        bodies = list(getattr(model, "bodies", ()))

        def pressure_at(points):
            from .coupling.grid_transfer import pressure_at_points
            return pressure_at_points(model.grid, model.pressure, points)
        body_columns = [c for b in bodies for c in b.series_columns()]
        substeps: list[int] = []
        resumed_from = None
        if self.resume:
            from .io.checkpoint import latest_checkpoint, read_checkpoint
            resumed_from = latest_checkpoint(self.out_dir) if self.out_dir is not None else None
            if resumed_from is None:
                raise FileNotFoundError(f"no valid checkpoint in {self.out_dir}/checkpoints to resume from")
            model_state, sim_state = read_checkpoint(resumed_from)
            model.restore_state(model_state)
            next_out, next_field = float(sim_state["next_out"]), float(sim_state["next_field"])
            field_index = int(sim_state["field_index"])
            iterations = [int(i) for i in np.atleast_1d(sim_state["iterations"])]
            self.steps.restore(sim_state)
        if self.out_dir is not None:
            self.out_dir.mkdir(parents=True, exist_ok=True)
            # a resumed run drops what the stopped one wrote after its checkpoint
            series = SeriesWriter(self.out_dir / "series.csv", [p.name for p in self.probes] + body_columns,
                                  append=self.resume, truncate_after=model.time if self.resume else None)
            if self.fields_interval:
                (self.out_dir / "fields").mkdir(exist_ok=True)
                pvd_path = self.out_dir / "fields" / "fluid.pvd"
                if not self.resume and pvd_path.exists():
                    pvd_path.unlink()
                pvd = PvdCollection(pvd_path)
                if self.resume:
                    pvd.truncate_after(model.time)
        g = model.grid
        if resumed_from is not None:
            self.log(f"resumed from {resumed_from.name}: step {model.step_count}, t = {model.time!r} s")
        else:
            size = (f"dx = {g.spacing[0]:.6g} m" if g.isotropic else
                    "cells " + " x ".join(f"{h:.6g}" for h in g.spacing[:g.dimension]) + " m")
            self.log(f"grid {g.cells[:g.dimension]} cells, {size}, {g.dimension}D; end time {self.end} s")
        wall0 = _time.perf_counter()
        last_checkpoint_wall = wall0
        steps0 = model.step_count
        eps = 1e-12 * max(self.end, 1.0)

        def output():
            nonlocal next_out, next_field, field_index
            if series is not None and model.time >= next_out - eps:
                series.write([model.time] + [p.measure(model) for p in self.probes]
                             + [v for b in bodies for v in b.series_values(pressure_at)])
                while next_out <= model.time + eps:
                    next_out += self.output_interval
            if pvd is not None and model.time >= next_field - eps:
                self._write_fields(pvd, field_index)
                field_index += 1
                while next_field <= model.time + eps:
                    next_field += self.fields_interval

        def save() -> Path | None:
            # rows written before the checkpoint must be on disk with it
            if series is not None:
                series.flush()
            return self.checkpoint(next_out, next_field, field_index, iterations)

        stop_signal: list[int] = []
        previous_handlers = {}
        if self.handle_signals and threading.current_thread() is threading.main_thread():
            def _on_signal(signum, _frame):
                if stop_signal:  # a second Ctrl-C stops at once
                    raise KeyboardInterrupt
                stop_signal.append(signum)
            for sig in (signal.SIGINT, signal.SIGTERM):
                previous_handlers[sig] = signal.signal(sig, _on_signal)
        try:
            if resumed_from is None:
                output()
                # a first checkpoint, so that even an early blow-up leaves a state to resume from
                save()
            with Progress(self.end, enabled=self.progress, log=self.log if self.out_dir else None) as bar:
                while model.time < self.end - eps:
                    if self.adaptive:
                        limits = model.step_limits(self.cfl, self.max_dt, self.gas_cfl)
                        dt, why = min(limits.values()), limiting(limits)
                    else:
                        dt, why = self.max_dt, "max_dt"
                    if dt < self.min_dt:
                        raise DivergedError(f"step {model.step_count}, t = {model.time:.6g} s: time step "
                                            f"{dt:.3g} s below the floor time.min_dt = {self.min_dt:.3g} s "
                                            f"(set by {why.replace('_', ' ')})")
                    if self.end - model.time < dt:
                        dt, why = self.end - model.time, "end"
                    self.steps.append(model.time, dt, why)
                    report = model.step(dt)
                    if report.projection is not None:
                        iterations.append(report.projection.iterations)
                    if bodies:
                        substeps.append(report.substeps)
                    try:
                        self._check(model, dt)
                    except DivergedError as exc:
                        snap = self._diagnostic_snapshot()
                        self.log(f"diverged: {exc}")
                        if snap is not None:
                            exc.args = (f"{exc} [state written to {snap}; the last good checkpoint is kept]",)
                        raise
                    output()
                    bar.update(model.time, dt, model.step_count)
                    limit = self.stop_after_steps is not None and model.step_count >= self.stop_after_steps
                    if stop_signal or limit:
                        path = save()
                        why = f"signal {signal.Signals(stop_signal[0]).name}" if stop_signal else "step limit"
                        self.log(f"stopped ({why}) at step {model.step_count}, t = {model.time:.6g} s; "
                                 f"checkpoint {path.name if path else 'not written (no run directory)'}")
                        raise Interrupted(f"stopped at step {model.step_count}, t = {model.time:.6g} s", path)
                    now = _time.perf_counter()
                    due_steps = self.checkpoint_every and model.step_count % self.checkpoint_every == 0
                    due_wall = self.checkpoint_wall and now - last_checkpoint_wall >= self.checkpoint_wall
                    if due_steps or due_wall:
                        save()
                        last_checkpoint_wall = now
            # a final checkpoint lets a finished run be extended (--resume with a later time.end)
            save()
        finally:
            for sig, handler in previous_handlers.items():
                signal.signal(sig, handler)
            if series is not None:
                series.close()
        wall = _time.perf_counter() - wall0
        steps = model.step_count - steps0
        summary = {"steps": model.step_count, "time": model.time, "wall_seconds": wall,
                   "steps_per_second": steps / wall if wall > 0 else float("nan"),
                   "cells": g.ncells,
                   "cell_updates_per_second": g.ncells * steps / wall if wall > 0 else float("nan"),
                   "pressure_iterations_mean": float(np.mean(iterations)) if iterations else 0.0,
                   "pressure_iterations_max": int(max(iterations)) if iterations else 0}
        # the steps the run took (s) and what set them: a step far below the median is a flow the step
        # had to follow (a spray's air speed, a body's impact) or a sign of trouble
        summary["time_step"] = self.steps.summary()
        unit = "m^2 (m^3 per metre of depth)" if g.dimension == 2 else "m^3"
        if absorbs_liquid(model.bcs):
            summary["liquid_absorbed"] = float(model.liquid_absorbed)
            total = model.liquid_volume() + model.liquid_absorbed
            summary["liquid_absorbed_fraction"] = float(model.liquid_absorbed / total) if total > 0 else 0.0
            self.log(f"liquid taken out at absorbing open faces: {model.liquid_absorbed:.3g} {unit}, "
                     f"{100 * summary['liquid_absorbed_fraction']:.3f} % of the liquid")
        if model.waves is not None:
            # what the relaxation zones put in (+) or took out (-): the tank's volume balance is
            # liquid_volume(t) - liquid_volume(0) = liquid_relaxed (closed or periodic x ends)
            summary["liquid_relaxed"] = float(model.liquid_relaxed)
            self.log(f"liquid the wave zones added: {model.liquid_relaxed:.3g} {unit}")
        phases = getattr(model, "phase_seconds", {})
        if phases:
            summary["phase_seconds"] = {k: round(v, 3) for k, v in sorted(phases.items(), key=lambda kv: -kv[1])}
        if bodies:
            # the solid's sub-steps per fluid step, chosen from the two stable steps (docs/method.md section 2)
            summary["solid_substeps_mean"] = float(np.mean(substeps)) if substeps else 0.0
            summary["solid_substeps_max"] = int(max(substeps)) if substeps else 0
            summary["solid_particles"] = int(sum(b.particles.n for b in bodies))
            # the contact's largest overlaps (issue 32 bounds them at 0.1 spacing)
            summary["contact"] = {b.name: b.contact_summary() for b in bodies if b.contact is not None}
        if resumed_from is not None:
            summary["resumed_from"] = str(resumed_from)
        if bodies:
            self.log(f"bodies: {summary['solid_particles']} SPH particles; solid sub-steps per fluid step "
                     f"mean {summary['solid_substeps_mean']:.1f}, max {summary['solid_substeps_max']}")
        steps_taken = summary["time_step"]
        if steps_taken:
            self.log(f"time step: {describe_steps(steps_taken)}")
            if steps_taken["smallest_s"] < 0.1 * steps_taken["median_s"]:
                self.log("the step fell below a tenth of its median: the flow sped up somewhere (a spray's air, an "
                         "impact); see series.csv and the fields at that time")
        self.log(f"done: {summary['steps']} steps in {wall:.1f} s "
                 f"({summary['cell_updates_per_second']:.3g} cell-updates/s), "
                 f"pressure iterations mean {summary['pressure_iterations_mean']:.1f} max {summary['pressure_iterations_max']}")
        if self.out_dir is not None:
            atomic_write_text(self.out_dir / "summary.json", json.dumps(summary, indent=2) + "\n")
        return summary


def run_case(case, out_dir: Path, progress: bool = True, resume: bool = False,
             stop_after_steps: int | None = None) -> dict:
    """Build and run a validated case, writing case.toml, series.csv, fields/, figures/ and log.txt in out_dir.

    ``resume`` continues from the newest valid checkpoint in ``out_dir/checkpoints``;
    ``stop_after_steps`` stops (with a checkpoint, raising :class:`Interrupted`) at that step.
    The run picks its own kernel thread count (``numerics.threads``, or one thread on small grids)
    and gives the caller's back when it ends, so the runs and Models that follow in the same
    process compute as they would alone.
    """
    from .backend import set_threads
    caller_threads = set_threads(None)
    try:
        return _run_case(case, out_dir, progress, resume, stop_after_steps)
    finally:
        set_threads(caller_threads)


def _run_case(case, out_dir: Path, progress: bool, resume: bool, stop_after_steps: int | None) -> dict:
    """:func:`run_case` on the thread count the case picks."""
    from .cases.builder import build_model, build_probes
    from .config.loader import dump_case

    out_dir = Path(out_dir)
    out_dir.mkdir(parents=True, exist_ok=True)
    atomic_write_text(out_dir / "case.toml", dump_case(case))
    from .backend import SERIAL_BELOW_CELLS, SERIAL_BELOW_PARTICLES, set_threads
    nx, ny, nz = case.cells
    if case.numerics.threads is not None:
        set_threads(case.numerics.threads)
    elif nx * ny * nz < SERIAL_BELOW_CELLS:
        # small grids: waking threads for each of the solver's many short loops costs more than it saves
        set_threads(1)
    model = build_model(case)
    if model.bodies and case.numerics.threads is None:
        # the SPH sub-steps dominate a coupled run and scale with threads even where the fluid does not,
        # but not for small bodies (backend.SERIAL_BELOW_PARTICLES)
        import numba
        particles = sum(body.particles.n for body in model.bodies if body.solid is not None)
        model.numerics.solid_threads = 1 if particles < SERIAL_BELOW_PARTICLES else numba.config.NUMBA_NUM_THREADS
    t = case.time
    fields_interval = case.output.fields_interval
    if fields_interval is None:
        fields_interval = 10 * case.output.interval
    sim = Simulation(model, end=t.end, cfl=t.cfl, gas_cfl=t.gas_cfl, max_dt=t.max_dt, min_dt=t.min_dt,
                     adaptive=t.adaptive,
                     probes=build_probes(case), out_dir=out_dir, output_interval=case.output.interval,
                     fields_interval=fields_interval or None, float32_fields=case.output.float32_fields,
                     progress=progress, checkpoint_every=case.output.checkpoint_steps,
                     checkpoint_wall=case.output.checkpoint_wall, checkpoint_keep=case.output.checkpoint_keep,
                     resume=resume, stop_after_steps=stop_after_steps)
    if not resume:
        sim.log(f"case {case.name}: {case.description.splitlines()[0] if case.description else ''}")
    from threadpoolctl import threadpool_limits
    # BLAS on one thread: a run's BLAS calls are vector norms and small dense inverses, and
    # OpenBLAS threads a norm of more than ~10^4 entries, then spin-waits on the other core
    # (measured: a 192 x 192 dam break took 1.5x the wall time with a second core's worth of CPU)
    with threadpool_limits(limits=1, user_api="blas"):
        summary = sim.run()
    if model.bodies:
        from .post.body_figures import body_summary
        extra = body_summary(out_dir)
        summary.update(extra)
        if extra.get("strain_dominant_frequency_hz") is not None:
            sim.log(f"strain: dominant frequency {extra['strain_dominant_frequency_hz']:.1f} Hz "
                    f"({extra['strain_dominant_cycles']:.1f} cycles in the {1e3 * extra['strain_window_s']:.1f} ms "
                    f"after impact at t = {extra['impact_time_s']:.4g} s; drift below "
                    f"{extra['strain_drift_limit_hz']:.0f} Hz); largest |strain| {extra['max_abs_strain']:.3g} "
                    f"at gauge {extra['max_strain_gauge']} (t = {extra['max_strain_time_s']:.4g} s)")
        if extra.get("strain_frequency_warning"):
            sim.log(f"warning: strain: {extra['strain_frequency_warning']}")
    if case.references:
        from .post.references import describe, reference_summary
        summary["references"] = reference_summary(out_dir, case.references)
        for probe, entry in summary["references"].items():
            sim.log(describe(probe, entry))
    if case.profiles:
        from .post.references import describe_profile, profile_summary
        summary["profiles"] = profile_summary(out_dir, case.profiles)
        for name, entry in summary["profiles"].items():
            sim.log(describe_profile(name, entry))
    if case.waves is not None:
        from .post.wave_figures import describe as describe_waves, wave_summary
        summary["waves"] = wave_summary(out_dir)
        for line in describe_waves(summary["waves"]):
            sim.log(line)
    if model.bodies or case.references or case.profiles or case.waves is not None:
        # sim.run() wrote the run's own summary; the body, reference and profile entries join it once
        atomic_write_text(out_dir / "summary.json", json.dumps(summary, indent=2) + "\n")
    if case.output.figures:
        from .post.figures import make_run_figures
        summary["figures"] = [str(p) for p in make_run_figures(out_dir)]
    summary["out_dir"] = str(out_dir)
    return summary
