"""The specimen: its mesh, Gauss points, B-matrices, boundary conditions and loads."""

from __future__ import annotations

import numpy as np
import skfem


class Specimen:
    """A ``width × height`` plane-strain specimen meshed with ``nx × ny``
    bilinear quads and 2×2 Gauss points.

    The platens are rigid and smooth: the bottom is fixed vertically (its
    left node also horizontally), the top is displaced downward. The
    confining ``pressure`` is a traction on the lateral faces, lumped on the
    nodes of the linear edges (``fext``). The material's convention is kept
    for the strains: components ``[11, 22, 12]`` with axis 1 vertical and
    axis 2 horizontal.

    ``skew`` and ``jitter`` distort the interior of the mesh so that its
    lines follow no band (docs/fem.md, "Regularization"): the node at
    ``(x, y)`` moves horizontally by ``skew · (y − height/2) · sin(π x/width)``
    (the vertical lines lean by up to ``atan(skew)`` in the middle) and then
    every interior node by a pseudo-random amount (seed 0) of at most
    ``jitter`` element sizes in each direction. The boundary stays straight.
    At 0 and 0 the mesh is the structured one.
    """

    def __init__(
        self,
        nx: int = 10,
        ny: int = 20,
        width: float = 1.0,
        height: float = 2.0,
        pressure: float = 1.0e5,
        skew: float = 0.0,
        jitter: float = 0.0,
    ) -> None:
        self.nx, self.ny, self.width, self.height = nx, ny, width, height
        self.pressure = pressure
        self.skew, self.jitter = skew, jitter
        mesh = skfem.MeshQuad.init_tensor(np.linspace(0.0, width, nx + 1), np.linspace(0.0, height, ny + 1))
        if skew != 0.0 or jitter != 0.0:
            mesh = distorted(mesh, width, height, nx, ny, skew, jitter)
        # intorder 3: 2×2 Gauss points on a quad.
        basis = skfem.Basis(mesh, skfem.ElementVector(skfem.ElementQuad1()), intorder=3)
        self.mesh, self.basis = mesh, basis
        ne, nq = basis.nelems, basis.X.shape[1]
        assert nq == 4, nq
        self.ne, self.nq, self.n = ne, nq, ne * nq
        # B maps the element's 8 displacement dofs to the material's strain
        # [e11, e22, e12] = [e_yy, e_xx, e_xy], tension positive (the sign is
        # flipped for the material in hbond_fem.assembly).
        b = np.zeros((3, 8, ne, nq))
        for i in range(8):
            g = basis.basis[i][0].grad  # (component, derivative, element, point)
            b[0, i] = g[1, 1]
            b[1, i] = g[0, 0]
            b[2, i] = 0.5 * (g[0, 1] + g[1, 0])
        self.B = b
        self.dx = basis.dx  # quadrature weight × det J, (element, point)
        self.dofs = basis.element_dofs  # (8, element)
        self.ndofs = basis.N
        self.xq = basis.mapping.F(basis.X)  # Gauss point coordinates (2, element, point)
        p = mesh.p
        tiny = 1e-9 * max(width, height)
        bottom = np.where(np.abs(p[1]) < tiny)[0]
        top = np.where(np.abs(p[1] - height) < tiny)[0]
        left = np.where(np.abs(p[0]) < tiny)[0]
        right = np.where(np.abs(p[0] - width) < tiny)[0]
        corner = bottom[np.argmin(p[0, bottom])]
        nd = basis.nodal_dofs  # (2, node)
        self.top_y = nd[1, top]
        fixed = np.concatenate([nd[1, bottom], nd[1, top], [nd[0, corner]]])
        self.fixed = np.unique(fixed)
        self.free = np.setdiff1d(np.arange(self.ndofs), self.fixed)
        # The confining traction on the lateral faces, lumped on the nodes of
        # the linear edges: +p on the left face (inward), -p on the right.
        fext = np.zeros(self.ndofs)
        for nodes, sign in ((left, 1.0), (right, -1.0)):
            ys = p[1, nodes]
            order = np.argsort(ys)
            nodes, ys = nodes[order], ys[order]
            for a, b_, ya, yb in zip(nodes[:-1], nodes[1:], ys[:-1], ys[1:]):
                half = 0.5 * (yb - ya) * pressure * sign
                fext[nd[0, a]] += half
                fext[nd[0, b_]] += half
        self.fext = fext

    def element_size(self) -> float:
        """The size of an element across the width, ``width / nx`` (of the structured mesh)."""
        return self.width / self.nx

    def element_at(self, x: float, y: float) -> int:
        """The element containing ``(x, y)``."""
        c = self.mesh.p[:, self.mesh.t].mean(axis=1)
        return int(np.argmin((c[0] - x) ** 2 + (c[1] - y) ** 2))

    def platen(self, dd: float) -> np.ndarray:
        """The displacement increment of the top platen moving down by ``dd``, every other dof at 0."""
        base = np.zeros(self.ndofs)
        base[self.top_y] = -dd
        return base

    def volume_average(self, v: np.ndarray) -> float:
        """The volume average of a value per Gauss point."""
        w = self.dx.ravel()
        return float(np.sum(v * w) / np.sum(w))

    def element_values(self, v: np.ndarray) -> np.ndarray:
        """A value per Gauss point averaged per element."""
        return v.reshape(self.ne, self.nq).mean(axis=1)


def distorted(mesh: "skfem.MeshQuad", width: float, height: float, nx: int, ny: int, skew: float, jitter: float) -> "skfem.MeshQuad":
    """The structured ``mesh`` with its interior distorted as
    :class:`Specimen` says; a ``ValueError`` when an element would fold
    (``skew`` of at most about 0.3 and ``jitter`` below 0.25 keep them convex)."""
    if not (np.isfinite(skew) and np.isfinite(jitter) and 0.0 <= jitter < 0.5):
        raise ValueError(f"mesh skew {skew!r}, jitter {jitter!r}: the skew must be finite, the jitter in [0, 0.5)")
    p = mesh.p.copy()
    x, y = p[0], p[1]
    tiny = 1e-9 * max(width, height)
    interior_x = (x > tiny) & (x < width - tiny)
    interior_y = (y > tiny) & (y < height - tiny)
    p[0] = x + skew * (y - 0.5 * height) * np.sin(np.pi * x / width) * interior_x
    rng = np.random.default_rng(0)
    d = rng.uniform(-jitter, jitter, size=p.shape)
    p[0] += d[0] * (width / nx) * (interior_x & interior_y)
    p[1] += d[1] * (height / ny) * (interior_x & interior_y)
    out = skfem.MeshQuad(p, mesh.t)
    # Every corner of every quad must turn the way it does in the structured
    # mesh (convex, not folded).
    if not (np.sign(corner_turns(p, mesh.t)) == np.sign(corner_turns(mesh.p, mesh.t))).all():
        raise ValueError(f"mesh skew {skew!r}, jitter {jitter!r}: an element folds; use a smaller distortion")
    return out


def corner_turns(p: np.ndarray, t: np.ndarray) -> np.ndarray:
    """The cross product of the two edges at every corner of every quad ``t`` of the nodes ``p``, ``(corner, element)``."""
    c = p[:, t]  # (xy, corner, element)
    e1 = np.roll(c, -1, axis=1) - c
    e0 = c - np.roll(c, 1, axis=1)
    return e0[0] * e1[1] - e0[1] * e1[0]
