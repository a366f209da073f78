"""Verification problem ``cip-advection``: order of accuracy of CIP (M3) in 1D/2D/3D and a square wave.

All problems are periodic on the unit line / square / cube with cell-centred points;
the halos are filled here by a local periodic copy (the project's halo module is not
used so that this check depends on the CIP kernels alone). Smooth problems start from
the exact gradient, so the measured order is that of the scheme, not of the
initialisation; the square wave starts from central differences, as a solver would.
"""
from __future__ import annotations

import numpy as np

from ..backend import FLOAT
from ..fluid.cip import central_gradient, cip_advect
from ..post.plotting import pyplot
from .base import Metric, VerificationResult, fitted_order, register

#: Halo width of the CIP stencils in x, y (and z in 3D).
HALO = 2


def fill_periodic(a: np.ndarray, halo: tuple[int, int, int]) -> None:
    """Fill the halos of a field (shape S or (3, *S)) by periodic copy, axis by axis (edges and corners too)."""
    for axis, h in enumerate(halo):
        if h == 0:
            continue
        ax = a.ndim - 3 + axis
        n = a.shape[ax] - 2 * h
        # Modular source index: works even when the interior is thinner than the halo (n = 1).
        source = h + (np.arange(a.shape[ax]) - h) % n
        a[...] = np.take(a, source, axis=ax)


class PeriodicBox:
    """Cell-centred periodic unit box with n = (nx, ny, nz) cells (nz = 1: 2D, no z halo)."""

    def __init__(self, n: tuple[int, int, int]):
        self.n = tuple(int(v) for v in n)
        self.dim = 3 if self.n[2] > 1 else 2
        self.sz = 1 if self.dim == 3 else 0
        self.halo = (HALO, HALO, HALO if self.dim == 3 else 0)
        self.dx = 1.0 / self.n[0]
        self.shape = tuple(nn + 2 * h for nn, h in zip(self.n, self.halo))
        self.lo = self.halo
        self.hi = tuple(h + nn for h, nn in zip(self.halo, self.n))
        self.interior = tuple(slice(l, h) for l, h in zip(self.lo, self.hi))
        # Storage-index coordinates of the centres (halo points included), x = (i - g + 1/2) dx.
        axes = [(np.arange(s) - h + 0.5) * self.dx for s, h in zip(self.shape, self.halo)]
        self.x = np.meshgrid(*axes, indexing="ij")

    def fill(self, *arrays: np.ndarray) -> None:
        """Periodic halos for each array."""
        for a in arrays:
            fill_periodic(a, self.halo)

    def constant(self, value: float) -> np.ndarray:
        """A uniform field of the storage shape."""
        return np.full(self.shape, value, dtype=FLOAT)


def advect_periodic(box: PeriodicBox, f: np.ndarray, grad: np.ndarray, velocity, dt: float, steps: int,
                    clip_range=None) -> None:
    """Advance f, grad in place by `steps` CIP steps (dt in s) in a steady velocity (three m/s fields or constants)."""
    ua, va, wa = (np.ascontiguousarray(np.broadcast_to(v, box.shape), dtype=FLOAT) for v in velocity)
    for step in range(steps):
        box.fill(f, grad)
        # Alternate the sweep order so that the splitting is symmetric over two steps.
        cip_advect(f, grad, ua, va, wa, dt, box.dx, box.lo, box.hi, box.sz, clip_range=clip_range,
                   reverse=bool(step % 2))


def _sin4(x):
    """sin^4(pi x) and its derivative: a smooth periodic bump on the unit line."""
    s, c = np.sin(np.pi * x), np.cos(np.pi * x)
    return s ** 4, 4.0 * np.pi * s ** 3 * c


def _steps(box: PeriodicBox, speed: float, cfl: float, duration: float = 1.0) -> tuple[int, float]:
    """Number of steps and dt (s) covering `duration` at CFL <= cfl for the largest speed (m/s)."""
    steps = int(np.ceil(duration * speed / (cfl * box.dx)))
    return steps, duration / steps


def _smooth_error(n: tuple[int, int, int], velocity, cfl: float) -> float:
    """RMS error after one unit of time of the product of sin^4 bumps advected at a constant `velocity` (periodic)."""
    box = PeriodicBox(n)
    dim = box.dim if n[1] > 1 else 1
    steps, dt = _steps(box, max(abs(v) for v in velocity), cfl)

    def exact(shift):
        parts = [_sin4(box.x[d] - shift[d]) for d in range(dim)]
        f = np.prod([p[0] for p in parts], axis=0)
        grad = np.zeros((3, *box.shape), dtype=FLOAT)
        for d in range(dim):
            grad[d] = np.prod([p[1] if e == d else p[0] for e, p in enumerate(parts)], axis=0)
        return np.ascontiguousarray(f, dtype=FLOAT), grad

    f, grad = exact((0.0, 0.0, 0.0))
    advect_periodic(box, f, grad, velocity, dt, steps)
    f_exact, _ = exact(tuple(v * dt * steps for v in velocity))
    return float(np.sqrt(np.mean((f[box.interior] - f_exact[box.interior]) ** 2)))


def _rotation_error(n: int, cfl: float, turns: float = 0.5, sigma: float = 0.08) -> float:
    """RMS error of a Gaussian bump after `turns` solid-body revolutions (variable velocity: exercises the g source)."""
    box = PeriodicBox((n, n, 1))
    x, y = box.x[0] - 0.5, box.x[1] - 0.5  # about the box centre
    omega = 2.0 * np.pi  # rad/s: one revolution per unit time, counter-clockwise

    def bump(angle):
        cx, cy = -0.2 * np.sin(angle), 0.2 * np.cos(angle)  # exp(-r2) < 1e-6 at the box edge: periodic halos do
        f = np.exp(-((x - cx) ** 2 + (y - cy) ** 2) / sigma ** 2)
        grad = np.zeros((3, *box.shape), dtype=FLOAT)
        grad[0], grad[1] = -2.0 * (x - cx) / sigma ** 2 * f, -2.0 * (y - cy) / sigma ** 2 * f
        return f, grad

    f, grad = bump(0.0)
    steps, dt = _steps(box, omega * np.sqrt(0.5), cfl, duration=turns)  # fastest at the corners
    advect_periodic(box, f, grad, (-omega * y, omega * x, 0.0), dt, steps)
    exact, _ = bump(omega * turns)
    return float(np.sqrt(np.mean((f[box.interior] - exact[box.interior]) ** 2)))


def square_wave(n: int = 200, width: int = 20, cfl: float = 0.2, steps: int = 1000, clip_range=None):
    """Square wave of `width` cells on a periodic line of n cells after `steps` CIP steps: (x, exact, f)."""
    box = PeriodicBox((n, 1, 1))
    f = box.constant(0.0)
    start = n // 2 - width // 2
    f[HALO + start:HALO + start + width, :, :] = 1.0
    box.fill(f)
    exact = f.copy()
    # The solver initialises the gradient by central differences; so does this check.
    grad = central_gradient(f, box.dx, box.lo, box.hi, box.sz)
    dt = cfl * box.dx  # unit speed
    advect_periodic(box, f, grad, (1.0, 0.0, 0.0), dt, steps, clip_range=clip_range)
    line = (box.interior[0], HALO, 0)
    return box.x[0][line], exact[line], f[line]


def upwind_square_wave(exact: np.ndarray, cfl: float, steps: int) -> np.ndarray:
    """First-order upwind on the same periodic square wave (the comparison, not CIP)."""
    f = exact.copy()
    for _ in range(steps):
        f -= cfl * (f - np.roll(f, 1))
    return f


def _relative_l1(f, exact) -> float:
    return float(np.sum(np.abs(f - exact)) / np.sum(np.abs(exact)))


@register("cip-advection", "CIP advection (M3): order on smooth 1D/2D/3D profiles, square wave vs exact",
          plot=lambda result, png: plot(result, png))
def run(quick: bool) -> VerificationResult:
    """Run the CIP checks: fitted orders in 1D, 2D, 3D (and a 2D rotation), square-wave error and overshoot."""
    result = VerificationResult("cip-advection")
    cfl = 0.3
    fine = (32, 64, 128) if quick else (64, 128, 256)
    cases = {  # name: (resolutions N, error(N), what)
        "1d": (fine, lambda n: _smooth_error((n, 1, 1), (1.0, 0.0, 0.0), cfl), "sin^4 at u = 1"),
        "2d": (fine, lambda n: _smooth_error((n, n, 1), (1.0, 0.5, 0.0), cfl), "sin^4 x sin^4 at (1, 0.5)"),
        "3d": ((16, 24, 32) if quick else (24, 32, 48), lambda n: _smooth_error((n, n, n), (1.0, 0.5, 0.25), cfl),
               "sin^4 x sin^4 x sin^4 at (1, 0.5, 0.25)"),
        "2d_rotation": ((32, 48, 64) if quick else (64, 128, 256), lambda n: _rotation_error(n, cfl),
                        "Gaussian bump, half a solid-body revolution"),
    }
    for name, (resolutions, error, what) in cases.items():
        errors = [error(n) for n in resolutions]
        result.data[f"{name}_resolutions"] = np.array(resolutions)
        result.data[f"{name}_errors"] = np.array(errors)
        result.metrics[f"order_{name}"] = Metric(
            fitted_order(resolutions, errors), 3.0, 2.5, kind="min",
            note=f"fitted slope of the RMS error, {what}, N {resolutions}, CFL {cfl}")

    n, width, square_cfl, steps = 200, 20, 0.2, 1000  # cheap: the same in quick and full
    x, exact, f = square_wave(n, width, square_cfl, steps)
    upwind = upwind_square_wave(exact, square_cfl, steps)
    l1, l1_upwind = _relative_l1(f, exact), _relative_l1(upwind, exact)
    overshoot = max(f.max() - 1.0, -f.min())  # jump is 1
    result.metrics["square_wave_l1"] = Metric(l1, 0.137, 0.16, kind="max",
                                              note="relative L1 error, N 200, width 20, CFL 0.2, 1000 steps")
    result.metrics["square_wave_overshoot"] = Metric(overshoot, 0.055, 0.07, kind="max",
                                                     note="max over/undershoot as a fraction of the jump")
    result.notes.append(f"first-order upwind on the same square wave: relative L1 {l1_upwind:.3f} "
                        f"(reference 0.948; not gated)")
    result.data.update(square_x=x, square_exact=exact, square_cip=f, square_upwind=upwind,
                       square_l1=l1, square_l1_upwind=l1_upwind, square_range=(float(f.min()), float(f.max())))
    return result


def plot(result: VerificationResult, png_path: str) -> None:
    """Draw (a) error against resolution with fitted slopes, (b) the square wave after 1000 steps."""
    plt = pyplot()

    d = result.data
    fig, (ax_a, ax_b) = plt.subplots(1, 2, figsize=(12, 4.8), constrained_layout=True)
    for name, marker, label in (("1d", "o", "1D"), ("2d", "s", "2D diagonal"), ("3d", "^", "3D diagonal"),
                                ("2d_rotation", "D", "2D rotation")):
        res, err = d[f"{name}_resolutions"], d[f"{name}_errors"]
        order = result.metrics[f"order_{name}"].value
        ax_a.loglog(res, err, marker + "-", label=f"{label}: slope {order:.2f}")
    res = d["1d_resolutions"]
    guide = d["1d_errors"][0] * (res / res[0]) ** -3.0
    ax_a.loglog(res, guide, "k--", lw=1, label="slope 3")
    ax_a.set_xlabel("cells per unit length N")
    ax_a.set_ylabel("RMS error after one unit of time")
    ax_a.set_title("(a) smooth advection, CFL 0.3")
    ax_a.grid(True, which="both", alpha=0.3)
    ax_a.legend()

    x = d["square_x"]
    ax_b.plot(x, d["square_exact"], "k-", lw=1.5, label="exact")
    ax_b.plot(x, d["square_cip"], "C0.-", ms=3, label=f"CIP (L1 {d['square_l1']:.3f})")
    ax_b.plot(x, d["square_upwind"], "C3--", lw=1, label=f"1st-order upwind (L1 {d['square_l1_upwind']:.3f})")
    ax_b.set_xlim(0.3, 0.7)
    ax_b.set_xlabel("x")
    ax_b.set_ylabel("f")
    lo, hi = d["square_range"]
    ax_b.set_title(f"(b) square wave, N 200, CFL 0.2, 1000 steps; CIP range [{lo:.3f}, {hi:.3f}]")
    ax_b.grid(True, alpha=0.3)
    ax_b.legend(loc="upper right", fontsize=9)
    fig.savefig(png_path, dpi=120)
    plt.close(fig)
