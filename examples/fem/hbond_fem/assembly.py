"""Strains, internal forces and the stiffness from the Gauss points' stresses and tangents."""

from __future__ import annotations

from typing import Optional

import numpy as np
import scipy.sparse as sp

from .mesh import Specimen

#: Work conjugacy of the tensor components [11, 22, 12]: σ:ε = σ11 ε11 + σ22 ε22 + 2 σ12 ε12.
WORK = np.array([1.0, 1.0, 2.0])


class Assembly:
    """The element loops of ``specimen``, with its sparsity pattern built once."""

    #: The column ordering of SuperLU for the stiffness (``None``: its default, COLAMD).
    ordering: Optional[str] = None
    #: The linear solver of Newton's systems when not SuperLU's direct solve
    #: (:class:`hbond_fem.solver.KrylovSolver`, ``--linear-solver krylov``).
    linear_solver: Optional[object] = None

    def __init__(self, specimen: Specimen) -> None:
        self.specimen = specimen
        dofs = specimen.dofs
        rows = np.repeat(dofs[:, None, :], 8, axis=1)
        cols = np.repeat(dofs[None, :, :], 8, axis=0)
        self._rows, self._cols = rows.ravel(), cols.ravel()

    @property
    def ndofs(self) -> int:
        """The number of unknowns (the displacement dofs here; more with a regularization)."""
        return self.specimen.ndofs

    @property
    def free(self) -> np.ndarray:
        """The unknowns that are solved for (the prescribed displacements left out)."""
        return self.specimen.free

    @property
    def fixed(self) -> np.ndarray:
        """The prescribed displacement dofs."""
        return self.specimen.fixed

    @property
    def fext(self) -> np.ndarray:
        """The external force on every unknown."""
        return self.specimen.fext

    def platen(self, dd: float) -> np.ndarray:
        """The increment of the unknowns that moves the top platen down by ``dd``, every other one at 0."""
        return self.specimen.platen(dd)

    def strain_of(self, u: np.ndarray) -> np.ndarray:
        """The material's strain (compression positive) of ``u`` at every Gauss point, ``(n, 3)``."""
        s = self.specimen
        ue = u[s.dofs]  # (8, element)
        eps = np.einsum("kieq,ie->eqk", s.B, ue)
        return -eps.reshape(s.n, 3)

    def internal_force(self, stress: np.ndarray, u: Optional[np.ndarray] = None) -> np.ndarray:
        """``f_int = ∫ Bᵀ W σ dV`` with the mechanics sign (tension positive).
        ``u``, the total unknowns, is used by a regularization only
        (:class:`hbond_fem.gradient.SecondGradient`)."""
        s = self.specimen
        st = -stress.reshape(s.ne, s.nq, 3) * WORK
        fe = np.einsum("kieq,eqk,eq->ie", s.B, st, s.dx)
        f = np.zeros(s.ndofs)
        np.add.at(f, s.dofs, fe)
        return f

    def stiffness(self, tangent: np.ndarray) -> sp.csr_matrix:
        """``K = ∫ Bᵀ W D B dV``: the consistent tangent of the residual."""
        s = self.specimen
        ke = self._element_stiffness(tangent)
        return sp.csr_matrix((ke.ravel(), (self._rows, self._cols)), shape=(s.ndofs, s.ndofs))

    def _element_stiffness(self, tangent: np.ndarray) -> np.ndarray:
        """The element matrices ``∫_e Bᵀ W D B dV``, ``(8, 8, element)``."""
        s = self.specimen
        d = tangent.reshape(s.ne, s.nq, 3, 3) * WORK[None, None, :, None]
        db = np.einsum("eqkl,ljeq->kjeq", d, s.B)
        return np.einsum("kieq,kjeq,eq->ije", s.B, db, s.dx)

    def reference(self, f_int: np.ndarray) -> float:
        """The force that the residual is measured against: the external force or the reactions."""
        return max(np.linalg.norm(self.fext), np.linalg.norm(f_int[self.fixed]), 1e-30)

    def relative_residual(self, f_int: np.ndarray) -> float:
        """``|f_int − f_ext|`` on the free dofs over :meth:`reference`."""
        r = f_int - self.fext
        return float(np.linalg.norm(r[self.free]) / self.reference(f_int))
