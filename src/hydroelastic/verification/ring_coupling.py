"""Verification of the elastic coupling: a ring's n = 2 ringing in water and in air (docs/method.md M4, M12).

- ``elastic-ring-wet``: the free elastic ring in its n = 2 mode, submerged (water inside and
  outside): its frequency over the in-vacuo one against the potential-flow added-mass ratio.

- ``ring-in-air``: cylinder-entry's PVC ring ringing in air on the grid against its in-vacuo
  frequency and amplitude.

Wet ring: both versions run with the elastic predictor (``numerics.elastic_predictor``: the ring
enters M4 with the velocity its own stresses give it over the step); without it the grid lags the
wall's elastic motion and under-counts the water's added mass.

Measured studies: docs/notes/ring-coupling.md (the rings in air and water).
"""
from __future__ import annotations

import math

import numpy as np

from ..model import Numerics
from ..post.plotting import pyplot
from ..solid import shapes
from .base import Metric, VerificationResult, progress, register
from .coupling_setup import tank

# --- elastic ring, wet ---------------------------------------------------------------------------------

RING_R, RING_E, RING_NU, RING_RHO = 0.1, 2.0e6, 0.3975, 1000.0


def wet_ratio_theory(radius: float, thickness: float, n: int = 2, rho_s: float = RING_RHO,
                     rho_f: float = 1000.0, sides: int = 2) -> float:
    """omega_wet / omega_dry of a thin ring's mode n with water on ``sides`` sides (potential flow).

    ../shared/reference/README.md gives one side: [1 + rho_f R n / (rho_s h (n^2 + 1))]^(-1/2); the
    interior and the exterior potential each add rho_f R / n per unit length to the mode's
    radial mass, so water on both sides doubles the added term.
    """
    return (1.0 + sides * rho_f * radius * n / (rho_s * thickness * (n * n + 1))) ** -0.5


def _ring_in_its_mode(radius: float, thickness: float, rho: float, spacing: float, middle: float, speed: float):
    """SPH ring (mid-wall radius, wall in m) centred at (middle, middle) m with the n = 2 mode's velocity (m/s).

    Radial speed ``speed`` cos 2 theta and the hoop component that keeps the mode inextensional.
    Returns the particles and their n = 2 modal displacement (m): a function of their current positions,
    the mass-weighted cos 2 theta projection of the change of radius about the centre of mass.
    """
    from ..solid import ParticleSet
    centre = np.array([middle, middle])
    pos, vol = shapes.annulus(centre, radius - 0.5 * thickness, radius + 0.5 * thickness, spacing)
    particles = ParticleSet.from_positions(pos, vol, rho, spacing)
    rel = pos - centre
    theta = np.arctan2(rel[:, 1], rel[:, 0])
    radial = np.stack([np.cos(theta), np.sin(theta)], axis=1)
    hoop = np.stack([-np.sin(theta), np.cos(theta)], axis=1)
    particles.velocities[:] = speed * (np.cos(2 * theta)[:, None] * radial - np.sin(2 * theta)[:, None] * hoop / 2)
    weight = particles.mass * np.cos(2 * theta)
    norm = np.sum(weight * np.cos(2 * theta))
    r0 = np.linalg.norm(rel, axis=1)

    def modal() -> float:
        now = particles.positions - particles.centre_of_mass()
        return float(np.sum(weight * (np.linalg.norm(now, axis=1) - r0)) / norm)

    return particles, modal


def _modal_history(clock, advance, t_end: float, modal_displacement) -> tuple[np.ndarray, np.ndarray]:
    """Times (s) and modal displacements (m) from rest at t = 0, calling ``advance()`` until clock.time >= t_end."""
    times, modal = [0.0], [0.0]
    while clock.time < t_end - 1e-12:
        advance()
        times.append(clock.time)
        modal.append(modal_displacement())
    return np.array(times), np.array(modal)


def _zero_crossings(t: np.ndarray, a: np.ndarray) -> np.ndarray:
    """Times (s) where the sampled signal a(t) changes sign, linearly interpolated."""
    s = np.nonzero(a[:-1] * a[1:] < 0.0)[0]
    return t[s] - a[s] * (t[s + 1] - t[s]) / (a[s + 1] - a[s])


def ring_mode(thickness: float, layers: int, wet: bool, dx: float, periods: float, speed: float = 0.02) -> dict:
    """n = 2 ring (R = 0.1 m) started in its ovalling mode, dry (solid alone) or wet; its frequency (Hz)."""
    from ..coupling.bodies import Body
    from ..solid import Material, SPHSolid
    material = Material(RING_RHO, RING_E, RING_NU)
    spacing = thickness / layers
    length = 6.0 * RING_R
    particles, modal_displacement = _ring_in_its_mode(RING_R, thickness, RING_RHO, spacing, 0.5 * length, speed)
    solid = SPHSolid(particles, material)
    # in vacuo: thin-ring (Hoppe) estimate, plane strain, to size the run
    e_plane = RING_E / (1 - RING_NU ** 2)
    f_dry = math.sqrt(e_plane * thickness ** 3 / 12 * 36 / (RING_RHO * thickness * RING_R ** 4 * 5)) / (2 * math.pi)
    f_guess = f_dry * (wet_ratio_theory(RING_R, thickness) if wet else 1.0)
    model = None
    if wet:
        model = tank([length, length], dx, water_level=None, gravity=False)
        model.add_body(Body("ring", "elastic", particles, solid.h, solid=solid))
        model.initialise()
    sample = 1.0 / (f_guess * 100.0)

    def advance():
        if wet:
            target = model.time + sample
            while model.time < target - 1e-12:
                model.step(min(model.stable_dt(0.25, sample), target - model.time))
        else:
            solid.advance(sample)

    label = f"ring h = {thickness:g} m, {'wet' if wet else 'dry'}"
    progress(f"{label}: {periods:g} periods of about {1e3 / f_guess:.3g} ms"
             + (f" on {' x '.join(map(str, model.grid.cells[:2]))} cells" if wet else ""))
    t, a = _modal_history(model if wet else solid, advance, periods / f_guess, modal_displacement)
    progress(f"{label}: done")
    crossings = _zero_crossings(t, a)
    # started at zero displacement with the mode's velocity: it returns through zero every half period
    period = float(crossings[1]) if len(crossings) >= 2 else 2.0 * float(crossings[0]) if len(crossings) else math.nan
    return {"wet": wet, "t": t, "modal": a, "frequency": 1.0 / period, "particles": particles.n}


def plot_wet_ring(result: VerificationResult, path: str) -> None:
    """Modal displacement of the dry and the wet ring, time in units of the dry period."""
    plt = pyplot()
    fig, ax = plt.subplots(figsize=(6.5, 3.8))
    dry = result.data["dry"]
    for r in (dry, result.data["wet"]):
        ax.plot(r["t"] * dry["frequency"], r["modal"] / np.max(np.abs(r["modal"])),
                label=f"{'wet' if r['wet'] else 'in vacuo'}: {r['frequency']:.2f} Hz")
    ax.set_xlabel("t f_dry")
    ax.set_ylabel("n = 2 radial displacement (normalised)")
    ax.set_title(f"ring n = 2, wet / dry {result.metrics['frequency_ratio'].value:.3f} "
                 f"(theory {result.metrics['frequency_ratio'].reference:.3f})")
    ax.grid(alpha=0.3)
    ax.legend(fontsize=8)
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)


@register("elastic-ring-wet", "elastic ring's n = 2 frequency in water vs in vacuo: the added-mass ratio",
          plot=plot_wet_ring)
def elastic_ring_wet(quick: bool) -> VerificationResult:
    """Wet over dry n = 2 frequency within 10 % of the potential-flow added-mass ratio (water both sides)."""
    result = VerificationResult("elastic-ring-wet")
    # quick: a thicker ring (h = R/5) needs fewer sub-steps per period; the full run is the thin ring
    # (h = R/10). Six particle layers keep phi_3 = 1 across the middle of the wall (the kernel reaches
    # 2.6 spacings): with three, water seeps through the wall's smeared edge and the ratio comes out
    # +10.4 % (measured). A whole period: the first half still carries the impulsive start of the water
    # (measured ratio 0.493 from the half period, 0.477 from the whole one).
    thickness, layers, dx, periods = (0.02, 6, 0.02 / 3, 1.15) if quick else (0.01, 6, 0.01 / 3, 1.15)
    dry = ring_mode(thickness, layers, False, dx, periods)
    wet = ring_mode(thickness, layers, True, dx, periods)
    theory = wet_ratio_theory(RING_R, thickness)
    result.metrics["frequency_ratio"] = Metric(wet["frequency"] / dry["frequency"], theory, 0.10, kind="rel")
    result.notes.append(f"h = {thickness} m, {layers} layers ({dry['particles']} particles), dx = {dx:.4g} m; "
                        f"dry {dry['frequency']:.3f} Hz, wet {wet['frequency']:.3f} Hz")
    result.data.update(dry=dry, wet=wet)
    return result


# --- the cylinder entry's ring, ringing in air ---------------------------------------------------------

#: cylinder-entry's PVC ring: mid-wall radius (m), wall (m), E (Pa), nu, rho (kg/m^3), SPH spacing (m)
PVC_RING = (0.0675, 0.015, 3.4e9, 0.38, 1700.0, 0.003)


def pvc_ring_mode(medium: str, steps_per_period: int, dx: float = 0.006, periods: float = 6.0,
                  f_guess: float = 594.0, body_gas_compressible: bool = True, fsi_pressure: str = "fluid") -> dict:
    """n = 2 ringing of cylinder-entry's ring, alone (medium "vacuum") or on a grid of "air" / "air-incompressible".

    Started from rest in the mode's shape of velocity (radial 0.05 m/s cos 2 theta); the fluid steps
    ``steps_per_period`` times per period of ``f_guess`` (Hz). Returns the frequency (Hz, from the zero
    crossings of the modal displacement) and the amplitude over the last two periods over the first two.
    ``body_gas_compressible``, ``fsi_pressure``: those of ``Numerics`` (the second as cylinder-entry sets it).
    """
    from ..coupling.bodies import Body
    from ..solid import Material, SPHSolid
    radius, thickness, e, nu, rho, spacing = PVC_RING
    length = 0.6
    particles, modal_displacement = _ring_in_its_mode(radius, thickness, rho, spacing, 0.5 * length, 0.05)
    solid = SPHSolid(particles, Material(rho, e, nu))
    model = None
    if medium != "vacuum":
        model = tank([length, length], dx, water_level=0.0, gravity=False, compressible=medium == "air",
                     numerics=Numerics(les=False, body_gas_compressible=body_gas_compressible,
                                       fsi_pressure=fsi_pressure))
        model.add_body(Body("ring", "elastic", particles, solid.h, solid=solid))
        model.initialise()
    dt = 1.0 / (f_guess * steps_per_period)
    advance = (lambda: model.step(dt)) if model is not None else (lambda: solid.advance(dt))
    label = f"PVC ring in {medium}, {steps_per_period} fluid steps a period"
    progress(f"{label}: {periods:g} periods")
    t, a = _modal_history(model if model is not None else solid, advance, periods / f_guess, modal_displacement)
    progress(f"{label}: done")
    crossings = _zero_crossings(t, a)
    frequency = (len(crossings) - 1) / (2.0 * (crossings[-1] - crossings[0])) if len(crossings) > 2 else math.nan
    two = max(1, int(round(len(a) * 2.0 / periods)))
    kept = float(np.max(np.abs(a[-two:])) / np.max(np.abs(a[:two])))
    return {"medium": medium, "steps_per_period": steps_per_period, "frequency_hz": float(frequency),
            "amplitude_kept": kept, "t": t, "modal": a}


@register("ring-in-air", "cylinder-entry's PVC ring ringing (n = 2) in air on the grid: in-vacuo frequency "
                         "and decay")
def ring_in_air(quick: bool) -> VerificationResult:
    """On the preset's grid, in air, the ring keeps its in-vacuo frequency (2 %) and 90 % of its in-vacuo decay.

    Air adds 0.25 % to the ring's modal mass, 0.13 % off its frequency (potential flow, both sides:
    ``wet_ratio_theory`` with rho_f = 1.2 kg/m^3), so the grid must leave the ringing as the SPH
    solid alone has it. The quick version runs the ring as cylinder-entry's quick preset does: its
    6 mm grid, compressible air with ``numerics.body_gas_compressible = false``, the fluid stepping
    32 times per period (the preset's 5e-5 s is 34 per period of 594 Hz).

    With M12 on the interpolated grid pressure (``numerics.fsi_pressure = "grid"``) the ring rings low:
    the projection's constraint inside the footprint, a pressure dipole across the wall, is an
    anti-stiffness (``coupling/grid_transfer.py``); cylinder-entry sets ``fsi_pressure = "fluid"``.
    Measured studies: docs/notes/ring-coupling.md.
    """
    result = VerificationResult("ring-in-air")
    radius, thickness, _, _, rho, _ = PVC_RING
    vacuum = pvc_ring_mode("vacuum", 32)
    # (medium, fluid steps per period, body_gas_compressible); the first is cylinder-entry's quick preset
    cases = [("air", 32, False)]
    if not quick:
        cases += [("air", 8, False), ("air", 8, True), ("air", 32, True), ("air-incompressible", 8, True),
                  ("air-incompressible", 32, True)]
    theory = wet_ratio_theory(radius, thickness, rho_s=rho, rho_f=1.2)
    for medium, per, footprint_compressible in cases:
        r = pvc_ring_mode(medium, per, f_guess=vacuum["frequency_hz"], body_gas_compressible=footprint_compressible)
        masked = medium == "air" and not footprint_compressible
        tag = f"{medium}_{per}" + ("_footprint_incompressible" if masked else "")
        result.metrics[f"{tag}_frequency_ratio"] = Metric(r["frequency_hz"] / vacuum["frequency_hz"], theory, 0.02,
                                                          kind="rel")
        result.metrics[f"{tag}_amplitude_kept"] = Metric(r["amplitude_kept"] / vacuum["amplitude_kept"], None, 0.9,
                                                         kind="min", note="decay over four periods against in vacuo")
        gas = " (body_gas_compressible = false)" if masked else ""
        result.notes.append(f"{medium}{gas}, {per} fluid steps per period: {r['frequency_hz']:.1f} Hz, amplitude kept "
                            f"{r['amplitude_kept']:.3f} (in vacuo {vacuum['frequency_hz']:.1f} Hz, "
                            f"{vacuum['amplitude_kept']:.3f})")
    return result
