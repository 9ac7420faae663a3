"""Strains, internal forces and the stiffness from the Gauss points' stresses and tangents."""

from __future__ import annotations

import numpy as np
import scipy.sparse as sp

from .mesh import Specimen

#: Work conjugacy of the tensor components [11, 22, 12]: σ:ε = σ11 ε11 + σ22 ε22 + 2 σ12 ε12.
WORK = np.array([1.0, 1.0, 2.0])


class Assembly:
    """The element loops of ``specimen``, with its sparsity pattern built once."""

    def __init__(self, specimen: Specimen) -> None:
        self.specimen = specimen
        dofs = specimen.dofs
        rows = np.repeat(dofs[:, None, :], 8, axis=1)
        cols = np.repeat(dofs[None, :, :], 8, axis=0)
        self._rows, self._cols = rows.ravel(), cols.ravel()

    def strain_of(self, u: np.ndarray) -> np.ndarray:
        """The material's strain (compression positive) of ``u`` at every Gauss point, ``(n, 3)``."""
        s = self.specimen
        ue = u[s.dofs]  # (8, element)
        eps = np.einsum("kieq,ie->eqk", s.B, ue)
        return -eps.reshape(s.n, 3)

    def internal_force(self, stress: np.ndarray) -> np.ndarray:
        """``f_int = ∫ Bᵀ W σ dV`` with the mechanics sign (tension positive)."""
        s = self.specimen
        st = -stress.reshape(s.ne, s.nq, 3) * WORK
        fe = np.einsum("kieq,eqk,eq->ie", s.B, st, s.dx)
        f = np.zeros(s.ndofs)
        np.add.at(f, s.dofs, fe)
        return f

    def stiffness(self, tangent: np.ndarray) -> sp.csr_matrix:
        """``K = ∫ Bᵀ W D B dV``: the consistent tangent of the residual."""
        s = self.specimen
        d = tangent.reshape(s.ne, s.nq, 3, 3) * WORK[None, None, :, None]
        db = np.einsum("eqkl,ljeq->kjeq", d, s.B)
        ke = np.einsum("kieq,kjeq,eq->ije", s.B, db, s.dx)
        return sp.csr_matrix((ke.ravel(), (self._rows, self._cols)), shape=(s.ndofs, s.ndofs))

    def reference(self, f_int: np.ndarray) -> float:
        """The force that the residual is measured against: the external force or the reactions."""
        s = self.specimen
        return max(np.linalg.norm(s.fext), np.linalg.norm(f_int[s.fixed]), 1e-30)

    def relative_residual(self, f_int: np.ndarray) -> float:
        """``|f_int − f_ext|`` on the free dofs over :meth:`reference`."""
        s = self.specimen
        r = f_int - s.fext
        return float(np.linalg.norm(r[s.free]) / self.reference(f_int))
