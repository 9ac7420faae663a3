"""hbond.MaterialPoints take every option of hbond.Model (one cell kernel):
drawn strengths, partial bonding, the elliptic envelope and replicas
(docs/theory.md §13). Along the same path a material point equals a Model
bit for bit, and its consistent tangent equals centred finite differences
of integrate."""

import numpy as np

import hbond

MATERIAL = {
    "bond": {
        "strength": {
            "compression": {"distribution": "weibull", "scale": 5.0e5, "modulus": 5.0},
            "traction": {"distribution": "lognormal", "mean": 5.0e5, "cov": 0.3},
            "shear": {"distribution": "weibull", "scale": 6.0e5, "modulus": 5.0},
        },
        "fraction": 0.8,
        "seed": 7,
        "envelope": "elliptic",
    }
}
FABRIC = {"directions": 24, "cells_per_direction": 2}


def test_scatter_envelope_and_replicas_equal_model():
    m = hbond.Model(material=MATERIAL, fabric=FABRIC)
    m.run_stage({"type": "isotropic", "pressure": 1e5, "steps": 10})
    mp = hbond.MaterialPoints(2, material=MATERIAL, fabric=FABRIC, pressure=1e5, steps=10)
    assert np.array_equal(mp.stress[0], m.stress)
    for k in range(120):
        de = np.array([2e-4, -6e-5, 1e-5 if k > 30 else 0.0])
        s = m.strain_increment(de)
        stress, _ = mp.integrate(np.tile(de, (2, 1)), tangent=(k % 4 == 0))
        assert np.array_equal(stress[0], s), k
        assert np.array_equal(stress[1], s), k
        mp.update()
    assert mp.failure_ratio[0] > 0


def test_tangent_with_scatter_matches_finite_differences():
    mp = hbond.MaterialPoints(1, material=MATERIAL, fabric=FABRIC, pressure=1e5, steps=10)
    de = np.array([[1e-4, -3e-5, 1e-5]])
    for _ in range(20):
        mp.integrate(de, tangent=False)
        mp.update()
    _, d = mp.integrate(de, tangent=True)
    h = 1e-8
    fd = np.zeros((3, 3))
    for j in range(3):
        a, b = de.copy(), de.copy()
        a[0, j] += h
        b[0, j] -= h
        sp = mp.integrate(a, tangent=False)[0][0].copy()
        sm = mp.integrate(b, tangent=False)[0][0].copy()
        fd[:, j] = (sp - sm) / (2 * h)
    err = np.abs(d[0] - fd).max() / np.abs(d[0]).max()
    assert err < 1e-5, err
