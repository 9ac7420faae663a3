"""The second-gradient regularization of the finite-element example
(``--internal-length``, hbond_fem.gradient, docs/fem.md "Regularization"),
on small meshes: no change at all without it, the constant second-gradient
term and its tangent, Newton's convergence with it, the band on two meshes,
and the refusal of bad lengths."""

import math

import numpy as np
import pytest

pytest.importorskip("skfem", reason="scikit-fem is not installed (pip install 'hbond[fem]', i.e. scikit-fem matplotlib)")
pytest.importorskip("scipy", reason="scipy (a dependency of scikit-fem) is not installed")

import hbond_fem as fem  # noqa: E402  (pip install -e examples/fem, as ./scripts/python-tests does)
from hbond_fem.assembly import Assembly  # noqa: E402
from hbond_fem.cli import main as fem_main  # noqa: E402
from hbond_fem.gradient import SecondGradient  # noqa: E402

DIRECTIONS = 30
CONSOLIDATION = 20
SMALL = ["--nx", "4", "--ny", "8", "--directions", "30", "--strain", "0.008", "--steps", "40", "--fast", "--figures"]


def test_without_an_internal_length_the_response_csv_is_unchanged(tmp_path):
    # The flag absent, at 0 and at 0.0: the plain assembly, the same bytes
    # (through brittle cascades and their relaxations: 0.8 % is past the peak).
    for name, extra in (("absent", []), ("zero", ["--internal-length", "0"]), ("zero-float", ["--internal-length", "0.0"])):
        assert fem_main(SMALL + extra + ["--out", str(tmp_path / name)]) == 0
    ref = (tmp_path / "absent" / "response.csv").read_bytes()
    rows = fem.read_response(tmp_path / "absent" / "response.csv")
    assert rows["relaxations"].sum() > 0, "the run should go through a cascade"
    for name in ("zero", "zero-float"):
        assert (tmp_path / name / "response.csv").read_bytes() == ref, name
    spec = fem.Biaxial(nx=2, ny=4, directions=6, consolidation_steps=2, internal_length=0.0)
    assert type(spec.asm) is Assembly and not spec.regularized
    assert spec.u.shape == (spec.specimen.ndofs,)


def test_a_homogeneous_strain_costs_no_second_gradient_energy():
    # The recovered gradient of a linear displacement is its constant
    # gradient at every node (on a distorted mesh too), so the
    # second-gradient force vanishes: a uniform specimen responds as
    # without regularization. A displacement with curvature costs energy.
    for skew, jitter in ((0.0, 0.0), (0.2, 0.15)):
        spec = fem.Specimen(6, 12, skew=skew, jitter=jitter)
        asm = SecondGradient(spec, 0.1, 2.0e7)
        x, y = spec.mesh.p
        nd = spec.basis.nodal_dofs
        u = np.zeros(spec.ndofs)
        u[nd[0]] = 1e-3 * x + 2e-3 * y
        u[nd[1]] = -4e-3 * y + 0.5e-3 * x
        v = asm.recovered_gradient(u)
        assert np.allclose(v, np.array([[1e-3], [2e-3], [0.5e-3], [-4e-3]]), rtol=0, atol=1e-15), np.abs(v).max()
        k = asm.linear
        scale = abs(k).max() * np.abs(u).max()
        assert np.abs(k @ u).max() <= 1e-10 * scale, (np.abs(k @ u).max(), scale)
        assert asm.second_gradient_energy(u) <= 1e-12 * scale * np.abs(u).max() * spec.ndofs
        bent = np.zeros(spec.ndofs)
        bent[nd[0]] = 1e-3 * y**2
        assert asm.second_gradient_energy(bent) > 0.0
        # Symmetric (it is the Hessian of an energy) and positive semi-definite.
        assert abs(k - k.T).max() <= 1e-12 * abs(k).max()
        w = np.linalg.eigvalsh(k.toarray())
        assert w.min() >= -1e-10 * w.max()


def test_the_regularized_tangent_is_the_derivative_of_the_residual():
    # K = K_points + K2, against central differences of the internal force,
    # on a bonded elastic state.
    spec = fem.Biaxial(nx=3, ny=6, directions=DIRECTIONS, consolidation_steps=CONSOLIDATION, internal_length=0.1)
    asm = spec.asm
    rng = np.random.default_rng(1)
    u0 = np.zeros(asm.ndofs)
    u0[spec.specimen.top_y] = -2e-4
    u0 += 1e-5 * rng.standard_normal(asm.ndofs)
    stress, d = spec.points.integrate(asm.strain_of(u0), tangent=True)
    spec.points.revert()
    k = asm.stiffness(d)
    du = 1e-5 * rng.standard_normal(asm.ndofs)
    h = 1e-3
    fp, _ = spec.points.integrate(asm.strain_of(u0 + h * du), tangent=False)
    spec.points.revert()
    fm, _ = spec.points.integrate(asm.strain_of(u0 - h * du), tangent=False)
    spec.points.revert()
    assert spec.points.trial_events.sum() == 0
    fd = (asm.internal_force(fp, u0 + h * du) - asm.internal_force(fm, u0 - h * du)) / (2 * h)
    exact = k @ du
    assert np.linalg.norm(fd - exact) <= 1e-6 * np.linalg.norm(exact), np.linalg.norm(fd - exact) / np.linalg.norm(exact)
    # The second-gradient part matters here, so the check covers it.
    assert np.linalg.norm(asm.linear @ du) > 1e-3 * np.linalg.norm(exact)


@pytest.mark.parametrize("linear_solver", ["direct", "krylov"])
def test_newton_converges_quadratically_with_the_regularized_tangent(linear_solver):
    # A uniform specimen deforms homogeneously, which the second gradient
    # does not see: a horizontal point force at the centre makes the
    # elastic field non-uniform, so the constant K2 takes part in every
    # Newton iteration. The Krylov solves (docs/fem.md, "A faster solve")
    # are exact to 1e-10 of the residual, so Newton stays quadratic.
    spec = fem.Biaxial(
        nx=4, ny=8, directions=DIRECTIONS, consolidation_steps=CONSOLIDATION, tol=1e-8, internal_length=0.1, linear_solver=linear_solver
    )
    assert isinstance(spec.asm, SecondGradient)
    p, nd = spec.mesh.p, spec.basis.nodal_dofs
    centre = int(np.argmin((p[0] - 0.5) ** 2 + (p[1] - 1.0) ** 2))
    spec.specimen.fext[nd[0, centre]] += 5e3
    rows = spec.run(0.004, 10, progress=False)
    assert spec.asm.second_gradient_energy(spec.u) > 0.0
    if linear_solver == "krylov":
        assert spec.asm.linear_solver.krylov_solves > 0
    elastic = [r for r in rows if r.bond_failure_ratio == 0.0]
    assert len(elastic) >= 5
    tested = 0
    for r in elastic:
        assert r.iterations <= 3, (r.step, r.residuals)
        assert r.residuals[-1] <= 1e-8
        for before, after in zip(r.residuals, r.residuals[1:]):
            if before > 1e-6:
                assert after <= before**1.5, r.residuals
                tested += 1
    assert tested >= 5


BAND = dict(directions=DIRECTIONS, consolidation_steps=CONSOLIDATION, imperfection=(0.05, 0.3, 0.9), relaxations=1, bisections=4, max_iterations=8)


def test_two_meshes_with_the_same_internal_length_give_the_same_band_inclination():
    # The meshes h and h/2 (4×8 and 8×16), ℓ = 0.02 m, the same weak
    # element, 1 % in 50 steps with --fast (about 0.3 % past the peak): the
    # bands of shear strain since the peak, one line each, agree in
    # inclination within TOLERANCE_DEG (53.0° and 50.2° when measured). Not
    # robust on meshes this small: 6×12 gives a wedge (docs/fem.md,
    # "Regularization").
    TOLERANCE_DEG = 5.0
    fits = {}
    for nx, ny in ((4, 8), (8, 16)):
        spec = fem.Biaxial(nx=nx, ny=ny, internal_length=0.02, **BAND)
        rows = spec.run(0.01, 50, progress=False)
        stress = np.array([r.axial_stress for r in rows])
        assert int(np.argmax(stress)) < len(rows) - 10, "the run should go past the peak"
        fits[nx] = spec.band(since_peak=True)
        assert fits[nx]["aspect"] > 2.5, fits[nx]  # a band, not a diffuse zone
    a, b = fits[4]["inclination_deg"], fits[8]["inclination_deg"]
    assert abs(a - b) <= TOLERANCE_DEG, fits


@pytest.mark.parametrize(
    "value, reason",
    [
        ("-0.1", "--internal-length -0.1: must be 0 or more"),
        ("nan", "--internal-length nan: must be finite"),
        ("inf", "--internal-length inf: must be finite"),
        ("1.5", "--internal-length 1.5: larger than the specimen (1 m × 2 m): at most its width, 1 m"),
    ],
)
def test_a_bad_internal_length_is_refused_by_name(tmp_path, capsys, value, reason):
    with pytest.raises(SystemExit) as e:
        fem_main(SMALL + ["--internal-length", value, "--out", str(tmp_path)])
    assert e.value.code == 2
    assert reason in capsys.readouterr().err
    assert not (tmp_path / "response.csv").exists()


def test_the_library_refuses_a_bad_internal_length_by_name():
    for value in (-1.0, math.nan, math.inf, 2.5, "a"):
        with pytest.raises(ValueError, match="internal_length"):
            fem.Biaxial(nx=2, ny=4, directions=6, consolidation_steps=2, internal_length=value)
    with pytest.raises(ValueError, match="folds"):
        fem.Specimen(10, 20, skew=0.5)


def test_the_band_width_is_the_full_width_at_half_maximum_across_the_band():
    # A synthetic band: a Gaussian profile of standard deviation 0.08 m
    # across a line at 50° through the centre of the specimen, on the Gauss
    # points of a 40×80 mesh; its full width at half maximum is 2.355 × 0.08 m.
    from hbond_fem.post import fit_band
    from hbond_fem.regularization import band_width

    spec = fem.Specimen(40, 80)
    x, y = spec.xq[0].ravel(), spec.xq[1].ravel()
    t = np.radians(50.0)
    across = -(x - 0.5) * np.sin(t) + (y - 1.0) * np.cos(t)
    sigma = 0.08
    g = 1e-3 + np.exp(-0.5 * (across / sigma) ** 2)
    fit = fit_band(x, y, g, spec.width / spec.nx)
    assert abs(fit["inclination_deg"] - 50.0) < 1.0, fit
    sel = g >= 0.5 * g.max()
    centre = np.array([np.average(x[sel], weights=g[sel]), np.average(y[sel], weights=g[sel])])
    w = band_width(x, y, g, fit, centre)
    expected = 2.0 * math.sqrt(2.0 * math.log(2.0)) * sigma
    assert abs(w - expected) <= 0.05 * expected, (w, expected)
    # The conjugate orientation (falling to the right) too.
    across = -(x - 0.5) * np.sin(-t) + (y - 1.0) * np.cos(-t)
    g = 1e-3 + np.exp(-0.5 * (across / sigma) ** 2)
    fit = fit_band(x, y, g, spec.width / spec.nx)
    w = band_width(x, y, g, fit, centre)
    assert abs(w - expected) <= 0.05 * expected, (w, expected)


def test_the_active_band_is_measured_between_two_saved_steps(tmp_path, capsys):
    # Two saved steps of a 20×40 run: by step 80 a wide band at −50° (the
    # diffuse strain of the drop); from step 80 to 100 a narrow one at 45°
    # (FWHM 2.355 × 0.05 m) on top, and a weaker one parallel to it, 0.6 m
    # away. Since the peak the wide band dominates; with --since 80 the
    # narrow one is measured alone, without its parallel neighbour.
    from hbond_fem.regularization import main as reg_main

    spec = fem.Specimen(20, 40)
    x, y = spec.xq[0].ravel(), spec.xq[1].ravel()

    def band(deg, sigma, offset=0.0):
        t = np.radians(deg)
        return np.exp(-0.5 * ((-(x - 0.5) * np.sin(t) + (y - 1.0) * np.cos(t) - offset) / sigma) ** 2)

    run = tmp_path / "run"
    run.mkdir()
    wide = 1e-3 + 4.0 * band(-50.0, 0.25)
    u = np.zeros(spec.basis.N)
    zero = np.zeros_like(x)
    np.savez(run / "fields_step0080.npz", x=x, y=y, gamma=wide, gamma_at_peak=zero, u=u)
    np.savez(run / "fields_step0100.npz", x=x, y=y, gamma=wide + band(45.0, 0.05) + 0.7 * band(45.0, 0.05, 0.6), gamma_at_peak=zero, u=u)
    rows = ["step,axial_strain,axial_stress,volumetric_strain,bond_failure_ratio,newton_iterations,step_cuts,relaxations,residual"]
    rows += [f"{i},{0.0002 * i!r},{5e5 - 1e3 * abs(i - 40)!r},0.0,0.0,2,0,0,0.0" for i in range(1, 101)]
    (run / "response.csv").write_text("\n".join(rows) + "\n")
    spec_arg = f"{run}:synthetic:20:40"
    expected = 2.0 * math.sqrt(2.0 * math.log(2.0)) * 0.05

    def table_row(extra):
        assert reg_main([str(tmp_path / "out"), spec_arg, "--step", "100", *extra]) == 0
        return [line for line in capsys.readouterr().out.splitlines() if line.startswith("| synthetic |")][0].split("|")

    since_peak = table_row([])
    # The fit sees the wide band (cut by the sides) with the narrow one on it.
    assert float(since_peak[5].strip(" m")) > 2.0 * expected, since_peak
    active = table_row(["--since", "80"])
    assert float(active[2].strip(" °")) == pytest.approx(45.0, abs=2.0), active
    width = float(active[5].strip(" m"))
    assert width == pytest.approx(expected, rel=0.15), (width, expected)
    assert (tmp_path / "out" / "shear_since_peak.png").stat().st_size > 0
    with pytest.raises(SystemExit):
        reg_main([str(tmp_path / "out"), spec_arg, "--step", "100", "--since", "100"])
