"""The snapshot figure's velocity arrows (post/figures.py): one scale in m/s for every panel."""
import numpy as np
import pytest

from hydroelastic.post.figures import _liquid_arrows, _nice_speed


@pytest.mark.parametrize("value, nice", [(0.48, 0.5), (0.14, 0.1), (2.6, 2.0), (3.6, 5.0), (8.0, 10.0),
                                         (1.0, 1.0), (0.0, 0.0), (float("nan"), 0.0)])
def test_reference_speed_is_rounded_to_1_2_5(value, nice):
    assert _nice_speed(value) == pytest.approx(nice, rel=1e-12)


def test_arrows_only_in_the_liquid_at_every_step_th_centre():
    cells = (6, 4, 1)
    phi = np.zeros(cells)
    phi[:, :2, 0] = 1.0                       # the lower two rows hold liquid
    vel = np.zeros(cells + (3,))
    vel[..., 0] = np.arange(6)[:, None, None]  # u = i m/s
    X, Y, U, V = _liquid_arrows({"phi_liquid": phi, "velocity": vel}, (0.0, 0.0, 0.0), (0.1, 0.1, 0.1), cells, 2)
    # centres i = 0, 2, 4 and j = 0 (j = 2 is gas): x = 0.05, 0.25, 0.45 m, y = 0.05 m
    assert sorted(X.round(12)) == [0.05, 0.25, 0.45]
    assert np.allclose(Y, 0.05)
    assert sorted(U) == [0.0, 2.0, 4.0] and not V.any()


@pytest.mark.parametrize("dimension, force, moment, volume", [(2, "N/m", "N m/m", "m^2 per unit depth"),
                                                               (3, "N", "N m", "m^3")])
def test_series_panels_carry_the_si_unit_of_their_column(tmp_path, dimension, force, moment, volume):
    from hydroelastic.post.figures import series_units
    (tmp_path / "case.toml").write_text(
        f'[domain]\ndimension = {dimension}\n'
        '[[probes]]\nname = "p_below"\nquantity = "pressure"\n'
        '[[probes]]\nname = "water"\nquantity = "liquid_volume"\n'
        '[[bodies]]\nname = "ring"\n')
    cols = ["p_below", "water", "ring.y", "ring.vy", "ring.angle", "ring.fy", "ring.fy_total", "ring.mz",
            "ring.substeps", "ring.p3", "gauge1.strain", "other"]
    units = series_units(tmp_path, cols)
    assert units == {"p_below": "Pa", "water": volume, "ring.y": "m", "ring.vy": "m/s", "ring.angle": "rad",
                     "ring.fy": force, "ring.fy_total": force, "ring.mz": moment, "ring.substeps": "",
                     "ring.p3": "Pa", "gauge1.strain": "", "other": ""}
    (tmp_path / "case.toml").unlink()         # no case file: no units, no error
    assert set(series_units(tmp_path, cols).values()) == {""}
