"""A run against reference data: a probe's series ([[references]]) and a field along a line ([[profiles]]).

A case's ``[[references]]`` entry (:class:`hydroelastic.config.schema.ReferenceSpec`) picks a data set
(:mod:`hydroelastic.config.datasets`), the probe it compares, and the scales that turn the probe's time
(s) and value (SI) into the data's columns; a ``[[profiles]]`` entry (``ProfileSpec``) a field sampled
along a line at the run's last field output. Both are read back from a run directory's case.toml, so
the comparison works from the run's files alone.
"""
from __future__ import annotations

from pathlib import Path

import numpy as np

from ..config.loader import run_case_table
from ..config.schema import ProfileSpec, ReferenceSpec
from ..io.series import read_series
from ..io.vtk import field_files, read_vti

__all__ = ["compare_to_reference", "describe", "case_references", "reference_summary", "case_profiles",
           "last_fields", "sample_profile", "profile_summary", "describe_profile"]


def compare_to_reference(time: np.ndarray, value: np.ndarray, data: np.ndarray, time_scale: float,
                         value_scale: float) -> dict:
    """Relative deviation (model - data) / data at the data points the run covers (time in s, value SI).

    The run's series is scaled (``time * time_scale``, ``value * value_scale``) and interpolated
    linearly at the data's abscissae inside its span; points with a zero datum are skipped.
    """
    x, y = np.asarray(time, float) * time_scale, np.asarray(value, float) * value_scale
    inside = (data[:, 0] >= x[0]) & (data[:, 0] <= x[-1]) & (data[:, 1] != 0.0) if x.size else np.zeros(0, bool)
    points = data[inside]
    if not points.size:
        return {"points": 0}
    deviation = np.interp(points[:, 0], x, y) / points[:, 1] - 1.0
    worst = int(np.argmax(np.abs(deviation)))
    return {"points": int(points.shape[0]), "at": [float(a) for a in points[:, 0]],
            "relative_deviation": [float(d) for d in deviation],
            "max_abs_relative_deviation": float(abs(deviation[worst])),
            "largest_relative_deviation": float(deviation[worst]), "largest_at": float(points[worst, 0])}


def describe(probe: str, entry: dict) -> str:
    """One line on a :func:`reference_summary` entry: the largest deviation and where (data's first column)."""
    what = entry.get("label") or entry.get("data")
    if not entry.get("points"):
        return f"{probe} against {what}: no data point within the run"
    return (f"{probe} against {what}: largest deviation {100 * entry['largest_relative_deviation']:+.1f} % "
            f"(at {entry['largest_at']:.4g}; {entry['points']} points)")


def _as_spec(spec, entry):
    """``entry`` as a ``spec`` schema model: a validated one as it is, a case.toml table validated."""
    return entry if isinstance(entry, spec) else spec.model_validate(entry)


def _run_specs(run_dir, table: str, spec) -> list:
    """One array of tables ([[references]], [[profiles]]) of a run directory's case.toml as ``spec`` entries.

    Empty if the run has no readable case.toml or the table does not read as ``spec`` (another version's run).
    """
    case = run_case_table(run_dir)
    try:
        return [] if case is None else [_as_spec(spec, e) for e in case.get(table, [])]
    except (TypeError, ValueError, AttributeError):  # pydantic's ValidationError is a ValueError
        return []


def case_references(run_dir) -> list[ReferenceSpec]:
    """The references of the case a run directory holds (its case.toml); none if it has no readable one."""
    return _run_specs(run_dir, "references", ReferenceSpec)


def reference_summary(run_dir, references) -> dict:
    """Per probe: the data set, its label and :func:`compare_to_reference` of the run's series.csv against it."""
    series = read_series(Path(run_dir) / "series.csv")
    out = {}
    for ref in (_as_spec(ReferenceSpec, r) for r in references):
        if ref.probe not in series or "time" not in series:
            continue
        data, _ = ref.rows()
        entry = {"data": ref.data, "label": ref.label}
        entry.update(compare_to_reference(series["time"], series[ref.probe], data, ref.time_scale, ref.value_scale))
        out[ref.probe] = entry
    return out


# ----------------------------------------------------------------------------- profiles
#: VTI cell array and component of each profile quantity
PROFILE_FIELDS = {"velocity_x": ("velocity", 0), "velocity_y": ("velocity", 1), "velocity_z": ("velocity", 2),
                  "pressure": ("pressure", None), "phi_liquid": ("phi_liquid", None), "density": ("density", None)}


def case_profiles(run_dir) -> list[ProfileSpec]:
    """The profiles of the case a run directory holds (its case.toml); none if it has no readable one."""
    return _run_specs(run_dir, "profiles", ProfileSpec)


def last_fields(run_dir) -> tuple[float, Path] | None:
    """(time s, path) of the run's last field file (fields/fluid.pvd), or None."""
    entries = field_files(run_dir)
    return max(entries) if entries else None


def sample_profile(fields, profile: ProfileSpec) -> tuple[np.ndarray, np.ndarray]:
    """Cell-centre positions (m) along the profile's line and the quantity there (SI), from read_vti's output."""
    origin, spacing, cells, data = fields
    axis = "xyz".index(profile.axis)
    array, component = PROFILE_FIELDS[profile.quantity]
    values = data[array] if component is None else data[array][..., component]
    # linear interpolation between the cell centres on either side of the line, across each other axis
    # (the line x = 0.5 m of a 64-cell unit square runs along a face, between two columns of centres)
    stencils = []
    for a in range(3):
        if a == axis:
            stencils.append([(slice(None), 1.0)])
            continue
        if a >= len(profile.point) or cells[a] == 1:
            stencils.append([(cells[a] // 2, 1.0)])
            continue
        f = min(max((profile.point[a] - origin[a]) / spacing[a] - 0.5, 0.0), cells[a] - 1.0)
        i0 = min(int(np.floor(f)), cells[a] - 2)
        w = f - i0
        stencils.append([(i0, 1.0 - w), (i0 + 1, w)])
    sampled = np.zeros(cells[axis])
    for (i, wi) in stencils[0]:
        for (j, wj) in stencils[1]:
            for (k, wk) in stencils[2]:
                if wi * wj * wk:
                    sampled += wi * wj * wk * np.asarray(values[i, j, k], dtype=float)
    position = origin[axis] + (np.arange(cells[axis]) + 0.5) * spacing[axis]
    return position, sampled


def profile_summary(run_dir, profiles) -> dict:
    """Per profile: the field time, and the deviation (data units) of the run's last fields at the data points."""
    last = last_fields(run_dir)
    out = {}
    if last is None:
        return out
    time, path = last
    fields = read_vti(path)
    for prof in (_as_spec(ProfileSpec, p) for p in profiles):
        data, _ = prof.rows()
        position, values = sample_profile(fields, prof)
        x, y = position * prof.coordinate_scale, values * prof.value_scale
        inside = (data[:, 0] >= x[0]) & (data[:, 0] <= x[-1])
        points = data[inside]
        entry = {"data": prof.data, "label": prof.label, "time": float(time), "points": int(points.shape[0])}
        if points.size:
            deviation = np.interp(points[:, 0], x, y) - points[:, 1]
            worst = int(np.argmax(np.abs(deviation)))
            entry.update({"max_abs_deviation": float(abs(deviation[worst])), "largest_at": float(points[worst, 0]),
                          "rms_deviation": float(np.sqrt(np.mean(deviation ** 2))),
                          "data_range": float(np.ptp(points[:, 1]))})
        out[prof.name] = entry
    return out


def describe_profile(name: str, entry: dict) -> str:
    """One line on a :func:`profile_summary` entry: the largest and the rms deviation (data units)."""
    what = entry.get("label") or entry.get("data")
    if not entry.get("points"):
        return f"profile {name} against {what}: no data point on the line"
    return (f"profile {name} against {what} (t = {entry['time']:.4g} s): largest deviation "
            f"{entry['max_abs_deviation']:.3g} (at {entry['largest_at']:.4g}), rms {entry['rms_deviation']:.3g}, "
            f"over {entry['points']} points spanning {entry['data_range']:.3g}")
