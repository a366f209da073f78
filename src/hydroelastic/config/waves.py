"""The ``[waves]`` table: a wave tank's regular wave, its current and its relaxation zones (SI units).

The still water fills the tank to ``depth`` above the domain's floor (its lower vertical coordinate)
and flows with the ``current`` along +x; the generation zone at the x_low end makes the wave, the
absorption zone at the x_high end takes it out (``waves/relaxation.py``). The checks here need the
whole case (the grid, the domain, the boundaries): :func:`wave_problems`.
"""
from __future__ import annotations

import math
from typing import Any, Literal

import numpy as np

from .common import NO_VALUE, SpecModel, short_float, spec_field

#: fewest cells per wavelength and per wave height a case may ask for: below about ten cells per
#: wavelength the CIP step damps a wave within a wavelength or two, and below two cells per height
#: the surface cannot be told from the smeared interface (three cells wide)
MIN_CELLS_PER_WAVELENGTH = 10
MIN_CELLS_PER_HEIGHT = 2
#: default ramp of the generated wave from still water, in wave periods at a fixed point
DEFAULT_RAMP_PERIODS = 2.0


class WavesSpec(SpecModel):
    """A regular wave made in the tank by relaxation zones, on an optional uniform current."""

    theory: Literal["airy", "stokes2", "stream-function"] = spec_field(
        "stream-function", unit="", doc="wave theory of the generated wave: 'airy' (linear), 'stokes2' (second-order "
        "Stokes) or 'stream-function' (Fenton's fully nonlinear steady wave, right for steep waves)")
    height: float = spec_field(unit="m", doc="wave height H, crest to trough; at most the breaking height of the "
                               "wave's length and depth", gt=0)
    length: float | None = spec_field(None, unit="m", doc="wavelength lambda (give it or period)", gt=0)
    period: float | None = spec_field(None, unit="s", doc="intrinsic wave period, in a frame moving with the "
                                      "current (give it or length); a gauge fixed in the tank sees the Doppler-"
                                      "shifted lambda / (c + U)", gt=0)
    depth: float = spec_field(unit="m", doc="still-water depth above the domain's floor (its lower vertical "
                              "coordinate); the tank is filled with still water to it", gt=0)
    current: float = spec_field(0.0, unit="m/s", doc="uniform current U along +x carried through the tank (the "
                                "frame of a ship towed against the waves); needs periodic x boundaries")
    ramp_time: float | None = spec_field(None, unit="s", doc="time over which the generated wave grows from still "
                                         f"water; default {DEFAULT_RAMP_PERIODS:g} periods at a fixed point", ge=0)
    generation_length: float = spec_field(1.0, unit="wavelengths", doc="length of the generation zone at x_low",
                                          gt=0)
    absorption_length: float = spec_field(2.0, unit="wavelengths", doc="length of the absorption zone at x_high",
                                          gt=0)
    order: int | None = spec_field(None, unit="1", doc="Fourier modes of the stream-function wave; default: "
                                   "enough for its steepness", ge=2, le=64)

    def make(self, gravity: float):
        """The wave (:func:`hydroelastic.waves.theory.make_wave`) this table describes."""
        from ..waves.theory import make_wave
        return make_wave(self.theory, self.height, self.depth, period=self.period, length=self.length,
                         current=self.current, order=self.order, gravity=gravity)


def wave_problems(case) -> list[tuple[str, Any, str]]:
    """What in a case keeps its ``[waves]`` table from making a tank: (key, value, message) per problem."""
    w = case.waves
    if w is None:
        return []
    if (w.length is None) == (w.period is None):
        return [("waves.length", NO_VALUE, "give exactly one of waves.length and waves.period")]
    d, lo, hi = case.domain.dimension, case.domain.lower, case.domain.upper
    problems: list[tuple[str, Any, str]] = []
    if "liquid" not in case.phases:
        problems.append(("waves", NO_VALUE, "a wave tank needs a liquid in [[fluids]]"))
    gravity = case.domain.gravity or []
    g = -gravity[d - 1] if len(gravity) == d else 0.0
    if len(gravity) != d or g <= 0 or any(c != 0 for c in gravity[:d - 1]):
        problems.append(("domain.gravity", gravity, f"a wave tank needs gravity along -{'yz'[d - 2]} only"))
        return problems
    if case.numerics.free_surface_particles:
        problems.append(("numerics.free_surface_particles", True, "the relaxation zones of [waves] set the liquid "
                         "fraction, which the particles' correction would undo: set it false"))
    height = hi[d - 1] - lo[d - 1]
    if w.depth + w.height >= height:
        problems.append(("waves.depth", w.depth, f"the still water ({short_float(w.depth)} m) and the wave height "
                         f"({short_float(w.height)} m) must fit below the domain's top ({short_float(height)} m "
                         "above its floor)"))
    if w.current != 0:
        for face in ("x_low", "x_high"):
            spec = getattr(case.boundaries, face, None)
            if getattr(spec, "type", "wall") != "periodic":
                problems.append((f"boundaries.{face}", NO_VALUE, "a current through the tank (waves.current) "
                                 "needs periodic x boundaries: the zones hold the water at both ends"))
                break
    try:
        with np.errstate(all="ignore"):  # an extreme number is reported below, not warned about
            wave = w.make(g)
    except ValueError as error:
        problems.append(("waves.height" if "height" in str(error) else "waves", NO_VALUE, str(error)))
        return problems
    with np.errstate(all="ignore"):
        return problems + _fit_problems(case, wave)


def _fit_problems(case, wave) -> list[tuple[str, Any, str]]:
    """The zones fit in the tank; enough cells per wavelength and per height."""
    w, lo, hi = case.waves, case.domain.lower, case.domain.upper
    problems: list[tuple[str, Any, str]] = []
    tank = hi[0] - lo[0]
    zones = (w.generation_length + w.absorption_length) * wave.length
    if zones >= tank:
        problems.append(("waves.absorption_length", w.absorption_length, f"the zones ({short_float(w.generation_length)}"
                         f" + {short_float(w.absorption_length)} wavelengths = {short_float(zones)} m) do not fit in "
                         f"the tank ({short_float(tank)} m along x)"))
    spacing = case.spacing
    dx, dz = spacing[0], spacing[case.domain.dimension - 1]  # along the wave, and vertical
    along, up = ("dx", "dz") if case.domain.dimension == 3 else ("dx", "dy")
    if wave.length / dx < MIN_CELLS_PER_WAVELENGTH:
        problems.append(("grid.dx", case.grid.dx, f"gives {wave.length / dx:.3g} cells per wavelength "
                         f"({short_float(wave.length)} m); a wave needs at least {MIN_CELLS_PER_WAVELENGTH}: "
                         f"{along} <= {short_float(wave.length / MIN_CELLS_PER_WAVELENGTH)} m"))
    if w.height / dz < MIN_CELLS_PER_HEIGHT:
        problems.append(("grid.dx", case.grid.dx, f"gives {w.height / dz:.3g} cells per wave height "
                         f"({short_float(w.height)} m); a wave needs at least {MIN_CELLS_PER_HEIGHT}: {up} <= "
                         f"{short_float(w.height / MIN_CELLS_PER_HEIGHT)} m"))
    if not math.isfinite(wave.length):
        problems.append(("waves", NO_VALUE, "the wave has no finite length"))
    return problems
