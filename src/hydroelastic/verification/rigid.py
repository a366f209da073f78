"""Verification of the rigid motion (docs/method.md section 5): Newton–Euler with constraints, and rigid-part
extraction.

``rigid-body``: the torque-free tennis-racket (Dzhanibekov) flip against the exact Jacobi-elliptic
solution, with the invariants it must keep; free fall against the parabola; heave and pitch free
under a general load. ``rigid-frame``: the rigid motion of a ring of particles recovered exactly,
and an imposed deformation recovered as the remainder.
"""
from __future__ import annotations

import numpy as np
from scipy.special import ellipk

from ..rigid import RigidBody, quaternion as quat, rigid_fit
from ..post.plotting import pyplot
from .base import Metric, VerificationResult, fitted_order, register

#: Principal moments (kg m^2) of the torque-free body: I1 < I2 < I3, the intermediate axis unstable.
MOMENTS = np.array([1.0, 2.0, 3.0])
#: Initial body angular velocity (rad/s): about the intermediate axis, perturbed about the major one.
#: With w1 = 0 the motion starts at the maximum of w2, so the first flip is at K / lambda exactly.
OMEGA0 = np.array([0.0, 1.0, 0.01])


def flip_reference(moments=MOMENTS, omega=OMEGA0) -> tuple[float, float]:
    """Exact time (s) of the first sign change of w2 from a start at its maximum, and the interval between flips.

    Landau and Lifshitz, Mechanics section 37 (case M^2 > 2 E I2): w2 ~ sn(lambda t), zero every
    2 K(k^2) / lambda, with lambda = sqrt((I3 - I2)(M^2 - 2E I1) / (I1 I2 I3)) and
    k^2 = (I2 - I1)(2E I3 - M^2) / ((I3 - I2)(M^2 - 2E I1)).
    """
    i1, i2, i3 = moments
    two_e = float(np.sum(moments * omega ** 2))
    m2 = float(np.sum((moments * omega) ** 2))
    if not m2 > two_e * i2:
        raise ValueError("the reference needs M^2 > 2 E I2 (rotation about the major axis between flips)")
    lam = np.sqrt((i3 - i2) * (m2 - two_e * i1) / (i1 * i2 * i3))
    k2 = (i2 - i1) * (two_e * i3 - m2) / ((i3 - i2) * (m2 - two_e * i1))
    quarter = float(ellipk(k2))  # scipy's ellipk takes the parameter m = k^2
    return quarter / lam, 2.0 * quarter / lam


def _sign_changes(t: np.ndarray, y: np.ndarray) -> np.ndarray:
    """Times (s) where y changes sign, by linear interpolation between samples."""
    s = np.flatnonzero(np.signbit(y[1:]) != np.signbit(y[:-1]))
    return t[s] - y[s] * (t[s + 1] - t[s]) / (y[s + 1] - y[s])


def torque_free_run(scheme: str, dt: float, steps: int, record_every: int = 10) -> dict:
    """Torque-free asymmetric body: drifts of L, E, |q| and the w2 sign changes over ``steps`` of dt (s)."""
    body = RigidBody(1.0, np.diag(MOMENTS), np.zeros(3), angular_velocity=OMEGA0, rotation_scheme=scheme)
    momentum0, energy0 = body.angular_momentum(), body.kinetic_energy()
    time = np.empty(steps + 1)
    omega = np.empty((steps + 1, 3))
    momentum_error = np.zeros(steps + 1)
    energy_error = np.zeros(steps + 1)
    norm_error = np.zeros(steps + 1)
    time[0], omega[0] = 0.0, body.angular_velocity_body
    for n in range(1, steps + 1):
        body.step(dt)
        time[n] = body.time
        omega[n] = body.angular_velocity_body
        momentum_error[n] = np.linalg.norm(body.angular_momentum() - momentum0) / np.linalg.norm(momentum0)
        energy_error[n] = abs(body.kinetic_energy() - energy0) / energy0
        norm_error[n] = abs(quat.norm(body.orientation) - 1.0)
    keep = slice(None, None, record_every)
    return {"scheme": scheme, "dt": dt, "steps": steps, "flips": _sign_changes(time, omega[:, 1]),
            "momentum_error": float(momentum_error.max()), "energy_error": float(energy_error.max()),
            "norm_error": float(norm_error.max()), "t": time[keep], "omega": omega[keep],
            "momentum_history": momentum_error[keep], "energy_history": energy_error[keep],
            "norm_history": norm_error[keep]}


def _free_fall(dimension: int, steps: int = 1000, dt: float = 0.01) -> tuple[float, float]:
    """Largest position and velocity deviation from the exact parabola, relative to the largest |x| and |v|."""
    g = np.array([0.0, -9.81]) if dimension == 2 else np.array([0.0, 0.0, -9.81])
    x0 = np.array([0.5, 10.0]) if dimension == 2 else np.array([0.5, -0.2, 10.0])
    v0 = np.array([1.0, 2.0]) if dimension == 2 else np.array([1.0, 0.5, 2.0])
    inertia = 0.3 if dimension == 2 else np.diag([0.3, 0.4, 0.5])
    omega = 0.7 if dimension == 2 else np.array([0.1, 0.7, -0.2])  # spinning must not change the fall
    body = RigidBody(2.0, inertia, x0, velocity=v0, angular_velocity=omega, gravity=g)
    dx = dv = x_scale = v_scale = 0.0
    for _ in range(steps):
        body.step(dt)
        t = body.time
        exact_x, exact_v = x0 + v0 * t + 0.5 * g * t * t, v0 + g * t
        dx = max(dx, float(np.max(np.abs(body.position - exact_x))))
        dv = max(dv, float(np.max(np.abs(body.velocity - exact_v))))
        x_scale, v_scale = max(x_scale, float(np.max(np.abs(exact_x)))), max(v_scale, float(np.max(np.abs(exact_v))))
    return dx / x_scale, dv / v_scale


def _heave_pitch() -> dict:
    """Heave and pitch free, the rest fixed, under a general force and torque held constant: deviations."""
    inertia = np.array([[2.0, 0.3, -0.2], [0.3, 3.0, 0.4], [-0.2, 0.4, 4.0]])  # products of inertia couple axes
    mass, force, torque = 5.0, np.array([3.0, -2.0, 7.0]), np.array([0.7, -1.3, 0.4])
    gravity = np.array([0.0, 0.0, -9.81])
    x0, vz0, pitch_rate0 = np.array([1.0, 2.0, 0.5]), 0.3, 0.2
    dofs = {"x": "fixed", "y": "fixed", "roll": "fixed", "yaw": "fixed"}
    body = RigidBody(mass, inertia, x0, velocity=[0.0, 0.0, vz0], angular_velocity=[0.0, pitch_rate0, 0.0],
                     dofs=dofs, gravity=gravity)
    # roll = yaw = 0: the body turns about the inertial y axis, I_yy e_y'' = T_y with I_yy of the body frame
    heave_acc, pitch_acc = force[2] / mass + gravity[2], torque[1] / inertia[1, 1]
    out = {"fixed_translation": 0.0, "fixed_angles": 0.0, "orientation_angles": 0.0, "off_axis_rate": 0.0,
           "heave": 0.0, "pitch": 0.0, "reaction": 0.0}
    for _ in range(200):  # 2 s: pitch reaches ~ -0.5 rad, inside the ZYX chart of the quaternion read-back
        body.step(0.01, force, torque)
        t = body.time
        roll, pitch, yaw = quat.to_euler_zyx(body.orientation)
        w = body.angular_velocity
        out["fixed_translation"] = max(out["fixed_translation"], float(np.max(np.abs(body.position[:2] - x0[:2]))))
        out["fixed_angles"] = max(out["fixed_angles"], float(np.max(np.abs(body.attitude[[0, 2]]))))
        out["orientation_angles"] = max(out["orientation_angles"], abs(roll), abs(yaw))
        out["off_axis_rate"] = max(out["off_axis_rate"], abs(w[0]), abs(w[2]))
        out["heave"] = max(out["heave"], abs(body.position[2] - (x0[2] + vz0 * t + 0.5 * heave_acc * t * t)))
        out["heave_scale"] = max(out.get("heave_scale", 0.0), abs(x0[2] + vz0 * t + 0.5 * heave_acc * t * t))
        out["pitch"] = max(out["pitch"], abs(body.attitude[1] - (pitch_rate0 * t + 0.5 * pitch_acc * t * t)),
                           abs(pitch - (pitch_rate0 * t + 0.5 * pitch_acc * t * t)))
        out["reaction"] = max(out["reaction"], float(np.max(np.abs(body.constraint_force[:2] + force[:2]))))
    out["final_pitch"] = float(body.attitude[1])
    return out


def plot_rigid_body(result: VerificationResult, path: str) -> None:
    """Body angular velocity against time (the flip) and the drifts of L, E and |q| on log axes."""
    plt = pyplot()
    runs = result.data["runs"]
    first, interval = result.data["flip_reference"]
    fig, axes = plt.subplots(1, 2, figsize=(11, 4.2))
    run = runs[0]
    for k, colour in enumerate(("C0", "C1", "C2")):
        axes[0].plot(run["t"], run["omega"][:, k], colour, label=f"$\\omega_{k + 1}$ (I = {MOMENTS[k]:.0f} kg m$^2$)")
    t_end = run["t"][-1]
    for j, t_flip in enumerate(np.arange(first, t_end, interval)):
        axes[0].axvline(t_flip, color="k", ls=":", lw=0.8, label="exact flip K/λ + 2nK/λ" if j == 0 else None)
    axes[0].set_xlabel("t (s)"); axes[0].set_ylabel("body angular velocity (rad/s)")
    axes[0].set_title(f"torque-free flip, {run['scheme']}, dt = {run['dt']} s"); axes[0].legend(fontsize=7)
    axes[0].grid(alpha=0.3)
    floor = 1e-17  # exact zeros cannot go on log axes
    for run, style in zip(runs, ("-", "--")):
        axes[1].semilogy(run["t"], np.maximum(run["momentum_history"], floor), "C0" + style,
                         label=f"|ΔL|/|L|, {run['scheme']}")
        axes[1].semilogy(run["t"], np.maximum(run["energy_history"], floor), "C3" + style,
                         label=f"|ΔE|/E, {run['scheme']}")
        axes[1].semilogy(run["t"], np.maximum(run["norm_history"], floor), "C2" + style,
                         label=f"||q| - 1|, {run['scheme']}")
    axes[1].axhline(1e-8, color="C0", lw=0.6, ls=":"); axes[1].axhline(1e-6, color="C3", lw=0.6, ls=":")
    axes[1].set_xlabel("t (s)"); axes[1].set_ylabel("relative error"); axes[1].set_ylim(1e-17, 1e-4)
    axes[1].set_title("invariants (dotted: tolerances)"); axes[1].legend(fontsize=7, ncol=2); axes[1].grid(alpha=0.3)
    fig.tight_layout(); fig.savefig(path, dpi=110); plt.close(fig)


@register("rigid-body", "torque-free Dzhanibekov flip vs elliptic solution, invariants kept; free fall; heave-pitch "
          "constraints", plot=plot_rigid_body)
def rigid_body(quick: bool) -> VerificationResult:
    """Newton–Euler with a unit quaternion: invariants, flip timing, exact parabola, constrained DOFs."""
    result = VerificationResult("rigid-body")
    first, interval = flip_reference()
    result.data["flip_reference"] = (first, interval)
    dt = 0.005  # s; |w| dt = 0.005 rad per step
    steps = 10_000 if quick else 100_000
    for scheme in ("midpoint", "splitting"):
        run = torque_free_run(scheme, dt, steps, record_every=10 if quick else 100)
        result.data.setdefault("runs", []).append(run)
        t_end = dt * steps
        expected = int(np.floor((t_end - first) / interval)) + 1 if t_end > first else 0
        flips = run["flips"]
        m = result.metrics
        # both schemes keep L = R Pi to round-off: each sub-step turns Pi and the frame oppositely
        m[f"{scheme}_angular_momentum_rel_drift"] = Metric(run["momentum_error"], 0.0, 1e-8, unit="1")
        # midpoint keeps E to the Newton tolerance; the splitting's error is O(dt^2) and bounded (~2e-7 here)
        m[f"{scheme}_energy_rel_drift"] = Metric(run["energy_error"], 0.0, 1e-6, unit="1")
        m[f"{scheme}_quaternion_norm_error"] = Metric(run["norm_error"], 0.0, 1e-12, unit="1")
        m[f"{scheme}_flip_count"] = Metric(len(flips), expected, 0, kind="abs", note="sign changes of w2")
        if len(flips):
            # the phase error is O(dt^2): ~3e-7 (midpoint) and ~1e-6 (splitting) of the flip time at dt = 0.005 s
            m[f"{scheme}_first_flip_time"] = Metric(flips[0], first, 1e-5, kind="rel", unit="s")
        if len(flips) > 1:
            m[f"{scheme}_flip_interval"] = Metric(float(np.mean(np.diff(flips))), interval, 1e-5, kind="rel",
                                                  unit="s")
        result.notes.append(f"{scheme}: {steps} steps of {dt} s, flips at {np.round(flips[:4], 6).tolist()} s "
                            f"(exact first {first:.6f} s, interval {interval:.6f} s); max |dL|/L "
                            f"{run['momentum_error']:.2e}, |dE|/E {run['energy_error']:.2e}, "
                            f"||q|-1| {run['norm_error']:.2e}")
    if not quick:
        # order of the flip-time error in dt for the default scheme, on runs just past the first flip
        sizes = (0.02, 0.01, 0.005)
        errors = [abs(torque_free_run("midpoint", h, int(1.2 * first / h), 1000)["flips"][0] - first)
                  for h in sizes]
        result.metrics["midpoint_flip_time_order"] = Metric(fitted_order([1 / h for h in sizes], errors), 2.0,
                                                            0.2, kind="abs")
    steps_fall = 1000
    round_off = steps_fall * np.finfo(float).eps  # bound on accumulated round-off, relative to |x| and |v|
    for dimension in (2, 3):
        dx, dv = _free_fall(dimension, steps_fall)
        # constant force: kick-drift-kick is exact, only round-off remains (positions reach ~460 m)
        result.metrics[f"free_fall_{dimension}d_position_rel_error"] = Metric(dx, 0.0, round_off, unit="1")
        result.metrics[f"free_fall_{dimension}d_velocity_rel_error"] = Metric(dv, 0.0, round_off, unit="1")
    hp = _heave_pitch()
    m = result.metrics
    # fixed DOFs are assigned, not integrated: exactly zero deviation
    m["heave_pitch_fixed_translation"] = Metric(hp["fixed_translation"], 0.0, 0.0, unit="m")
    m["heave_pitch_fixed_angles"] = Metric(hp["fixed_angles"], 0.0, 0.0, unit="rad")
    # the same angles read back from the quaternion, and the off-axis angular velocity: round-off only
    m["heave_pitch_orientation_roll_yaw"] = Metric(hp["orientation_angles"], 0.0, 1e-15, unit="rad")
    m["heave_pitch_off_axis_rate"] = Metric(hp["off_axis_rate"], 0.0, 1e-14, unit="rad/s")
    # constant load about a fixed axis: RK4 and kick-drift-kick are exact for the parabola in time
    m["heave_pitch_heave_rel_error"] = Metric(hp["heave"] / hp["heave_scale"], 0.0, 200 * np.finfo(float).eps,
                                              unit="1", note="relative to the largest |z|; bound: steps x eps")
    m["heave_pitch_pitch_error"] = Metric(hp["pitch"], 0.0, 1e-13, unit="rad")
    m["heave_pitch_reaction_error"] = Metric(hp["reaction"], 0.0, 1e-10, unit="N",
                                             note="constraint force = - applied force on fixed x, y")
    result.notes.append(f"heave-pitch: pitch reached {hp['final_pitch']:.4f} rad in 2 s")
    return result


# --- rigid-frame ----------------------------------------------------------------------------------

#: The paper's PVC ring: outer diameter 0.15 m, wall 15 mm, density 1700 kg/m^3; particle spacing 1.5 mm.
RING_OUTER, RING_WALL, RING_DENSITY, RING_SPACING = 0.075, 0.015, 1700.0, 0.0015


def ring_particles(dimension: int) -> tuple[np.ndarray, np.ndarray]:
    """Masses (kg) and positions (m) of the ring on a square (cubic) lattice; 3D: 4 layers along z."""
    h = RING_SPACING
    n = int(np.ceil(RING_OUTER / h))
    s = (np.arange(-n, n) + 0.5) * h
    x, y = np.meshgrid(s, s, indexing="ij")
    r = np.hypot(x, y)
    keep = (r <= RING_OUTER) & (r >= RING_OUTER - RING_WALL)
    points = np.column_stack([x[keep], y[keep]])
    if dimension == 3:
        layers = (np.arange(4) - 1.5) * h
        points = np.vstack([np.column_stack([points, np.full(len(points), z)]) for z in layers])
    mass = RING_DENSITY * h ** dimension
    return np.full(len(points), mass), points


def _rotation_3d(seed: int) -> np.ndarray:
    """A deterministic general rotation matrix (dimensionless)."""
    rng = np.random.default_rng(seed)
    q = rng.standard_normal(4)
    return quat.to_matrix(quat.normalise(q))


def plot_rigid_frame(result: VerificationResult, path: str) -> None:
    """The ring at reference and moved + ovalised with the rigid fit over it; the recovered deformation."""
    plt = pyplot()
    d = result.data["plot"]
    fig, axes = plt.subplots(1, 2, figsize=(11, 4.6))
    ax = axes[0]
    ax.plot(d["reference"][:, 0], d["reference"][:, 1], ".", ms=1.5, color="0.6", label="reference")
    ax.plot(d["current"][:, 0], d["current"][:, 1], ".", ms=1.5, color="C0",
            label=f"moved and ovalised (strain {d['strain']:.0e}, drawn x{d['exaggerate']:.0f})")
    ax.plot(d["fitted"][:, 0], d["fitted"][:, 1], ".", ms=0.6, color="C3",
            label=f"rigid fit: {np.degrees(d['angle']):.1f} deg, shift ({d['shift'][0]:.2f}, {d['shift'][1]:.2f}) m")
    marker = d["marker"]  # one particle, to show the turn
    ax.plot(*d["reference"][marker], "k*", ms=9)
    ax.plot(*d["current"][marker], "k*", ms=9, label="one particle")
    ax.set_aspect("equal"); ax.grid(alpha=0.3); ax.legend(fontsize=7, loc="lower left")
    ax.set_xlabel("x (m)"); ax.set_ylabel("y (m)"); ax.set_title("rigid part of a ring's motion (2D)")
    ax = axes[1]
    body = d["reference"]
    radial = np.einsum("ij,ij->i", d["remainder_body"], body) / np.linalg.norm(body, axis=1)
    art = ax.scatter(body[:, 0], body[:, 1], c=radial * 1e6, s=3, cmap="coolwarm")
    fig.colorbar(art, ax=ax, label="radial deformation, body frame (µm)")
    ax.set_aspect("equal"); ax.set_xlabel("body x (m)"); ax.set_ylabel("body y (m)")
    ax.set_title(f"remainder vs imposed ovalisation: max error {d['recovery_error']:.1e} m", fontsize=9)
    fig.tight_layout(); fig.savefig(path, dpi=110); plt.close(fig)


@register("rigid-frame", "rigid translation and rotation of a ring's particles recovered exactly; deformation as the "
          "remainder", plot=plot_rigid_frame)
def rigid_frame(quick: bool) -> VerificationResult:
    """Kabsch / closed-form fit of rigid motions (any angle) and of a rigid motion plus a known ovalisation."""
    result = VerificationResult("rigid-frame")
    m = result.metrics
    shift2, shift3 = np.array([0.22, -0.11]), np.array([0.22, -0.11, 0.35])  # m, a few ring radii
    angles = (0.3, 2.5, -3.1, np.pi) if quick else tuple(np.linspace(-np.pi, np.pi, 25))
    masses, ring = ring_particles(2)
    angle_error = centre_error = remainder = 0.0
    for angle in angles:
        c, s = np.cos(angle), np.sin(angle)
        current = (ring @ np.array([[c, -s], [s, c]]).T) + shift2
        fit = rigid_fit(masses, ring, current)
        # compare on the circle: pi and -pi are the same rotation
        angle_error = max(angle_error, abs(np.angle(np.exp(1j * (fit.angle - angle)))))
        centre_error = max(centre_error, float(np.max(np.abs(fit.translation - shift2))))
        remainder = max(remainder, float(np.max(np.abs(fit.deformation(ring, current)))))
    # exact rigid motion: only round-off (~1e-16 rad, ~1e-16 m on 1 m) remains; the tolerances are the brief's
    m["ring_2d_angle_error"] = Metric(angle_error, 0.0, 1e-10, unit="rad")
    m["ring_2d_position_error"] = Metric(centre_error, 0.0, 1e-10, unit="m")
    m["ring_2d_deformation_remainder"] = Metric(remainder, 0.0, 1e-12, unit="m")
    masses3, ring3 = ring_particles(3)
    rotation_error = centre_error = remainder = 0.0
    for seed in range(3 if quick else 20):
        rotation = _rotation_3d(seed)
        current = ring3 @ rotation.T + shift3
        fit = rigid_fit(masses3, ring3, current)
        axis, angle = quat.to_axis_angle(quat.multiply(fit.quaternion, quat.conjugate(quat.from_matrix(rotation))))
        rotation_error = max(rotation_error, angle)
        centre_error = max(centre_error, float(np.max(np.abs(fit.translation - shift3))))
        remainder = max(remainder, float(np.max(np.abs(fit.deformation(ring3, current)))))
    m["ring_3d_rotation_angle_error"] = Metric(rotation_error, 0.0, 1e-10, unit="rad",
                                               note="angle of R_fit R_exact^T")
    m["ring_3d_position_error"] = Metric(centre_error, 0.0, 1e-10, unit="m")
    m["ring_3d_deformation_remainder"] = Metric(remainder, 0.0, 1e-12, unit="m")
    # a rigid motion on top of an ovalisation u = e (x, -y): symmetric stretch, no net rotation on a
    # lattice with Sxx = Syy and Sxy = 0, so the fit must return the rotation and leave u as remainder
    strain, angle = 1e-3, 2.0
    c, s = np.cos(angle), np.sin(angle)
    rotation = np.array([[c, -s], [s, c]])
    ovalisation = strain * ring * np.array([1.0, -1.0])
    current = (ring + ovalisation) @ rotation.T + shift2
    fit = rigid_fit(masses, ring, current)
    m["ovalised_angle_error"] = Metric(abs(fit.angle - angle), 0.0, 1e-10, unit="rad")
    m["ovalised_position_error"] = Metric(float(np.max(np.abs(fit.translation - shift2))), 0.0, 1e-10, unit="m")
    body_frame = fit.to_body_frame(current) - ring
    m["ovalised_deformation_recovered"] = Metric(float(np.max(np.abs(body_frame - ovalisation))), 0.0, 1e-12,
                                                 unit="m", note="body-frame remainder minus the imposed one")
    exaggerate = 50.0
    shown = (ring + exaggerate * ovalisation) @ rotation.T + shift2
    result.data["plot"] = {"reference": ring, "current": shown, "fitted": fit.rigid_positions(ring),
                           "angle": fit.angle, "shift": fit.translation, "strain": strain, "exaggerate": exaggerate,
                           "marker": int(np.argmax(ring[:, 0])), "remainder_body": body_frame,
                           "recovery_error": m["ovalised_deformation_recovered"].value}
    result.notes.append(f"2D ring: {len(ring)} particles; 3D ring: {len(ring3)} particles")
    return result
