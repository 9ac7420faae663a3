"""The step-size study of the finite-element example (hbond_fem.step_size,
docs/fem.md "The step-size study of --fast"), on synthetic run directories
whose peak, drop, residual stress and band are known."""

from __future__ import annotations

import numpy as np
import pytest

pytest.importorskip("skfem", reason="scikit-fem is not installed (pip install 'hbond[fem]', i.e. scikit-fem matplotlib)")

from hbond_fem.step_size import drop_strain, main, measure  # noqa: E402  (pip install -e examples/fem)


def synthetic_run(d, steps, drop_at, band_deg, residual_at=None):
    """A run directory of `steps` load steps to 2 %: the stress rises
    linearly to 500 kPa at 0.7 %, stays there, falls to 300 kPa at
    `drop_at`; a band of shear strain since the peak at `band_deg` through
    the centre of a 1 m × 2 m specimen; `residual_at` (step: residual)
    marks steps out of balance."""
    d.mkdir()
    e = np.linspace(0.02 / steps, 0.02, steps)
    s = np.where(e <= 0.007, 500e3 * e / 0.007, 500e3)
    s = np.where(e >= drop_at, 300e3, s)
    res = np.full(steps, 1e-12)
    for k, r in (residual_at or {}).items():
        res[k] = r
    rows = ["step,axial_strain,axial_stress,volumetric_strain,bond_failure_ratio,newton_iterations,step_cuts,relaxations,residual"]
    rows += [f"{i + 1},{float(e[i])!r},{float(s[i])!r},0.0,0.0,2,0,0,{float(res[i])!r}" for i in range(steps)]
    (d / "response.csv").write_text("\n".join(rows) + "\n")
    x, y = np.meshgrid(np.linspace(0.01, 0.99, 40), np.linspace(0.01, 1.99, 80))
    x, y = x.ravel(), y.ravel()
    t = np.radians(band_deg)
    across = -(x - 0.5) * np.sin(t) + (y - 1.0) * np.cos(t)
    gamma = 1e-3 + np.exp(-0.5 * (across / 0.08) ** 2)
    np.savez(d / f"fields_step{steps:04d}.npz", x=x, y=y, gamma=gamma, gamma_at_peak=np.zeros_like(gamma))


def test_the_drop_is_where_the_stress_falls_below_the_middle_of_peak_and_residual():
    e = np.linspace(0.001, 0.02, 20)
    s = np.where(e < 0.0105, 500e3, 300e3)
    assert drop_strain(e, s, 300e3) == pytest.approx(0.011)
    assert np.isnan(drop_strain(e, np.full(20, 500e3), 300e3))


def test_the_step_size_table_gives_each_run_against_the_first(tmp_path, capsys):
    synthetic_run(tmp_path / "balanced", 200, 0.0100, 52.0)
    synthetic_run(tmp_path / "fast", 100, 0.0110, 55.0, residual_at={60: 2e-2, 61: 4e-2, 62: 1e-9})
    m = measure(tmp_path / "fast", 100, 0.1, 1e-8)
    # 1e-9 is within the tolerance 1e-8: two steps out of balance.
    assert m["steps"] == 100 and m["unbalanced"] == 2
    assert m["residual_median"] == pytest.approx(3e-2)
    assert m["peak"] == pytest.approx(500e3) and m["residual"] == pytest.approx(300e3)
    assert m["drop"] == pytest.approx(0.0110)
    # The line fit of a band cut by the specimen's sides, on this grid: within 1°.
    assert m["inclination"] == pytest.approx(55.0, abs=1.0)
    ref = measure(tmp_path / "balanced", 200, 0.1, 1e-8)
    assert ref["inclination"] == pytest.approx(52.0, abs=1.0)
    assert main([str(tmp_path / "out"), f"{tmp_path / 'balanced'}:balanced:200", f"{tmp_path / 'fast'}:fast, 100 steps:100"]) == 0
    out = capsys.readouterr().out
    lines = [line for line in out.splitlines() if line.startswith("| ")]
    assert len(lines) == 4, out
    assert lines[2].startswith("| balanced | 200 | 0 (0.0e+00) | 500.0 kPa at 0.70 %")
    fast = lines[3]
    assert "| fast, 100 steps | 100 | 2 (3.0e-02) |" in fast
    assert "1.10 % (+0.10 %)" in fast  # the drop, 0.1 % of axial strain later
    assert "300.0 kPa (+0.0 %)" in fast
    assert f"({m['inclination'] - ref['inclination']:+.1f}°)" in fast  # the band, about 3° steeper
    # The last column: the two branches of the band, each a line of its own.
    assert fast.rstrip(" |").count("°") >= 3 and " / " in fast.split("|")[-2], fast
    assert (tmp_path / "out" / "axial_stress_steps.png").stat().st_size > 0
    assert (tmp_path / "out" / "shear_since_peak_steps.png").stat().st_size > 0
