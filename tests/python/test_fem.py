"""The finite-element biaxial test of examples/fem (the package hbond_fem:
scikit-fem with hbond.MaterialPoints), on small meshes: the patch test
against one material point, the Newton convergence with the consistent
tangent, and localization from an imperfection."""

import pathlib
import subprocess
import sys

import numpy as np
import pytest

import hbond

pytest.importorskip("skfem", reason="scikit-fem is not installed (pip install 'hbond[fem]', i.e. scikit-fem matplotlib)")
pytest.importorskip("scipy", reason="scipy (a dependency of scikit-fem) is not installed")

import hbond_fem as fem  # noqa: E402  (pip install -e examples/fem, as ./scripts/python-tests does)
from hbond_fem import budgets  # noqa: E402
from hbond_fem.cli import main as fem_main  # noqa: E402

DIRECTIONS = 30
CONSOLIDATION = 20


def single_point(steps, axial_strain):
    """The biaxial stage on one material point, with the same directions and strain steps."""
    m = hbond.Model(material=fem.MATERIAL, fabric={"directions": DIRECTIONS, "opening_angle_deg": fem.OPENING_ANGLE_DEG})
    m.run_stage({"type": "isotropic", "pressure": 1e5, "steps": CONSOLIDATION})
    h = m.run_stage({"type": "biaxial", "lateral_stress": 1e5, "axial_strain": axial_strain, "steps": steps})
    return h


def test_patch_test_equals_one_material_point():
    steps, strain = 60, 0.012
    spec = fem.Biaxial(nx=2, ny=4, directions=DIRECTIONS, consolidation_steps=CONSOLIDATION, tol=1e-10, bisections=40)
    rows = spec.run(strain, steps, progress=False)
    h = single_point(steps, strain)
    assert np.allclose(h["eps11_stage"], [r.axial_strain for r in rows], rtol=1e-12, atol=1e-15)
    fe = np.array([r.axial_stress for r in rows])
    sp = h["sig11"]
    rel = np.abs(fe - sp) / np.abs(sp)
    first_jump = next(i for i, r in enumerate(rows) if r.relaxations > 0)
    peak = int(np.argmax(sp))
    assert first_jump > 10 and peak >= first_jump
    # Up to the first brittle jump, step by step.
    assert rel[:first_jump].max() < 1e-6, rel[:first_jump].max()
    # The first peak, past the jump, and the steps after it that stay on
    # the same branch.
    assert abs(fe.max() - sp.max()) / sp.max() < 1e-6, (fe.max(), sp.max())
    assert rel[first_jump : peak + 4].max() < 1e-6, rel[first_jump : peak + 4]
    # Homogeneous: every Gauss point has the same state.
    s = spec.points.stress
    assert np.abs(s - s[0]).max() < 1e-6 * np.abs(s).max()


def test_newton_converges_quadratically_with_the_consistent_tangent():
    spec = fem.Biaxial(nx=4, ny=8, directions=DIRECTIONS, consolidation_steps=CONSOLIDATION, tol=1e-8)
    rows = spec.run(0.004, 10, progress=False)
    elastic = [r for r in rows if r.bond_failure_ratio == 0.0]
    assert len(elastic) >= 5
    for r in elastic:
        assert r.iterations <= 3, (r.step, r.residuals)
        assert r.residuals[-1] <= 1e-8
        if len(r.residuals) >= 2 and r.residuals[0] > 1e-6:
            assert r.residuals[1] <= r.residuals[0] ** 1.5, r.residuals


def test_an_imperfection_localizes_the_strain_after_the_peak(tmp_path):
    # One weak element near the left side (strengths × 0.9); 1 % axial
    # strain, about 0.35 % past the peak.
    spec = fem.Biaxial(
        nx=6, ny=12, directions=DIRECTIONS, consolidation_steps=CONSOLIDATION, imperfection=(0.05, 0.3, 0.9)
    )
    rows = spec.run(0.01, 50, out=tmp_path, figure_steps=[50], progress=False)
    stress = np.array([r.axial_stress for r in rows])
    peak = int(np.argmax(stress))
    assert peak < len(rows) - 10 and stress[-1] < 0.9 * stress[peak]
    band = spec.bands[50]["accumulated"]
    print("band:", band)
    # The largest accumulated shear strain is several times the median,
    # and the strain concentrates along an inclined line.
    assert band["max_over_median"] > 2.5, band
    assert band["aspect"] > 2.0, band
    assert 35.0 < band["inclination_deg"] < 70.0, band
    assert (tmp_path / "response.csv").read_text().startswith("step,axial_strain,axial_stress")
    for name in ["axial_stress.png", "shear_strain_step0050.png", "bond_failure_step0050.png"]:
        assert (tmp_path / name).stat().st_size > 1000


def test_a_relaxation_budget_ends_cascading_steps_unbalanced_and_says_so(tmp_path):
    # The same specimen balanced at every step and with one relaxation per
    # load step (the fast setting of docs/fem.md): identical up to the first
    # cascade, then every step either balanced (residual ≤ tol) or counted
    # as unbalanced with its residual in response.csv.
    kw = dict(nx=4, ny=8, directions=DIRECTIONS, consolidation_steps=CONSOLIDATION, imperfection=(0.05, 0.3, 0.9))
    exact = fem.Biaxial(**kw)
    rows_exact = exact.run(0.008, 40, progress=False)
    fast = fem.Biaxial(**kw, relaxations=1, bisections=4, max_iterations=8)
    rows_fast = fast.run(0.008, 40, out=tmp_path, figure_steps=[], progress=False)
    first = min(next(i for i, r in enumerate(rows) if r.relaxations > 0) for rows in (rows_exact, rows_fast))
    assert first > 10
    for a, b in zip(rows_exact[:first], rows_fast[:first]):
        assert a.axial_stress == b.axial_stress and a.iterations == b.iterations
    assert exact.unbalanced == 0
    assert all(r.residual <= 1e-8 for r in rows_exact)
    assert all(r.relaxations <= 2 for r in rows_fast)
    unbalanced = [r for r in rows_fast if r.residual > 1e-8]
    assert len(unbalanced) == fast.unbalanced > 0
    assert all(np.isfinite(r.residual) and r.residual < 0.2 for r in rows_fast)
    # The peak: the same brittle peak within 5 %.
    pe = max(r.axial_stress for r in rows_exact)
    pf = max(r.axial_stress for r in rows_fast)
    assert abs(pf - pe) / pe < 0.05, (pf, pe)
    header = (tmp_path / "response.csv").read_text().splitlines()[0]
    assert header.endswith(",relaxations,residual"), header


def test_the_speed_against_accuracy_script_runs(tmp_path, capsys):
    # examples/fem/cascade.py, which makes the table of docs/fem.md "Cost",
    # on a tiny specimen: a balanced run and a budget run, one row each.
    args = ["--nx", "2", "--ny", "4", "--directions", "12", "--strain", "0.008", "--steps", "16", "--budgets", "1"]
    assert budgets.main(args + ["--out", str(tmp_path)]) == 0
    table = [line for line in capsys.readouterr().out.splitlines() if line.startswith("| ")]
    assert len(table) == 4, table  # header, rule, two runs
    assert table[2].startswith("| as needed (balanced) |") and table[3].startswith("| 1 |")
    assert (tmp_path / "axial_stress_budgets.png").stat().st_size > 1000


def test_a_figure_before_the_peak_and_a_crash_keep_the_steps_done(tmp_path):
    # A figure step before the peak (no strain since the peak yet) used to
    # raise ZeroDivisionError in band(since_peak=True) and leave the output
    # directory empty; response.csv was written only at the end.
    spec = fem.Biaxial(nx=2, ny=4, directions=12, consolidation_steps=CONSOLIDATION)
    rows = spec.run(0.004, 6, out=tmp_path, figure_steps=[2], progress=False)
    assert "since_peak" not in spec.bands[2] and "accumulated" in spec.bands[2]
    assert (tmp_path / "shear_strain_step0002.png").stat().st_size > 1000
    assert not (tmp_path / "shear_strain_since_peak_step0002.png").exists()
    lines = (tmp_path / "response.csv").read_text().splitlines()
    assert len(lines) == 1 + len(rows) == 7
    # A crash at step 4 keeps steps 1–3 in response.csv, each row written
    # (and flushed) as its step was computed.
    out = tmp_path / "crash"
    spec = fem.Biaxial(nx=2, ny=4, directions=12, consolidation_steps=CONSOLIDATION)
    advance = spec.advance
    seen = []

    def crash_at_step_4(platen):
        if len(seen) == 3:
            # The rows of the steps done are on disk already.
            seen.append((out / "response.csv").read_text().splitlines())
            raise KeyboardInterrupt
        seen.append(None)
        return advance(platen)

    spec.advance = crash_at_step_4
    with pytest.raises(KeyboardInterrupt):
        spec.run(0.004, 6, out=out, figure_steps=[], progress=False)
    assert len(seen[3]) == 4 and seen[3][0].startswith("step,axial_strain")
    assert [line.split(",")[0] for line in (out / "response.csv").read_text().splitlines()[1:]] == ["1", "2", "3"]
    assert (out / "axial_stress.png").stat().st_size > 1000


def test_the_final_message_says_what_was_committed_out_of_balance(tmp_path, capsys):
    # The example ended "4 unbalanced commits in cascades, 0 steps ended
    # unbalanced (relaxation budget spent ...)": the first count was of the
    # intermediate commits of cascades (each balanced again within its
    # step), the second of the steps that ended out of balance. The message
    # now says which is which, and gives the largest residual and its step.
    kw = dict(nx=2, ny=4, directions=12, consolidation_steps=CONSOLIDATION, imperfection=(0.05, 0.3, 0.9))
    for budget in (None, 1):
        spec = fem.Biaxial(**kw, relaxations=budget)
        rows = spec.run(0.008, 16, progress=False)
        msg = fem.balance_summary(rows, spec.tol)
        relaxed = [r for r in rows if r.relaxations > 0]
        ended = [r for r in rows if r.residual > spec.tol]
        worst = max(rows, key=lambda r: r.residual)
        assert relaxed, "a cascade to report"
        assert len(ended) == spec.unbalanced
        assert msg.startswith("16 load steps, "), msg
        assert f"largest residual {worst.residual:.1e} at step {worst.step}" in msg, msg
        commits = sum(r.relaxations for r in relaxed)
        assert f"{len(relaxed)} step{'s' if len(relaxed) > 1 else ''} relaxed a brittle cascade, committing {commits} state" in msg, msg
        if budget is None:
            assert not ended and worst.residual <= spec.tol
            assert "every one ended balanced" in msg and msg.endswith("then balanced again within the step"), msg
        else:
            assert ended
            assert f"{len(ended)} of them ended out of balance (the relaxation budget spent)" in msg, msg
            assert "then balanced again" not in msg, msg
    # The example's last line is that message.
    args = ["--nx", "2", "--ny", "4", "--directions", "12", "--strain", "0.008", "--steps", "16", "--figures", "--out", str(tmp_path)]
    assert fem_main(args) == 0
    last = capsys.readouterr().out.strip().splitlines()[-1]
    assert last.startswith("done in ") and ": 16 load steps, every one ended balanced (largest residual" in last, last
    assert "unbalanced commits" not in last, last


SMALL = ["--nx", "2", "--ny", "4", "--directions", "12", "--strain", "0.008", "--steps", "16", "--figures"]


def run_script(args, cwd):
    """examples/fem/biaxial.py as a user runs it, in a fresh process."""
    script = pathlib.Path(__file__).resolve().parents[2] / "examples" / "fem" / "biaxial.py"
    r = subprocess.run([sys.executable, str(script), *args], cwd=cwd, capture_output=True, text=True, timeout=600)
    assert r.returncode == 0, r.stdout + r.stderr
    return r.stdout


def test_the_example_on_two_dask_workers_gives_the_local_response_csv(tmp_path, capsys):
    # --workers 2: the Gauss points are hbond.DistributedMaterialPoints on a
    # LocalCluster of two worker processes; response.csv (which has no
    # wall-time column) is byte-identical to the local run's, through the
    # brittle cascades of this run (relaxations) included.
    pytest.importorskip("distributed", reason="--workers needs distributed: pip install hbond[distributed]")
    assert fem_main(SMALL + ["--out", str(tmp_path / "local")]) == 0
    local = (tmp_path / "local" / "response.csv").read_bytes()
    assert sum(int(line.split(b",")[7]) for line in local.splitlines()[1:]) > 0, "a cascade on the way"
    out = run_script(SMALL + ["--workers", "2", "--partitions", "3", "--out", str(tmp_path / "w2")], tmp_path)
    assert "Dask LocalCluster of 2 worker processes" in out, out
    assert (tmp_path / "w2" / "response.csv").read_bytes() == local


def test_the_example_on_a_dask_scheduler_gives_the_local_response_csv(tmp_path):
    distributed = pytest.importorskip("distributed", reason="--scheduler needs distributed: pip install hbond[distributed]")
    args = SMALL[:-2] + ["4", "--figures"]  # 4 load steps
    assert fem_main(args + ["--out", str(tmp_path / "local")]) == 0
    with distributed.LocalCluster(n_workers=1, threads_per_worker=1, processes=True, dashboard_address=None) as cluster:
        out = run_script(args + ["--scheduler", cluster.scheduler_address, "--out", str(tmp_path / "remote")], tmp_path)
    assert f"Dask scheduler {cluster.scheduler_address}: 1 worker" in out, out
    assert (tmp_path / "remote" / "response.csv").read_bytes() == (tmp_path / "local" / "response.csv").read_bytes()


def test_partitions_without_a_cluster_are_refused_by_name(tmp_path, capsys):
    with pytest.raises(SystemExit):
        fem_main(SMALL + ["--partitions", "2", "--out", str(tmp_path)])
    assert "--partitions: needs --workers or --scheduler" in capsys.readouterr().err
    with pytest.raises(SystemExit):
        fem_main(SMALL + ["--workers", "0", "--out", str(tmp_path)])
    assert "--workers 0: must be 1 or more" in capsys.readouterr().err
    with pytest.raises(ValueError, match="partitions=2: partitions are those of a Dask client"):
        fem.Biaxial(nx=2, ny=4, directions=12, consolidation_steps=CONSOLIDATION, partitions=2)


class CountingPoints:
    """The material points of a specimen, counting the calls the FE code makes."""

    def __init__(self, points):
        self._points = points
        self.calls = {"integrate": 0, "locate_jump": 0}

    def integrate(self, *args, **kw):
        self.calls["integrate"] += 1
        return self._points.integrate(*args, **kw)

    def locate_jump(self, *args, **kw):
        self.calls["locate_jump"] += 1
        return self._points.locate_jump(*args, **kw)

    def __getattr__(self, name):
        return getattr(self._points, name)


def test_the_fe_code_locates_its_jumps_with_the_library():
    # The jump of a cascade is located by MaterialPoints.locate_jump, the
    # library's one algorithm (docs/theory.md §9.5), in one call per
    # relaxation; the FE code's own bisection made `bisections` (12)
    # integrations of every point per relaxation.
    spec = fem.Biaxial(nx=2, ny=4, directions=12, consolidation_steps=CONSOLIDATION, imperfection=(0.05, 0.3, 0.9))
    spec.points = CountingPoints(spec.points)
    calls = []
    relax, first = fem.cascade.relax, fem.cascade.first_events

    def counted(f):
        def g(points, *args, **kw):
            before = dict(points.calls)
            out = f(points, *args, **kw)
            calls.append({k: points.calls[k] - before[k] for k in before})
            return out

        return g

    fem.cascade.relax, fem.cascade.first_events = counted(relax), counted(first)
    try:
        rows = spec.run(0.008, 16, progress=False)
    finally:
        fem.cascade.relax, fem.cascade.first_events = relax, first
    assert sum(r.relaxations for r in rows) > 0 and sum(c["locate_jump"] for c in calls) > 0, calls
    for c in calls:
        # The two sides' events come from Newton, or two integrations (and
        # two sides with the same events are not a jump: no location).
        assert c["locate_jump"] <= 1 and c["integrate"] <= 2, calls
