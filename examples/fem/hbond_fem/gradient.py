"""A second-gradient regularization with an internal length ℓ (docs/fem.md,
"Regularization"): the local second-gradient medium of Chambon and
co-workers (used in FEM×DEM by van den Eijnden et al. 2016), with its
microkinematic gradient recovered from the displacement instead of tied to
it by a Lagrange multiplier.

The H-bond material points keep their first-gradient law and their contract
(``hbond.MaterialPoints`` integrates the strain of the displacement, returns
the stress and the consistent tangent). Added to their work is the energy of
an isotropic linear-elastic second-gradient law::

    Π(u) = Π_H-bond(u) + ½ ∫ D ∇v ⋮ ∇v dV,    D = G ℓ²,

where ``v`` is the displacement gradient ``∂u_a/∂x_b`` (four components)
recovered as a continuous bilinear field: at each node, the average of the
element means of ``∇u`` over the elements around it, weighted by the
integral of the node's shape function (``v = P u``, ``P`` a constant sparse
matrix), and ``G`` is the shear modulus of the consolidated material. The
added force is ``K₂ u`` with the constant, symmetric, positive
semi-definite ``K₂ = Pᵀ (D ∫ ∇N·∇N) P``: the global tangent is the material
points' consistent tangent plus ``K₂``, and Newton keeps its quadratic
convergence. The unknowns stay the displacements. A homogeneous strain has
``v`` constant and costs nothing: the response of a uniform specimen is
unchanged. ``v`` has no boundary conditions (the natural ones: no double
traction).

The mixed form with a Lagrange multiplier (``v`` a field of its own, ``λ``
constant per element) was tried first: its saddle-point systems made
SciPy's SuperLU fill in (docs/fem.md, "Regularization", says how much).
"""

from __future__ import annotations

import math
from typing import Optional

import numpy as np
import scipy.sparse as sp
import skfem
from skfem.helpers import dot, grad

from .assembly import Assembly
from .mesh import Specimen


def check_internal_length(value: float, width: float, height: float, name: str = "internal_length") -> float:
    """``value`` as an internal length [m] of a ``width × height`` specimen,
    or a ``ValueError`` naming ``name``, the value and the reason: it must be
    finite, 0 or more (0: no regularization), and not larger than the
    smaller side of the specimen (a band at least as wide as the specimen is
    no band)."""
    try:
        v = float(value)
    except (TypeError, ValueError):
        raise ValueError(f"{name} {value!r}: must be a length in metres (a number)") from None
    if not math.isfinite(v):
        raise ValueError(f"{name} {value!r}: must be finite (a length in metres; 0 for no regularization)")
    if v < 0.0:
        raise ValueError(f"{name} {v!r}: must be 0 or more (a length in metres; 0 for no regularization)")
    side = min(width, height)
    if v > side:
        raise ValueError(f"{name} {v!r}: larger than the specimen ({width:g} m × {height:g} m): at most its width, {side:g} m")
    return v


class SecondGradient(Assembly):
    """The assembly of :class:`hbond_fem.assembly.Assembly` with the
    second-gradient term of this module: internal length ``length`` [m],
    reference shear modulus ``modulus`` [Pa] (``D = modulus × length²``)."""

    #: ``K₂`` couples nodes three elements apart: a symmetric minimum-degree
    #: ordering fills in less than COLAMD (24 ms against 55 ms a solve on the
    #: 20×40 mesh, docs/fem.md).
    ordering = "MMD_AT_PLUS_A"

    def __init__(self, specimen: Specimen, length: float, modulus: float) -> None:
        super().__init__(specimen)
        if not (length > 0.0 and math.isfinite(length)):
            raise ValueError(f"internal_length {length!r}: SecondGradient needs a positive, finite length")
        if not (modulus > 0.0 and math.isfinite(modulus)):
            raise ValueError(f"modulus {modulus!r}: must be positive and finite (the material's shear modulus)")
        s = specimen
        self.length, self.modulus = float(length), float(modulus)
        #: ``D = G ℓ²`` [N per metre of thickness × m, i.e. Pa·m²].
        self.second_gradient_modulus = self.modulus * self.length**2
        ne, nu = s.ne, s.ndofs
        scalar = skfem.Basis(s.mesh, skfem.ElementQuad1(), intorder=3)
        nn = scalar.N
        # The element means of the displacement gradient, row c·ne + e for
        # the component c = 2a + b (∂u_a/∂x_b).
        g = np.stack([s.basis.basis[i][0].grad for i in range(8)])  # (dof, a, b, element, point)
        area = s.dx.sum(axis=1)
        gi = np.einsum("iabeq,eq->abie", g, s.dx) / area
        rows, cols, vals = [], [], []
        for a in range(2):
            for b in range(2):
                c = 2 * a + b
                rows.append(np.broadcast_to(c * ne + np.arange(ne), (8, ne)).ravel())
                cols.append(s.dofs.ravel())
                vals.append(gi[a, b].ravel())
        mean_gradient = sp.csr_matrix((np.concatenate(vals), (np.concatenate(rows), np.concatenate(cols))), shape=(4 * ne, nu))
        # To the nodes: the average over the elements around a node, weighted
        # by the integral of its shape function over each.
        phi = np.stack([np.asarray(scalar.basis[i][0]) for i in range(4)])  # (node of the element, element, point)
        weight = sp.csr_matrix(
            (
                np.einsum("ieq,eq->ie", phi, scalar.dx).ravel(),
                (scalar.element_dofs.ravel(), np.broadcast_to(np.arange(ne), (4, ne)).ravel()),
            ),
            shape=(nn, ne),
        )
        weight = sp.diags(1.0 / np.asarray(weight.sum(axis=1)).ravel()) @ weight
        eye4 = sp.identity(4, format="csr")
        #: ``v = recovery @ u``: the recovered gradient, component by component, one value per node.
        self.recovery = (sp.kron(eye4, weight, format="csr") @ mean_gradient).tocsr()
        laplace = skfem.BilinearForm(lambda p, q, w: dot(grad(p), grad(q))).assemble(scalar)
        kv = self.second_gradient_modulus * sp.kron(eye4, laplace, format="csr")
        #: ``K₂ = Pᵀ (D ∫ ∇N·∇N) P``, the constant stiffness of the second-gradient term.
        self.linear = (self.recovery.T @ kv @ self.recovery).tocsr()
        self.nodes = nn

    def internal_force(self, stress: np.ndarray, u: Optional[np.ndarray] = None) -> np.ndarray:
        """The material points' internal force plus the second-gradient
        force ``K₂ u`` of the total displacement ``u`` (left out when not given)."""
        f = super().internal_force(stress)
        if u is not None:
            f = f + self.linear @ u
        return f

    def stiffness(self, tangent: np.ndarray) -> sp.csr_matrix:
        """The material points' stiffness (their consistent tangent) plus the constant ``K₂``."""
        return super().stiffness(tangent) + self.linear

    def second_gradient_energy(self, u: np.ndarray) -> float:
        """``½ ∫ D ∇v ⋮ ∇v dV`` of the total displacement ``u`` [J per metre of thickness]."""
        return 0.5 * float(u @ (self.linear @ u))

    def recovered_gradient(self, u: np.ndarray) -> np.ndarray:
        """The recovered gradient ``v`` of ``u`` at the nodes, ``(4, nodes)``: rows ``∂u_a/∂x_b`` for ``c = 2a + b``."""
        return (self.recovery @ u).reshape(4, self.nodes)
