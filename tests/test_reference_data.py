"""Reference data sets and a case's [[references]] / [[profiles]] (config/datasets.py, post/references.py)."""
from __future__ import annotations

import json

import numpy as np
import pytest

from hydroelastic.cli import EXIT_OK, main
from hydroelastic.config.loader import CaseError, load_case
from hydroelastic.config.datasets import builtin_data, load_reference
from hydroelastic.config.schema import ProfileSpec
from hydroelastic.post.references import compare_to_reference, describe, reference_summary
from hydroelastic.io.series import read_series


def test_shipped_martin_moyce_reads_as_its_digitised_rows():
    assert "martin_moyce_a2.25in.csv" in builtin_data()
    rows, names = load_reference("martin_moyce_a2.25in.csv")
    assert names == ["T", "Z"]
    # first and last rows of the file (PySPH's db_exp_data.py digitisation)
    assert rows[0].tolist() == [0.832, 1.217] and rows.shape == (15, 2)
    assert np.all(np.diff(rows[:, 0]) > 0)


def test_a_file_path_works_and_a_bad_row_names_its_line(tmp_path):
    good = tmp_path / "good.csv"
    good.write_text("# source: a test\nt,y\n0.0,1.0\n1.0,2.0\n")
    rows, names = load_reference(str(good))
    assert rows.tolist() == [[0.0, 1.0], [1.0, 2.0]] and names == ["t", "y"]
    bad = tmp_path / "bad.csv"
    bad.write_text("t,y\n0.0,1.0\n1.0,oops\n")
    with pytest.raises(ValueError, match=r"line 3"):
        load_reference(str(bad))
    with pytest.raises(FileNotFoundError, match="martin_moyce_a2.25in.csv"):
        load_reference("no_such_data.csv")


def test_deviation_is_zero_on_the_scaled_series_and_exact_off_it():
    t = np.linspace(0.0, 1.0, 101)               # s
    value = 3.0 * t                               # SI
    # data in scaled form: x = 2 t, y = 5 value = 7.5 x; one point off by 10 %, one beyond the run
    data = np.array([[0.5, 3.75], [1.0, 7.5 * 1.1], [1.5, 11.25], [3.0, 22.5]])
    r = compare_to_reference(t, value, data, time_scale=2.0, value_scale=5.0)
    assert r["points"] == 3 and r["at"] == [0.5, 1.0, 1.5]
    np.testing.assert_allclose(r["relative_deviation"], [0.0, 1.0 / 1.1 - 1.0, 0.0], atol=1e-12)
    assert r["max_abs_relative_deviation"] == pytest.approx(1.0 - 1.0 / 1.1, rel=1e-12)
    assert r["largest_relative_deviation"] == pytest.approx(1.0 / 1.1 - 1.0, rel=1e-12) and r["largest_at"] == 1.0
    line = describe("y", {"label": "test data", **r})
    assert line == "y against test data: largest deviation -9.1 % (at 1; 3 points)"
    assert compare_to_reference(t, value, data[3:], 2.0, 5.0) == {"points": 0}
    assert describe("y", {"data": "d.csv", "points": 0}) == "y against d.csv: no data point within the run"


def test_bad_references_are_one_line_each():
    with pytest.raises(CaseError) as info:
        load_case("dam-break", ['references.0.probe="fron"', 'references.0.data="nosuch.csv"',
                                "references.0.x_range=[4.0, 1.0]"])
    text = str(info.value)
    assert "references.0.probe" in text and "front" in text          # names the case's probes
    assert "references.0.data" in text and "martin_moyce_a2.25in.csv" in text
    assert "references.0.x_range" in text


def test_dam_break_run_draws_and_scores_its_front_against_martin_moyce(tmp_path):
    """A coarse dam break (a / 10) to T = 3: the figure exists and summary.json's deviations are the series'."""
    out = tmp_path / "run"
    assert main(["run", "dam-break", "--out", str(out), "--quiet", "--set", "grid.dx=0.005715",
                 "--set", "time.end=0.165", "--set", "output.fields_interval=0"]) == EXIT_OK
    assert (out / "figures" / "front_reference.png").stat().st_size > 10_000
    r = json.loads((out / "summary.json").read_text())["references"]["front"]
    ref = load_case("dam-break").references[0]
    data, _ = ref.rows()
    s = read_series(out / "series.csv")
    T, Z = s["time"] * ref.time_scale, s["front"] * ref.value_scale
    inside = data[(data[:, 0] <= T[-1])]
    assert r["points"] == len(inside) == 4          # T = 0.83, 1.22, 2.00, 2.55 (3.05 at the run's end)
    np.testing.assert_allclose(r["relative_deviation"], np.interp(inside[:, 0], T, Z) / inside[:, 1] - 1, rtol=1e-12)
    # the coarse front runs ahead of the experiment, as the finer ones do (verification dam-break)
    assert all(0.0 < d < 0.3 for d in r["relative_deviation"])
    assert reference_summary(out, [ref]) == {"front": {k: r[k] for k in r}}


def test_a_relative_data_path_is_kept_absolute_in_the_run(tmp_path, monkeypatch):
    """case.toml in the run directory must find the data from any working directory."""
    (tmp_path / "mine.csv").write_text("T,Z\n0.0,1.0\n5.0,6.0\n")
    monkeypatch.chdir(tmp_path)
    case = load_case("dam-break", ['references.0.data="mine.csv"'])
    assert case.references[0].data == str((tmp_path / "mine.csv").resolve())


# ----------------------------------------------------------------------------- profiles
def test_profile_interpolates_between_the_columns_of_centres_either_side_of_the_line():
    from hydroelastic.post.references import sample_profile
    cells, spacing, origin = (4, 5, 1), (0.25, 0.2, 1.0), (0.0, 0.0, 0.0)
    xc = (np.arange(4) + 0.5) * 0.25
    yc = (np.arange(5) + 0.5) * 0.2
    u = 2.0 * xc[:, None, None] + 3.0 * yc[None, :, None]            # linear: interpolation is exact
    velocity = np.stack([u, -u, np.zeros_like(u)], axis=-1)
    fields = (origin, spacing, cells, {"velocity": velocity})
    spec = ProfileSpec(name="u", quantity="velocity_x", point=[0.5, 0.3], axis="y", data="x.csv")
    position, values = sample_profile(fields, spec)                  # x = 0.5 m: on the face between columns
    np.testing.assert_allclose(position, yc)
    np.testing.assert_allclose(values, 2.0 * 0.5 + 3.0 * yc, rtol=1e-14)
    across = ProfileSpec(name="v", quantity="velocity_y", point=[0.3, 0.45], axis="x", data="x.csv")
    position, values = sample_profile(fields, across)
    np.testing.assert_allclose(values, -(2.0 * xc + 3.0 * 0.45), rtol=1e-14)


def test_bad_profiles_are_one_line_each():
    with pytest.raises(CaseError) as info:
        load_case("lid-driven-cavity", ['profiles.0.columns=["y", "Re99"]', "profiles.1.point=[0.5, 2.0]",
                                        'profiles.1.axis="z"', "output.fields_interval=0"])
    text = str(info.value)
    assert "profiles.0.data" in text and "'Re99'" in text and "Re100" in text   # names the file's columns
    assert "profiles.1.point" in text and "outside the domain" in text
    assert "profiles.1.axis" in text and "only in 3D" in text
    assert "output.fields_interval" in text


def test_cavity_run_draws_and_scores_its_centre_lines_against_ghia(tmp_path):
    """A coarse cavity (16 x 16 cells, 1 s): figures exist; summary.json's deviations are the last fields' own."""
    from hydroelastic.post.references import last_fields, sample_profile
    from hydroelastic.io.vtk import read_vti
    out = tmp_path / "run"
    assert main(["run", "lid-driven-cavity", "--out", str(out), "--quiet", "--set", "grid.dx=0.0625",
                 "--set", "time.end=1.0", "--set", "output.fields_interval=0.5"]) == EXIT_OK
    summary = json.loads((out / "summary.json").read_text())["profiles"]
    time, path = last_fields(out)
    assert time == pytest.approx(1.0)
    fields = read_vti(path)
    for profile in load_case("lid-driven-cavity").profiles:
        assert (out / "figures" / f"{profile.name}_profile.png").stat().st_size > 10_000
        data, _ = profile.rows()
        x, y = sample_profile(fields, profile)
        inside = data[(data[:, 0] >= x[0]) & (data[:, 0] <= x[-1])]
        deviation = np.interp(inside[:, 0], x, y) - inside[:, 1]
        entry = summary[profile.name]
        # Ghia's rows between the first and last cell centre, 0.031 and 0.969 m on 16 cells: 13 and 14 of 17
        assert entry["points"] == len(inside) == {"u_vertical": 13, "v_horizontal": 14}[profile.name]
        assert entry["max_abs_deviation"] == pytest.approx(np.max(np.abs(deviation)), rel=1e-12)
        assert entry["rms_deviation"] == pytest.approx(np.sqrt(np.mean(deviation ** 2)), rel=1e-12)
        # after 1 s of the 20 s spin-up the vortex is still weak: clearly off, but bounded by the lid speed
        assert 0.02 < entry["max_abs_deviation"] < 1.0
