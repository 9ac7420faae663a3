"""The LAMMPS driver of examples/dem on a small specimen: a smoke test and its pitfalls.

Runs when the `dem` extra is installed (`pip install 'hbond[dem]'`: lammps
and mpich); skipped otherwise. 300 disks, 0.5 % of axial strain: about
half a minute on one core, most of it the compaction.
"""

import math
import sys

import numpy as np
import pytest

from conftest import ROOT

sys.path.insert(0, str(ROOT / "examples" / "dem"))
import bonded_dem  # noqa: E402

try:
    bonded_dem.load_lammps()
except (ImportError, OSError) as e:  # pragma: no cover - without the extra
    pytest.skip(f"the dem extra is not installed (pip install 'hbond[dem]'): {e}", allow_module_level=True)

SPEC = bonded_dem.Specimen(disks=300, seed=3)
PRESSURE = 1.0


@pytest.fixture(scope="module")
def restart(tmp_path_factory):
    """A specimen of 300 disks compacted to PRESSURE, written to a restart."""
    path = tmp_path_factory.mktemp("dem") / "compacted.restart"
    dem = bonded_dem.Dem(SPEC)
    dem.create()
    assert dem.lmp.get_natoms() == SPEC.disks
    dem.compact(PRESSURE)
    s11, s22, _ = dem.stress()
    assert abs((s11 + s22) / 2 - PRESSURE) < 0.01 * PRESSURE and abs(s11 - s22) < 0.01 * PRESSURE
    dem.cmd(f"write_restart {path}")
    dem.close()
    return path


def test_a_restart_read_back_has_the_contacts_and_stress_it_was_written_with(restart, tmp_path):
    dem = bonded_dem.from_restart(SPEC, str(restart))
    check = dem.check_restart(str(tmp_path / "again.restart"))
    dem.close()
    assert check["contacts_before"] > SPEC.disks, check   # a jammed packing: over 1 contact per disk
    assert check["contacts_after"] == check["contacts_before"], check
    assert math.isclose(check["p_after"], check["p_before"], rel_tol=1e-9), check


def test_bonds_made_after_resetting_the_orientations_start_unloaded(restart):
    dem = bonded_dem.from_restart(SPEC, str(restart))
    contacts = dem.contacts()
    pairs, r0, load = dem.bond_contacts()
    assert len(pairs) == len(contacts) == len(r0) == int(dem.lmp.extract_global("nbonds"))
    assert load < 0.01, load
    dem.close()


def test_bonds_made_on_rotated_particles_start_loaded(restart):
    # The compaction turned the particles; without the reset the bonds push
    # them apart at once (or lose atoms).
    dem = bonded_dem.from_restart(SPEC, str(restart))
    try:
        _, _, load = dem.bond_contacts(reset_orientation=False)
    except Exception as e:  # LAMMPS: "Lost atoms"
        assert "Lost atoms" in str(e) or "atoms" in str(e), e
    else:
        assert load > 1.0, load
    finally:
        dem.close()


def test_create_bonds_many_bonds_by_distance_not_by_radii(restart):
    dem = bonded_dem.from_restart(SPEC, str(restart))
    contacts = {(a, b) for a, b, _ in dem.contacts()}
    # One mean diameter as the fixed cutoff: pairs of small disks apart
    # within it are bonded, touching pairs of large disks beyond it are not.
    # (create_bonds many wants the 1-2 pair weight 0, so bonds without overlay/pair.)
    s = SPEC
    dem.cmd("bond_style bpm/rotational break no smooth no")
    dem.cmd(f"bond_coeff 1 {s.kr} {s.ks} {s.kt_twist} {s.kb} {s.fcr} {s.fcs} {s.tct} {s.tcb} 0 0 0 0")
    dem.cmd("special_bonds lj 0 1 1 coul 0 1 1")
    dem.cmd("create_bonds many all all 1 0.0 1.0")
    dem.cmd("compute bids all property/local batom1 batom2")
    dem.cmd("compute blen all bond/local dist")
    dem.cmd("run 0")
    many = set(dem.bond_ids())
    dem.close()
    assert many != contacts
    assert len(many - contacts) > 0 and len(contacts - many) > 0


def test_a_short_biaxial_test_is_quasi_static_and_writes_its_rows(restart, tmp_path):
    test = bonded_dem.Test("smoke", PRESSURE, strain=0.005)
    run = bonded_dem.run_test(SPEC, test, str(restart))
    assert run.bonds == run.contacts > SPEC.disks
    rows = run.rows
    assert len(rows) == 11
    eps = np.array([r["eps11"] for r in rows])
    assert np.allclose(np.diff(eps), test.every, rtol=0.01)
    # The lateral boundary holds its stress, the axial one is loaded.
    s22 = np.array([r["sigma22"] for r in rows[1:]])
    assert np.max(np.abs(s22 / PRESSURE - 1)) < 0.05, s22
    q = np.array([r["q"] for r in rows])
    assert q[0] < 0.05 and q[4] > 0.5 and np.all(np.diff(q[:5]) > 0), q
    # Quasi-static: inertial number, kinetic energy, unbalanced force.
    assert run.checks["inertial_number_max"] < 1e-3
    assert run.checks["ke_ratio_max"] < 0.1
    assert run.checks["force_ratio_max"] < 0.3
    assert run.checks["bond_force_at_creation"] < 0.01
    fr = np.array([r["broken_fraction"] for r in rows])
    assert np.all(np.diff(fr) >= 0) and 0 <= fr[-1] <= 1
    assert np.allclose(fr, [r["broken_opened_fraction"] + r["broken_closed_fraction"] for r in rows])
    bonded_dem.write(run, SPEC, str(tmp_path), "smoke")
    header = (tmp_path / "smoke.csv").read_text().splitlines()[0].split(",")
    for c in ("eps11", "eps22", "eps_v", "sigma11", "sigma22", "q", "p", "broken_fraction",
              "broken_000", "broken_170", "inertial_number", "ke_ratio", "force_ratio"):
        assert c in header, c
    assert (tmp_path / "smoke.json").is_file()


def test_the_proportional_path_keeps_the_volume():
    # lambda = -1: eps22 = -eps11, so eps_v stays 0 (engineering strains), from a fresh specimen.
    spec = bonded_dem.Specimen(disks=120, seed=5)
    dem = bonded_dem.Dem(spec)
    dem.create()
    dem.compact(PRESSURE)
    pairs, r0, _ = dem.bond_contacts()
    rows = dem.shear(bonded_dem.Test("prop", PRESSURE, path="proportional", strain=0.002), pairs, r0)
    dem.close()
    assert max(abs(r["eps_v"]) for r in rows) < 1e-9
    assert rows[-1]["eps22"] == pytest.approx(-rows[-1]["eps11"], rel=1e-9)
