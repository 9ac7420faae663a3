"""Bonded-DEM reference tests with LAMMPS: a 2D periodic assembly of bonded disks.

The specimen (docs/dem.md):

- ``N`` polydisperse disks, diameters uniform on ``[0.75, 1.25] d`` (d = 1,
  the mean diameter), density 1 per unit area, in a periodic box;
- frictional granular contacts (``pair_style granular``: Hooke normal
  spring ``kn``, linear tangential spring with history ``kt``, Coulomb
  friction ``mu``);
- ``bpm/rotational`` bonds at every contact after the compaction, with
  finite tension, shear and bending strengths, acting in parallel with the
  granular contact (``overlay/pair``);
- an isotropic compaction to the confining pressure (friction lowered to
  ``mu_compaction`` for a dense packing), then a shear stage: the axial
  direction (1, LAMMPS's y) shortened at a constant engineering rate and
  the lateral stress (2, x) held by ``fix press/berendsen`` (biaxial), or
  the lateral strain imposed as ``eps22 = lambda eps11`` (proportional).

Units are the DEM's own (LAMMPS ``units lj``): lengths in mean diameters,
stresses in force per length (the 2D stress of a unit thickness),
stiffnesses in force per length per unit thickness. docs/dem.md gives the
conversion to hbond's SI units. Signs are hbond's: compression positive
(LAMMPS's pressure tensor already is), q = sigma11 - sigma22,
eps_v = eps11 + eps22 (docs/theory.md eq. (2)).

Every row (one every ``--every`` of axial strain) carries the quasi-static
checks: the inertial number I = rate d sqrt(rho / p), the kinetic energy
over the work scale p A eps (``ke_ratio``), and the unbalanced force
ratio. ``--tests ... rate`` runs the biaxial test at the middle pressure
again at half the rate, to half the strain (``rate-half-p1``), for a rate
check against the full-rate test (tests/python/test_dem.py compares them).

The MPI library: the ``lammps`` wheel links ``libmpi.so.12``, which the
``mpich`` wheel installs into ``<prefix>/lib`` of the environment, outside
the loader's path. :func:`load_lammps` loads it from ``sys.prefix`` (or
``$HBOND_MPI_LIB``) with ``RTLD_GLOBAL`` before importing ``lammps``, so
neither ``LD_LIBRARY_PATH`` nor ``mpirun`` is needed for a serial run.

Pitfalls handled (tested by tests/python/test_dem_lammps.py):

- after ``read_restart`` the granular pair style and its coefficients are
  given again and the neighbor list rebuilt from the particles' radii, so
  the contacts are those of the written state (``check_restart``);
- the particles' orientations are reset to the identity (and their spins
  and velocities zeroed) before the bonds are made, so that no bond starts
  loaded (``bond_contacts``);
- ``create_bonds many`` bonds by a fixed distance, not by the particles'
  radii: the contacts are found here (overlap of ``r_i + r_j``, minimum
  image) and each is bonded with ``create_bonds single/bond``.

Run ``python examples/dem/bonded_dem.py --help``; examples/dem/README.md
gives the command that made the committed references.
"""

from __future__ import annotations

import argparse
import ctypes
import json
import math
import os
import sys
import time
from dataclasses import asdict, dataclass, field
from typing import Any, Dict, List, Optional, Tuple

import numpy as np

#: Orientation bins of the broken-bond fractions, degrees from axis 1.
BIN_DEG = 10


def load_lammps() -> Any:
    """Import the ``lammps`` module, loading the MPI library of the ``mpich`` wheel first."""
    lib = os.environ.get("HBOND_MPI_LIB") or os.path.join(sys.prefix, "lib", "libmpi.so.12")
    if os.path.exists(lib):
        ctypes.CDLL(lib, mode=ctypes.RTLD_GLOBAL)
    import lammps  # noqa: E402  (after the MPI library)

    return lammps


@dataclass
class Specimen:
    """The DEM's parameters, in its own units (mean diameter 1, density 1)."""

    disks: int = 1000
    seed: int = 1
    d_min: float = 0.75
    d_max: float = 1.25
    density: float = 1.0
    kn: float = 1000.0           # contact normal stiffness
    kt: float = 800.0            # contact tangential stiffness
    mu: float = 0.5              # contact friction during the shear stage
    mu_compaction: float = 0.1   # contact friction during the compaction
    damp_n: float = 0.3          # contact damping (mass_velocity), normal
    kr: float = 1000.0           # bond normal stiffness
    ks: float = 800.0            # bond shear stiffness
    kb: float = 60.0             # bond bending stiffness
    kt_twist: float = 60.0       # bond twisting stiffness (no effect in 2D)
    fcr: float = 4.0             # bond tensile strength (force)
    fcs: float = 4.0             # bond shear strength (force)
    tcb: float = 1.0             # bond bending strength (torque)
    tct: float = 1.0e6           # bond twisting strength (no effect in 2D)
    bond_damp: float = 2.0       # bond normal and shear damping
    bond_damp_rot: float = 0.2   # bond rolling and twisting damping
    dt: float = 0.003
    servo_modulus: float = 10.0   # the lateral servo's modulus (press/berendsen), far below the packing's
    servo_period: float = 0.6    # and its period (200 steps)
    packing_start: float = 0.3   # area fraction of the initial gas


@dataclass
class Test:
    """One test: a confining pressure and a path."""

    name: str
    pressure: float
    path: str = "biaxial"        # "biaxial" or "proportional"
    lam: float = -1.0            # d eps22 = lam d eps11 on the proportional path
    bonded: bool = True
    strain: float = 0.04
    rate: float = 1.0e-4         # axial engineering strain rate
    every: float = 5.0e-4        # a row every this much axial strain


@dataclass
class Run:
    """The outcome of a test: its rows and what it cost."""

    test: Test
    rows: List[Dict[str, float]]
    bonds: int
    contacts: int
    seconds_compaction: float
    seconds_shear: float
    checks: Dict[str, float] = field(default_factory=dict)


class Dem:
    """One LAMMPS instance: a specimen compacted to a pressure, then sheared."""

    def __init__(self, spec: Specimen, log: Optional[str] = None) -> None:
        self.spec = spec
        lammps = load_lammps()
        args = ["-log", log or "none", "-screen", "none", "-nocite"]
        self.lmp = lammps.lammps(cmdargs=args)
        self.cmd = self.lmp.command

    # -- setup -----------------------------------------------------------

    def _styles(self, mu: float, bonds: bool = True) -> None:
        s = self.spec
        c = self.cmd
        c("pair_style granular")
        c(f"pair_coeff * * hooke {s.kn} {s.damp_n} tangential linear_history {s.kt} 0.5 {mu} "
          "damping mass_velocity")
        if bonds:
            c("bond_style bpm/rotational overlay/pair yes")
            c(f"bond_coeff 1 {s.kr} {s.ks} {s.kt_twist} {s.kb} {s.fcr} {s.fcs} {s.tct} {s.tcb} "
              f"{s.bond_damp} {s.bond_damp} {s.bond_damp_rot} {s.bond_damp_rot}")
            c("special_bonds lj 1 1 1 coul 1 1 1")
        c("comm_modify vel yes")
        # Skin: a tenth of the smallest diameter; rebuilt whenever a particle moved half of it.
        c(f"neighbor {0.1 * s.d_min} bin")
        c("neigh_modify delay 0 every 1 check yes")

    def create(self) -> None:
        """The gas of disks in a periodic square box."""
        s = self.spec
        c = self.cmd
        area = s.disks * math.pi * (s.d_min ** 2 + s.d_min * s.d_max + s.d_max ** 2) / 12.0
        side = math.sqrt(area / s.packing_start)
        c("units lj")
        c("dimension 2")
        c("boundary p p p")
        c("atom_style bpm/sphere")
        c(f"region box block 0 {side} 0 {side} -0.5 0.5")
        c("create_box 1 box bond/types 1 extra/bond/per/atom 12 extra/special/per/atom 60")
        c(f"create_atoms 1 random {s.disks} {s.seed} NULL overlap {s.d_max} maxtry 1000")
        if self.lmp.get_natoms() != s.disks:
            raise RuntimeError(f"disks: only {self.lmp.get_natoms()} of {s.disks} disks could be placed "
                               f"at an area fraction of {s.packing_start}; lower packing_start")
        c(f"variable dia atom {s.d_min}+{s.d_max - s.d_min}*random(0,1,{s.seed + 1})")
        c("set group all diameter v_dia")
        c(f"set group all density/disc {s.density}")
        c(f"velocity all create 0.0 {s.seed + 2}")
        self._styles(s.mu_compaction)
        c(f"timestep {s.dt}")
        c("fix integrate all nve/bpm/sphere disc")
        c("fix plane all enforce2d")
        c("compute stress all pressure NULL virial")
        c("compute ke all ke")
        c("compute rke all erotate/sphere")
        c("thermo_style custom step ke c_stress[1] c_stress[2] c_stress[4] lx ly")
        c("thermo 100000")

    # -- measures ----------------------------------------------------------

    def stress(self) -> Tuple[float, float, float]:
        """(sigma11, sigma22, sigma12): axial (y), lateral (x), compression positive."""
        p = self.lmp.numpy.extract_compute("stress", 0, 1)
        return float(p[1]), float(p[0]), float(p[3])

    def box(self) -> Tuple[float, float]:
        lo, hi = self.lmp.extract_global("boxlo"), self.lmp.extract_global("boxhi")
        return hi[0] - lo[0], hi[1] - lo[1]

    def kinetic(self) -> float:
        self.cmd("variable kinetic equal c_ke+c_rke")
        return float(self.lmp.extract_variable("kinetic"))

    def atoms(self) -> Tuple[np.ndarray, np.ndarray, np.ndarray]:
        """(ids, positions (n, 2), radii) of the local atoms (all of them: one process)."""
        n = self.lmp.extract_setting("nlocal")
        ids = np.array(self.lmp.numpy.extract_atom("id")[:n], dtype=np.int64)
        x = np.array(self.lmp.numpy.extract_atom("x")[:n, :2], dtype=np.float64)
        r = np.array(self.lmp.numpy.extract_atom("radius")[:n], dtype=np.float64)
        return ids, x, r

    def contacts(self) -> List[Tuple[int, int, float]]:
        """Every pair of disks that overlap (r_i + r_j, minimum image): (id_i, id_j, angle_deg)."""
        ids, x, r = self.atoms()
        lx, ly = self.box()
        out = []
        for i in range(len(ids) - 1):
            d = x[i + 1:] - x[i]
            d[:, 0] -= lx * np.round(d[:, 0] / lx)
            d[:, 1] -= ly * np.round(d[:, 1] / ly)
            dist = np.hypot(d[:, 0], d[:, 1])
            for j in np.flatnonzero(dist < r[i] + r[i + 1:]):
                out.append((int(ids[i]), int(ids[i + 1 + j]), _angle(d[j])))
        return out

    def force_ratio(self) -> float:
        """The unbalanced force: mean |net force| over mean contact force (p d)."""
        n = self.lmp.extract_setting("nlocal")
        f = np.array(self.lmp.numpy.extract_atom("f")[:n, :2])
        s11, s22, _ = self.stress()
        p = max((s11 + s22) / 2.0, 1e-30)
        return float(np.mean(np.hypot(f[:, 0], f[:, 1])) / p)

    # -- stages ------------------------------------------------------------

    def compact(self, pressure: float, tol: float = 0.01, chunk: int = 2000,
                max_steps: int = 400000) -> int:
        """Isotropic compaction to ``pressure`` (Berendsen barostat on the virial stress, viscous damping)."""
        s = self.spec
        c = self.cmd
        c(f"fix damp all viscous {0.5 * math.sqrt(s.kn * s.density)}")
        # The gas is shrunk at a fixed rate to an area fraction below jamming,
        # then the barostat takes it to the pressure.
        lx, ly = self.box()
        scale = math.sqrt(s.packing_start / 0.78)
        c(f"fix shrink all deform 1 x final 0 {lx * scale} y final 0 {ly * scale} remap x")
        c("run 30000")
        c("unfix shrink")
        c(f"fix press all press/berendsen aniso {pressure} {pressure} {100 * s.dt} modulus {0.5 * s.kn} dilate all")
        c("fix_modify press press stress")
        steps = 0
        while steps < max_steps:
            c(f"run {chunk}")
            steps += chunk
            s11, s22, _ = self.stress()
            p = (s11 + s22) / 2.0
            ke = self.kinetic()
            lx, ly = self.box()
            if abs(p - pressure) < tol * pressure and ke < 1e-6 * pressure * lx * ly \
                    and abs(s11 - s22) < tol * pressure:
                break
        else:
            raise RuntimeError(f"compaction to {pressure} did not converge in {max_steps} steps "
                               f"(sigma11 = {s11:.4g}, sigma22 = {s22:.4g}, kinetic energy {ke:.3g})")
        c("unfix press")
        c("unfix damp")
        return steps

    def bond_contacts(self, reset_orientation: bool = True) -> Tuple[List[Tuple[int, int, float]],
                                                                      Dict[Tuple[int, int], float], float]:
        """Bond every contact: (pairs, the bonds' lengths at creation, the load of creation).

        The load of creation is the largest change of a particle's force when
        the bonds are made, over p d: zero when no bond starts loaded.
        """
        c = self.cmd
        # Orientation identity, no spin, no velocity: a bond's reference state
        # is taken from the particles' orientations, so a rotated particle
        # would start its bonds loaded.
        if reset_orientation:
            c("set group all quat 0 0 1 0")
        c("velocity all set 0 0 0")
        c("set group all omega 0 0 0")
        c("run 0")
        f0 = self.forces()
        pairs = self.contacts()
        cmds = [f"create_bonds single/bond 1 {i} {j} special no" for i, j, _ in pairs]
        if cmds:
            cmds[-1] = cmds[-1].replace("special no", "special yes")
        self.lmp.commands_list(cmds)
        c("compute blen all bond/local dist")
        c("compute bids all property/local batom1 batom2")
        # The bonds take their reference state in the setup of this run.
        c("run 0")
        c("run 1")
        s11, s22, _ = self.stress()
        load = float(np.max(np.abs(self.forces() - f0))) / max((s11 + s22) / 2.0, 1e-30)
        r0 = {}
        for (a, b), d in zip(self.bond_ids(), self.bond_lengths()):
            r0[(a, b)] = d
        return pairs, r0, load

    def forces(self) -> np.ndarray:
        """The forces and torques on the atoms, by atom id: (n, 3)."""
        n = self.lmp.extract_setting("nlocal")
        ids = np.array(self.lmp.numpy.extract_atom("id")[:n])
        f = np.array(self.lmp.numpy.extract_atom("f")[:n, :2])
        t = np.array(self.lmp.numpy.extract_atom("torque")[:n, 2:3])
        return np.hstack([f, t])[np.argsort(ids)]

    def bond_ids(self) -> List[Tuple[int, int]]:
        ids = self.lmp.numpy.extract_compute("bids", 2, 2)
        if ids is None or len(np.shape(ids)) < 2:
            return []
        return [(int(min(a, b)), int(max(a, b))) for a, b in np.asarray(ids)]

    def bond_lengths(self) -> np.ndarray:
        d = self.lmp.numpy.extract_compute("blen", 2, 1)
        return np.zeros(0) if d is None else np.array(d, dtype=np.float64)

    def shear(self, test: Test, pairs: List[Tuple[int, int, float]],
              r0: Dict[Tuple[int, int], float]) -> List[Dict[str, float]]:
        """The shear stage; one row every ``test.every`` of axial strain."""
        s = self.spec
        c = self.cmd
        c(f"pair_coeff * * hooke {s.kn} {s.damp_n} tangential linear_history {s.kt} 0.5 {s.mu} "
          "damping mass_velocity")
        c("reset_timestep 0")
        lx0, ly0 = self.box()
        if test.path == "biaxial":
            c(f"fix load all deform 1 y erate {-test.rate} remap x")
            # A modulus below the packing's (about kn) makes the servo follow
            # the dilatancy; with kn itself the lateral stress lags by about
            # the packing's stiffness times the lateral strain of one period.
            c(f"fix press all press/berendsen x {test.pressure} {test.pressure} {s.servo_period} "
              f"modulus {s.servo_modulus} dilate all")
            c("fix_modify press press stress")
        elif test.path == "proportional":
            c(f"fix load all deform 1 y erate {-test.rate} x erate {-test.lam * test.rate} remap x")
        else:
            raise ValueError(f"path: `{test.path}` is not biaxial or proportional")
        c("run 0")
        angle = {(min(a, b), max(a, b)): ang for a, b, ang in pairs}
        nbins = 180 // BIN_DEG
        bins = np.array([min(int(a // BIN_DEG), nbins - 1) for a in angle.values()], dtype=int)
        keys = list(angle)
        where = {k: i for i, k in enumerate(keys)}
        per_bin = np.bincount(bins, minlength=nbins).astype(float)
        opened = np.zeros(len(keys), dtype=bool)  # last seen longer than at creation
        alive = np.ones(len(keys), dtype=bool)
        closed_broken = opened_broken = 0
        chunk = max(1, int(round(test.every / (test.rate * s.dt))))
        rows = [self._row(test, lx0, ly0, 0.0, alive, bins, per_bin, 0, 0)]
        n_out = int(round(test.strain / test.every))
        total, done = n_out * chunk, 0
        for _ in range(n_out):
            done += chunk
            c(f"run {chunk} start 0 stop {total}")
            now = np.zeros(len(keys), dtype=bool)
            if keys:
                ids = self.bond_ids()
                lens = self.bond_lengths()
                idx = np.array([where[k] for k in ids], dtype=int)
                now[idx] = True
                newly = alive & ~now
                opened_broken += int(np.sum(newly & opened))
                closed_broken += int(np.sum(newly & ~opened))
                alive = now
                ref = np.array([r0[k] for k in ids])
                opened[:] = False
                opened[idx] = lens > ref
            eps11 = (ly0 - self.box()[1]) / ly0
            rows.append(self._row(test, lx0, ly0, eps11, alive, bins, per_bin, opened_broken, closed_broken))
        c("unfix load")
        if test.path == "biaxial":
            c("unfix press")
        return rows

    def _row(self, test: Test, lx0: float, ly0: float, eps11: float, alive: np.ndarray, bins: np.ndarray,
             per_bin: np.ndarray, opened_broken: int, closed_broken: int) -> Dict[str, float]:
        lx, ly = self.box()
        s11, s22, s12 = self.stress()
        p = (s11 + s22) / 2.0
        eps22 = (lx0 - lx) / lx0
        total = max(len(alive), 1)
        row = {
            "eps11": (ly0 - ly) / ly0,
            "eps22": eps22,
            "eps_v": (ly0 - ly) / ly0 + eps22,
            "sigma11": s11,
            "sigma22": s22,
            "sigma12": s12,
            "p": p,
            "q": s11 - s22,
            "broken_fraction": float(np.sum(~alive)) / total if len(alive) else 0.0,
            "broken_opened_fraction": opened_broken / total if len(alive) else 0.0,
            "broken_closed_fraction": closed_broken / total if len(alive) else 0.0,
        }
        broken_bins = np.bincount(bins[~alive], minlength=len(per_bin)) if len(alive) else np.zeros(len(per_bin))
        for k in range(len(per_bin)):
            row[f"broken_{k * BIN_DEG:03d}"] = float(broken_bins[k] / per_bin[k]) if per_bin[k] else 0.0
        ke = self.kinetic()
        row["inertial_number"] = test.rate * 1.0 * math.sqrt(self.spec.density / max(p, 1e-30))
        row["ke_ratio"] = ke / max(test.pressure * lx * ly * max(abs(eps11), test.every), 1e-30)
        row["force_ratio"] = self.force_ratio()
        return row

    def check_restart(self, path: str) -> Dict[str, float]:
        """Write a restart and read it back (:func:`from_restart`): contacts and mean stress, before and after."""
        self.cmd(f"write_restart {path}")
        s11, s22, _ = self.stress()
        before = (len(self.contacts()), (s11 + s22) / 2)
        other = from_restart(self.spec, path)
        s11, s22, _ = other.stress()
        after = (len(other.contacts()), (s11 + s22) / 2)
        other.close()
        return {"contacts_before": before[0], "contacts_after": after[0], "p_before": before[1], "p_after": after[1]}

    def close(self) -> None:
        self.lmp.close()


def _angle(d: np.ndarray) -> float:
    """The orientation of a branch vector (x lateral, y axial), degrees from axis 1 in [0, 180)."""
    a = math.degrees(math.atan2(d[0], d[1])) % 180.0
    return 0.0 if a >= 180.0 else a


def compacted(spec: Specimen, pressure: float, restart: str) -> Tuple[int, float]:
    """Compact a specimen to ``pressure`` and write it to ``restart``: (steps, seconds)."""
    t0 = time.perf_counter()
    dem = Dem(spec)
    dem.create()
    steps = dem.compact(pressure)
    dem.cmd(f"write_restart {restart}")
    dem.close()
    return steps, time.perf_counter() - t0


def from_restart(spec: Specimen, restart: str) -> Dem:
    """A specimen read back from a restart, its styles given again (the pitfall after read_restart)."""
    dem = Dem(spec)
    dem.cmd(f"read_restart {restart}")
    dem._styles(spec.mu_compaction)
    dem.cmd(f"timestep {spec.dt}")
    dem.cmd("fix integrate all nve/bpm/sphere disc")
    dem.cmd("fix plane all enforce2d")
    dem.cmd("compute stress all pressure NULL virial")
    dem.cmd("compute ke all ke")
    dem.cmd("compute rke all erotate/sphere")
    dem.cmd("thermo 100000")
    dem.cmd("run 0")
    return dem


def run_test(spec: Specimen, test: Test, restart: str, compaction_s: float = 0.0) -> Run:
    """One test from a compacted specimen."""
    dem = from_restart(spec, restart)
    t0 = time.perf_counter()
    contacts = dem.contacts()
    if test.bonded:
        pairs, r0, loaded = dem.bond_contacts()
    else:
        pairs, r0, loaded = [], {}, 0.0
    rows = dem.shear(test, pairs, r0)
    seconds = time.perf_counter() - t0
    dem.close()
    checks = {
        "inertial_number_max": max(r["inertial_number"] for r in rows),
        "ke_ratio_max": max(r["ke_ratio"] for r in rows[1:]),
        "force_ratio_max": max(r["force_ratio"] for r in rows[1:]),
        "bond_force_at_creation": loaded,
    }
    return Run(test, rows, len(r0), len(contacts), compaction_s, seconds, checks)


def write(run: Run, spec: Specimen, out: str, command: str) -> None:
    """``out/<name>.csv`` (the rows) and ``out/<name>.json`` (the specimen, the test, the checks, the cost)."""
    os.makedirs(out, exist_ok=True)
    cols = list(run.rows[0])
    with open(os.path.join(out, f"{run.test.name}.csv"), "w") as f:
        f.write(",".join(cols) + "\n")
        for r in run.rows:
            f.write(",".join(f"{r[c]:.9g}" for c in cols) + "\n")
    meta = {"specimen": asdict(spec), "test": asdict(run.test), "bonds": run.bonds, "contacts": run.contacts,
            "seconds_compaction": round(run.seconds_compaction, 1), "seconds_shear": round(run.seconds_shear, 1),
            "checks": run.checks, "command": command, "lammps_units": "lj",
            "columns": {"eps11": "axial strain (engineering, compression positive)",
                        "eps22": "lateral strain", "eps_v": "eps11 + eps22",
                        "sigma11": "axial stress [force/length]", "sigma22": "lateral stress",
                        "q": "sigma11 - sigma22", "broken_fraction": "broken bonds over bonds made",
                        "broken_opened_fraction": "broken while last seen longer than at creation",
                        "broken_closed_fraction": "broken while last seen shorter (shear or bending)",
                        "broken_XXX": f"broken fraction of the bonds at XXX to XXX+{BIN_DEG} deg from axis 1"}}
    with open(os.path.join(out, f"{run.test.name}.json"), "w") as f:
        json.dump(meta, f, indent=1)


def main(argv: Optional[List[str]] = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--disks", type=int, default=1000)
    ap.add_argument("--seed", type=int, default=1)
    ap.add_argument("--pressures", type=float, nargs="+", default=[0.5, 1.0, 2.0])
    ap.add_argument("--strain", type=float, default=0.04)
    ap.add_argument("--rate", type=float, default=1e-4)
    ap.add_argument("--tests", nargs="+", default=["biaxial", "unbonded", "proportional"],
                    help="biaxial (bonded, every pressure), unbonded (every pressure), "
                         "proportional (lambda = -1, bonded, the middle pressure), rate (biaxial at half the rate, the middle pressure)")
    ap.add_argument("--out", default=os.path.join(os.path.dirname(os.path.abspath(__file__)), "reference"))
    a = ap.parse_args(argv)
    spec = Specimen(disks=a.disks, seed=a.seed)
    command = "python examples/dem/bonded_dem.py " + " ".join(argv if argv is not None else sys.argv[1:])
    os.makedirs(a.out, exist_ok=True)
    mid = a.pressures[len(a.pressures) // 2]
    for p in a.pressures:
        plan = []
        if "biaxial" in a.tests:
            plan.append(Test(f"biaxial-p{p:g}", p, strain=a.strain, rate=a.rate))
        if "unbonded" in a.tests:
            plan.append(Test(f"unbonded-p{p:g}", p, bonded=False, strain=a.strain, rate=a.rate))
        if p == mid and "proportional" in a.tests:
            plan.append(Test(f"proportional-p{p:g}", p, path="proportional", lam=-1.0, strain=a.strain, rate=a.rate))
        if p == mid and "rate" in a.tests:
            plan.append(Test(f"rate-half-p{p:g}", p, strain=a.strain / 2, rate=a.rate / 2))
        if not plan:
            continue
        restart = os.path.join(a.out, f".compacted-p{p:g}.restart")
        steps, secs = compacted(spec, p, restart)
        print(f"p = {p:g}: compacted in {steps} steps, {secs:.1f} s", flush=True)
        for t in plan:
            run = run_test(spec, t, restart, secs)
            write(run, spec, a.out, command)
            last = run.rows[-1]
            print(f"  {t.name}: {run.bonds} bonds, {run.contacts} contacts, {run.seconds_shear:.1f} s; "
                  f"peak q {max(r['q'] for r in run.rows):.4g}, final broken {last['broken_fraction']:.3f}; "
                  f"checks {run.checks}", flush=True)
        os.remove(restart)
    return 0


if __name__ == "__main__":
    sys.exit(main())
