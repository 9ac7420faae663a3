"""The Krylov linear solver of the finite-element example
(``--linear-solver krylov``, hbond_fem.solver.KrylovSolver, docs/fem.md "A
faster solve"): its solves against SuperLU's, the renewal of its factors,
a balanced run against the direct one, and the refusal of bad input."""

import numpy as np
import pytest

pytest.importorskip("skfem", reason="scikit-fem is not installed (pip install 'hbond[fem]', i.e. scikit-fem matplotlib)")
pytest.importorskip("scipy", reason="scipy (a dependency of scikit-fem) is not installed")

import scipy.sparse.linalg as spla  # noqa: E402

import hbond_fem as fem  # noqa: E402  (pip install -e examples/fem, as ./scripts/python-tests does)
from hbond_fem.cli import main as fem_main  # noqa: E402
from hbond_fem.solver import KrylovSolver, solve  # noqa: E402

DIRECTIONS = 30
CONSOLIDATION = 20


def stiffness(spec, d):
    """The stiffness of the free unknowns for the tangents ``d``, CSC."""
    free = spec.asm.free
    return spec.asm.stiffness(d)[free][:, free].tocsc()


def test_a_krylov_solve_is_the_direct_solve_to_its_tolerance():
    # The regularized 6×12 mesh: the factors of the consolidated stiffness,
    # then a stiffness whose points lost most of their stiffness at random
    # (a cascade's change): GMRES on the old factors gives SuperLU's
    # solution to rtol, without a new factorization.
    spec = fem.Biaxial(nx=6, ny=12, directions=DIRECTIONS, consolidation_steps=CONSOLIDATION, internal_length=0.1)
    _, d = spec.points.integrate(np.zeros((spec.n, 3)), tangent=True)
    spec.points.revert()
    k0 = stiffness(spec, d)
    rng = np.random.default_rng(3)
    soft = d.copy()
    soft[rng.random(spec.n) < 0.1] *= 0.05
    k1 = stiffness(spec, soft)
    b = rng.standard_normal(k0.shape[0])
    krylov = KrylovSolver(ordering=spec.asm.ordering, rtol=1e-10)
    x0 = krylov.solve(k0, b)
    assert (krylov.factorizations, krylov.krylov_solves) == (1, 0)
    x1 = krylov.solve(k1, b)
    assert (krylov.factorizations, krylov.krylov_solves) == (1, 1)
    assert 1 <= krylov.krylov_iterations <= krylov.max_iterations
    for k, x in ((k0, x0), (k1, x1)):
        direct = spla.spsolve(k, b, permc_spec=spec.asm.ordering)
        assert np.linalg.norm(k @ x - b) <= 1e-10 * np.linalg.norm(b)
        assert np.linalg.norm(x - direct) <= 1e-7 * np.linalg.norm(direct), np.linalg.norm(x - direct) / np.linalg.norm(direct)
    # solve() takes the assembly's Krylov solver when it has one.
    spec.asm.linear_solver = krylov
    x2 = solve(spec.asm, k1, b)
    assert krylov.krylov_solves == 2
    assert np.linalg.norm(k1 @ x2 - b) <= 1e-10 * np.linalg.norm(b)


def test_the_factors_are_renewed_when_gmres_misses():
    # Two GMRES iterations allowed: on a stiffness far from the factored
    # one GMRES cannot reach rtol, so the solver factors anew and solves
    # directly; the answer is exact either way.
    spec = fem.Biaxial(nx=4, ny=8, directions=DIRECTIONS, consolidation_steps=CONSOLIDATION, internal_length=0.1)
    _, d = spec.points.integrate(np.zeros((spec.n, 3)), tangent=True)
    spec.points.revert()
    rng = np.random.default_rng(5)
    far = d * rng.uniform(0.01, 1.0, size=(spec.n, 1, 1))
    k0, k1 = stiffness(spec, d), stiffness(spec, far)
    b = rng.standard_normal(k0.shape[0])
    krylov = KrylovSolver(ordering=spec.asm.ordering, max_iterations=2, refactor_after=1)
    krylov.solve(k0, b)
    x = krylov.solve(k1, b)
    assert krylov.factorizations == 2 and krylov.krylov_solves == 0
    assert np.linalg.norm(k1 @ x - b) <= 1e-10 * np.linalg.norm(b)
    # A solve that needs more than refactor_after iterations is kept, and
    # the next one starts from new factors.
    krylov = KrylovSolver(ordering=spec.asm.ordering, max_iterations=40, refactor_after=1)
    krylov.solve(k0, b)
    krylov.solve(k1, b)
    assert krylov.krylov_solves == 1 and krylov.krylov_iterations > 1
    krylov.solve(k1, b)
    assert krylov.factorizations == 2


def test_a_balanced_run_with_krylov_solves_is_the_direct_run():
    # Every step balanced (no budget) on 4×8, ℓ = 0.1 m, through the peak
    # and its cascade: the elastic steps agree to 1e-9 of the stress, and the
    # whole curve within TOLERANCE of the peak (a cascade may resolve in
    # another order when the solves differ at round-off level: 0.66 % when
    # measured, 22 relaxations against 12; at ℓ = 0.05 m, which 4×8 does
    # not resolve, the drop came one step apart, 24 %).
    TOLERANCE = 0.02
    kw = dict(
        nx=4,
        ny=8,
        directions=DIRECTIONS,
        consolidation_steps=CONSOLIDATION,
        internal_length=0.1,
        imperfection=(0.05, 0.3, 0.9),
        max_iterations=8,
        bisections=4,
    )
    runs = {}
    for name in ("direct", "krylov"):
        spec = fem.Biaxial(linear_solver=name, **kw)
        runs[name] = (spec, spec.run(0.008, 40, progress=False))
    (ds, direct), (ks, krylov) = runs["direct"], runs["krylov"]
    assert ds.asm.linear_solver is None and ks.asm.linear_solver.krylov_solves > 0
    assert ks.asm.linear_solver.factorizations < ks.asm.linear_solver.krylov_solves
    assert all(r.residual <= 1e-8 for r in direct + krylov), "every step balanced"
    assert sum(r.relaxations for r in direct) > 0, "the run should go through a cascade"
    a = np.array([r.axial_stress for r in direct])
    b = np.array([r.axial_stress for r in krylov])
    elastic = [i for i, r in enumerate(direct) if r.bond_failure_ratio == 0.0]
    assert len(elastic) >= 10
    assert np.abs(a[elastic] - b[elastic]).max() <= 1e-9 * np.abs(a).max()
    assert np.abs(a - b).max() <= TOLERANCE * np.abs(a).max(), np.abs(a - b).max() / np.abs(a).max()


def test_a_bad_linear_solver_is_refused_by_name(tmp_path, capsys):
    with pytest.raises(SystemExit) as e:
        fem_main(["--nx", "2", "--ny", "4", "--linear-solver", "lu", "--out", str(tmp_path)])
    assert e.value.code == 2
    err = capsys.readouterr().err
    assert "--linear-solver" in err and "'lu'" in err and "direct" in err and "krylov" in err
    assert not (tmp_path / "response.csv").exists()
    with pytest.raises(ValueError, match="linear_solver 'lu': must be one of direct, krylov"):
        fem.Biaxial(nx=2, ny=4, directions=6, consolidation_steps=2, linear_solver="lu")
    for kw, text in (
        (dict(rtol=0.0), "rtol 0.0: must lie in"),
        (dict(rtol=1.5), "rtol 1.5: must lie in"),
        (dict(max_iterations=0), "must be 1 or more"),
    ):
        with pytest.raises(ValueError, match=text):
            KrylovSolver(**kw)
