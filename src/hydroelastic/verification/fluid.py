"""Verification of the incompressible multiphase core: lid-driven cavity, Taylor-Green, hydrostatics."""
from __future__ import annotations

from importlib import resources

import numpy as np

from ..fluid.phases import PhaseProperties
from ..grid.boundary import BoundaryConditions, Outflow, Periodic, Wall
from ..grid.staggered import CENTRE, FACES, StaggeredGrid
from ..io.probes import sample
from ..model import Model, Numerics
from ..post.plotting import pyplot
from .base import Metric, VerificationResult, fitted_order, register


def _read_reference(name: str) -> tuple[list[str], np.ndarray]:
    """Columns and rows of a packaged reference CSV (comment lines start with '#')."""
    text = resources.files("hydroelastic.data").joinpath(name).read_text()
    lines = [ln for ln in text.splitlines() if ln and not ln.startswith("#")]
    header = lines[0].split(",")
    return header, np.array([[float(x) for x in ln.split(",")] for ln in lines[1:]])


# --- lid-driven cavity ------------------------------------------------------------------------------
def cavity_model(n: int, reynolds: float, dimension: int = 2, aspect: int = 1) -> Model:
    """Unit cavity (m), lid speed 1 m/s on y_high, density 1, viscosity 1/Re, no gravity.

    ``aspect``: box cells ``aspect`` times longer in x than in y (n cells along x, aspect n along y).
    """
    cells = (n, aspect * n, n if dimension == 3 else 1)
    grid = StaggeredGrid(cells, 1.0 / n if aspect == 1 else (1.0 / n, 1.0 / (aspect * n), 1.0 / n),
                         dimension=dimension)
    wall = Wall(slip=False)
    lid = Wall(slip=False, velocity=(1.0, 0.0, 0.0))
    bcs = BoundaryConditions(((wall, wall), (wall, lid), (wall, wall)))
    fluid = PhaseProperties(1.0, 1.0 / reynolds)
    model = Model(grid, bcs, fluid, fluid, numerics=Numerics(les=False))
    model.phi_liquid[grid.interior()] = 1.0
    model.initialise()
    return model


def run_to_steady(model: Model, cfl: float, t_max: float, tol: float = 1e-5, check_every: int = 50) -> float:
    """Step until the largest velocity change rate (m/s^2) falls below ``tol`` or ``t_max`` (s); returns t."""
    g = model.grid
    while model.time < t_max:
        before = model.velocity[0][g.interior(FACES[0])].copy()
        dt = model.stable_dt(cfl, 1.0)
        model.step(dt)
        if model.step_count % check_every == 0:
            rate = np.max(np.abs(model.velocity[0][g.interior(FACES[0])] - before)) / dt
            if rate < tol:
                break
    return model.time


def _cavity_profiles(model: Model):
    g = model.grid
    _, u_ref = _read_reference("ghia1982_u_vertical_centreline.csv")
    _, v_ref = _read_reference("ghia1982_v_horizontal_centreline.csv")
    zc = 0.5 if g.dimension == 3 else 0.5 * g.spacing[2]
    u = np.array([sample(g, model.velocity[0], FACES[0], (0.5, y, zc)) for y in u_ref[:, 0]])
    v = np.array([sample(g, model.velocity[1], FACES[1], (x, 0.5, zc)) for x in v_ref[:, 0]])
    return u_ref, v_ref, u, v



def plot_cavity(result: VerificationResult, path: str) -> None:
    """Centreline profiles u(y) and v(x) against Ghia et al. (1982) for each Reynolds number run."""
    plt = pyplot()
    runs = result.data["runs"]
    fig, axes = plt.subplots(1, 2, figsize=(10, 4.2))
    for run in runs:
        lab = f"Re {run['re']:.0f}, {run['n']}$^{run['dim']}$"
        axes[0].plot(run["u_dense"], run["dense"], "-", label=f"hydroelastic {lab}")
        axes[0].plot(run["u_ref"], run["y"], "o", mfc="none", label=f"Ghia 1982 Re {run['re']:.0f}")
        axes[1].plot(run["dense"], run["v_dense"], "-", label=f"hydroelastic {lab}")
        axes[1].plot(run["x"], run["v_ref"], "o", mfc="none", label=f"Ghia 1982 Re {run['re']:.0f}")
    axes[0].set_xlabel("u / U on x = 0.5"); axes[0].set_ylabel("y / L")
    axes[1].set_xlabel("x / L"); axes[1].set_ylabel("v / U on y = 0.5")
    for ax in axes:
        ax.grid(alpha=0.3); ax.legend(fontsize=7)
    fig.suptitle("lid-driven cavity against Ghia, Ghia & Shin (1982)")
    fig.tight_layout(); fig.savefig(path, dpi=110); plt.close(fig)


@register("lid-driven-cavity", "Re 100 (64^2) and Re 1000 (128^2) centreline profiles against Ghia et al. 1982",
          plot=plot_cavity)
def lid_driven_cavity(quick: bool) -> VerificationResult:
    """Run the cavity to steady state and compare centreline velocities with Ghia et al. (1982)."""
    result = VerificationResult("lid-driven-cavity")
    # (Re, n, dim, tolerance in units of U, t_max in L/U). Tolerances: the 0.02 U (Re 100, 64^2)
    # and 0.04 U (Re 1000, 128^2); the quick 32^2 Re 100 run is held to the same 0.02 U.
    plan = [(100.0, 32, 2, 0.02, 15.0)] if quick else [(100.0, 64, 2, 0.02, 25.0), (1000.0, 128, 2, 0.04, 60.0),
                                                        (100.0, 32, 3, None, 15.0)]
    col = {100.0: 1, 400.0: 2, 1000.0: 3}
    for re, n, dim, tol, t_max in plan:
        model = cavity_model(n, re, dim)
        t = run_to_steady(model, 0.4, t_max)
        u_ref, v_ref, u, v = _cavity_profiles(model)
        dev = max(np.max(np.abs(u - u_ref[:, col[re]])), np.max(np.abs(v - v_ref[:, col[re]])))
        key = f"Re{re:.0f}_{n}^{dim}_max_deviation"
        if tol is not None:
            result.metrics[key] = Metric(dev, 0.0, tol, kind="max", unit="U")
        else:
            # 3D cavity: a sensible profile means the primary vortex: u < 0 below the centre, lid-driven on top
            result.metrics[key + "_from_2D_Ghia"] = Metric(dev, 0.0, 0.15, kind="max", unit="U",
                                                            note="3D flow differs from 2D; sanity bound")
        result.notes.append(f"Re {re:.0f} on {n}^{dim}: steady at t = {t:.1f} L/U after {model.step_count} steps")
        g = model.grid
        zc = 0.5 if dim == 3 else 0.5 * g.spacing[2]
        dense = np.linspace(0.0, 1.0, 201)
        u_dense = [sample(g, model.velocity[0], FACES[0], (0.5, y, zc)) for y in dense]
        v_dense = [sample(g, model.velocity[1], FACES[1], (x, 0.5, zc)) for x in dense]
        result.data.setdefault("runs", []).append({"re": re, "n": n, "dim": dim, "y": u_ref[:, 0], "u": u,
                                                   "dense": dense, "u_dense": u_dense, "v_dense": v_dense,
                                                   "u_ref": u_ref[:, col[re]], "x": v_ref[:, 0], "v": v,
                                                   "v_ref": v_ref[:, col[re]]})
    return result


# --- Taylor-Green vortex --------------------------------------------------------------------------------
def taylor_green_model(n: int, nu: float, aspect: int = 1) -> Model:
    """Periodic [0, 2 pi]^2 (m) vortex u = -cos x sin y, v = sin x cos y (m/s), density 1, viscosity nu
    (``aspect``: cells that many times longer in x than in y)."""
    h = 2 * np.pi / n
    grid = StaggeredGrid((n, aspect * n, 1), h if aspect == 1 else (h, h / aspect), dimension=2)
    per = (Periodic(), Periodic())
    bcs = BoundaryConditions((per, per, (Wall(), Wall())))
    fluid = PhaseProperties(1.0, nu)
    model = Model(grid, bcs, fluid, fluid, numerics=Numerics(les=False))
    model.phi_liquid[grid.interior()] = 1.0
    x, y, _ = grid.mesh(FACES[0])
    model.velocity[0][grid.interior(FACES[0])] = -np.cos(x) * np.sin(y)
    x, y, _ = grid.mesh(FACES[1])
    model.velocity[1][grid.interior(FACES[1])] = np.sin(x) * np.cos(y)
    model.initialise()
    return model


def taylor_green_run(n: int, nu: float, t_end: float, dt: float,
                     aspect: int = 1) -> tuple[list[np.ndarray], list[np.ndarray]]:
    """Face velocities (m/s) after ``t_end`` (s) in steps of about ``dt`` (s), and the exact ones."""
    model = taylor_green_model(n, nu, aspect)
    steps = max(1, int(round(t_end / dt)))
    for _ in range(steps):
        model.step(t_end / steps)
    g = model.grid
    decay = np.exp(-2 * nu * model.time)
    x, y, _ = g.mesh(FACES[0])
    exact_u = -np.cos(x) * np.sin(y) * decay
    x, y, _ = g.mesh(FACES[1])
    exact_v = np.sin(x) * np.cos(y) * decay
    return [model.velocity[c][g.interior(FACES[c])].copy() for c in range(2)], [exact_u, exact_v]


def _max_error(a: list[np.ndarray], b: list[np.ndarray]) -> float:
    return float(max(np.max(np.abs(x - y)) for x, y in zip(a, b)))


def plot_taylor_green(result: VerificationResult, path: str) -> None:
    """Velocity error against resolution and against dt (log-log) with the fitted slopes."""
    plt = pyplot()
    d = result.data
    fig, axes = plt.subplots(1, 2, figsize=(10, 4))
    n = np.asarray(d["n"], dtype=float)
    axes[0].loglog(n, d["spatial_error"], "o-", label=f"dt -> 0 (Richardson), slope {d['spatial_order']:.2f}")
    axes[0].loglog(n, d["cfl_error"], "s-", label=f"dt = min(CFL {d['cfl']}, 0.2 dx^2/nu), slope {d['cfl_order']:.2f}")
    axes[0].loglog(n, d["spatial_error"][0] * (n / n[0]) ** -2.0, "k--", label="second order")
    axes[0].set_xlabel("cells per 2 pi"); axes[0].set_ylabel("max velocity error (m/s)")
    axes[0].set_title("Taylor-Green: convergence with the grid")
    axes[1].loglog(d["dt"][:-1], d["temporal_change"], "^-",
                   label=f"|u(dt) - u(dt/2)|, slope {d['temporal_order']:.2f}")
    axes[1].set_xlabel("dt (s)"); axes[1].set_ylabel("max velocity change (m/s)")
    axes[1].set_title(f"convergence in time ({d['n_time']}^2 cells)")
    for ax in axes:
        ax.grid(alpha=0.3, which="both"); ax.legend(fontsize=8)
    fig.tight_layout(); fig.savefig(path, dpi=110); plt.close(fig)


@register("taylor-green", "2D Taylor-Green vortex decay: spatial order 2 +- 0.25, temporal order reported",
          plot=plot_taylor_green)
def taylor_green(quick: bool) -> VerificationResult:
    """Spatial order with the time error removed by Richardson extrapolation in dt; temporal order.

    nu = 0.5 m^2/s (Re = U L / nu = 2, decay exp(-2 nu t) = 0.61 at t = 0.5 s): at smaller nu the
    second-order viscous error and the third-order CIP error (measured alone at nu = 0: order 2.8)
    have opposite signs and cancel on coarse grids, so the fitted slope on 16-64 cells is not yet
    asymptotic (nu = 0.1: slopes 1.1 then 1.6 from 32 to 64 to 128 cells).  dt is kept below
    0.2 dx^2 / nu (explicit viscosity is stable below dx^2 / (4 nu)) and at most 4 ms.
    """
    result = VerificationResult("taylor-green")
    nu = 0.5
    t_end = 0.5
    cfl = 0.2
    ns = [16, 32, 64] if quick else [32, 64, 128]
    spatial, at_cfl = [], []
    for n in ns:
        dx = 2 * np.pi / n
        dt = min(4e-3, 0.2 * dx * dx / nu)
        coarse, exact = taylor_green_run(n, nu, t_end, dt)
        fine, _ = taylor_green_run(n, nu, t_end, dt / 2)
        # the fractional step is first order in time: 2 u(dt/2) - u(dt) cancels that error
        extrapolated = [2 * f - c for f, c in zip(fine, coarse)]
        spatial.append(_max_error(extrapolated, exact))
        dt_cfl = min(cfl * dx, 0.2 * dx * dx / nu)
        at_cfl.append(_max_error(taylor_green_run(n, nu, t_end, dt_cfl)[0], exact))
    order = fitted_order(ns, spatial)
    cfl_order = fitted_order(ns, at_cfl)
    result.metrics["spatial_order"] = Metric(order, 2.0, 0.25, kind="abs")
    n_time = 32 if quick else 64
    # the largest step at half the explicit viscous limit dx^2 / (4 nu), then halved three times
    dt0 = 0.5 * (2 * np.pi / n_time) ** 2 / (4 * nu)
    dts = [dt0 / 2 ** i for i in range(4)]
    runs = [taylor_green_run(n_time, nu, t_end, dt)[0] for dt in dts]
    change = [_max_error(runs[i], runs[i + 1]) for i in range(len(dts) - 1)]
    torder = float(np.polyfit(np.log(dts[:-1]), np.log(change), 1)[0])
    # stated, not gated tightly: the fractional step (explicit advection and viscosity, then
    # projection) is first order in time
    result.metrics["temporal_order"] = Metric(torder, 1.0, 0.25, kind="abs")
    # dt = min(CFL 0.2 dx, 0.2 dx^2 / nu): at nu = 0.5 the viscous limit binds on every grid here
    # (0.2 dx^2 / nu < 0.2 dx for dx < 2 pi / 16 ... at 16 cells 0.062 < 0.079), so dt falls as dx^2
    # and the first-order time error with it: the whole error is O(dx^2), order 2 +- 0.25 as in space
    result.metrics["time_step_limited_order"] = Metric(cfl_order, 2.0, 0.25, kind="abs",
                                                       note="dt = min(CFL 0.2, 0.2 dx^2/nu) ~ dx^2: order 2")
    result.data.update({"n": ns, "spatial_error": spatial, "spatial_order": order, "cfl_error": at_cfl,
                        "cfl_order": cfl_order, "cfl": cfl, "dt": dts, "temporal_change": change,
                        "temporal_order": torder, "n_time": n_time})
    result.notes.append(f"spatial errors {['%.3g' % e for e in spatial]} m/s; temporal order {torder:.2f} "
                        f"(first-order fractional step), order with dt refined with the grid {cfl_order:.2f}")
    return result


# --- hydrostatics -----------------------------------------------------------------------------------
def hydrostatic_model(n: int, dimension: int, aspect: int = 1) -> tuple[Model, float, float]:
    """Tank 0.5 m wide, 1 m high, water (1000 kg/m^3) to 0.5 m under air (1.2 kg/m^3), open top at 0 Pa.

    n cells up; ``aspect``: cells that many times wider than tall.
    """
    width, height, depth = 0.5, 1.0, 0.5
    dx = height / n
    nx = int(round(width / (aspect * dx)))
    cells = (nx, n, 1) if dimension == 2 else (nx, nx, n)
    h = dx if aspect == 1 else ((aspect * dx, dx, aspect * dx) if dimension == 2 else (aspect * dx,) * 2 + (dx,))
    grid = StaggeredGrid(cells, h, dimension=dimension)
    wall = Wall(slip=False)
    vert = dimension - 1
    faces = [(wall, wall), (wall, wall), (wall, wall)]
    faces[vert] = (wall, Outflow(0.0))
    bcs = BoundaryConditions(tuple(faces))
    gravity = [0.0, 0.0, 0.0]
    gravity[vert] = -9.81
    air = PhaseProperties(1.2, 1.8e-5, sound_speed=340.0)
    water = PhaseProperties(1000.0, 1.0e-3)
    model = Model(grid, bcs, air, water, gravity=tuple(gravity), numerics=Numerics(les=True))
    coords = grid.mesh(CENTRE)
    model.phi_liquid[grid.interior()] = (coords[vert] < depth).astype(float)
    model.initialise()
    return model, depth, height


@register("hydrostatic", "water under air (1000:1) at rest for 1 s: spurious velocity and bottom pressure, 2D/3D")
def hydrostatic(quick: bool) -> VerificationResult:
    """Still water under air: spurious speed <= poisson_rtol g t and bottom pressure rho g h to 4 n eps."""
    result = VerificationResult("hydrostatic")
    plan = [(40, 2, 0.2), (16, 3, 0.1)] if quick else [(100, 2, 1.0), (32, 3, 1.0)]
    for n, dim, t_end in plan:
        model, depth, height = hydrostatic_model(n, dim)
        g = model.grid
        umax = 0.0
        while model.time < t_end - 1e-12:
            dt = min(model.stable_dt(0.25, 1e-2), t_end - model.time)
            model.step(dt)
            umax = max(umax, model.max_speed())
        vert = dim - 1
        # bottom pressure: mean over the bottom row of cells, extrapolated to the floor with rho g dx/2
        sl = list(g.interior())
        sl[vert] = g.halo[vert]
        p_row = float(np.mean(model.pressure[tuple(sl)]))
        p_floor = p_row + 1000.0 * 9.81 * 0.5 * g.spacing[vert]
        exact = 1000.0 * 9.81 * depth + 1.2 * 9.81 * (height - depth)
        tag = f"{dim}D_{n}"
        # the pressure gradient balances gravity to the Poisson solve's tolerance: a step leaves at most
        # poisson_rtol of the velocity g dt it removes, so over t_end at most poisson_rtol g t_end
        # (2e-8 m/s quick, 1e-7 full); a discretely unbalanced scheme leaves currents many orders above
        speed_bound = model.numerics.poisson_rtol * 9.81 * t_end
        result.metrics[f"{tag}_max_spurious_speed"] = Metric(umax, 0.0, speed_bound, kind="max", unit="m/s")
        # the hydrostatic column is a sum over the n cells below the surface: round-off of a recursive
        # sum of n terms (each a product and an add) is at most about 2 n eps; 4 n eps stated, while an
        # inconsistent density or gravity average at the interface errs by O(dx) (1e-2 here)
        rows = g.cells[vert]
        result.metrics[f"{tag}_bottom_pressure_rel_error"] = Metric(
            abs(p_floor - exact) / exact, 0.0, 4 * rows * float(np.finfo(float).eps), kind="max",
            note=f"4 n eps, n = {rows} cells high")
        result.notes.append(f"{dim}D {g.cells}: bottom {p_floor:.3f} Pa vs {exact:.3f} Pa, {model.step_count} steps")
    return result
