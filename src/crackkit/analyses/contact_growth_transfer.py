"""Transfer of the state of a contact model to the model rebuilt after an insertion (contact growth).

:func:`transfer_state` carries the displacements (interpolated onto a new
mesh), the cohesive history and the friction history with the augmented-Lagrangian
multipliers (moved by nearest point, or reset when the master was remeshed; the
dissipation and the contact layer's work kept)
from the old model to the new one. Used by
:func:`crackkit.analyses.contact_growth.grow_contact`.
"""
from __future__ import annotations

from typing import Any

import numpy as np

from ..errors import ParameterError
from ..contact.solver import ContactModel
from ..cohesive.transfer import interpolate_displacement, interpolate_scalar
from .contact_growth_tip import _vector_basis

__all__ = ["transfer_state"]


def _same_mesh(a: Any, b: Any) -> bool:
    return a.p.shape == b.p.shape and a.t.shape == b.t.shape and np.array_equal(a.t, b.t) and np.allclose(a.p, b.p)


def _same_surface(a: Any, b: Any) -> bool:
    return a.owner == b.owner and a.X.shape == b.X.shape and np.allclose(a.X, b.X)


def transfer_state(old: ContactModel, new: ContactModel, x_old: np.ndarray) -> tuple[np.ndarray, dict]:
    """Carry displacement, cohesive and friction history from ``old`` to ``new`` (bodies matched by name).

    Returns the new dof vector (the pressure of a mixed body interpolated like the displacement,
    :func:`~crackkit.cohesive.transfer.interpolate_scalar`) and what was done per pair (``"moved"`` or ``"reset"`` anchors).
    """
    x_new = np.zeros(new.mb.ndofs)
    for j, nb in enumerate(new.mb.bodies):
        i = old.mb.index(nb.name)
        ob = old.mb.bodies[i]
        xo = x_old[old.mb.offsets[i]:old.mb.offsets[i + 1]]
        lo = new.mb.offsets[j]
        if _same_mesh(ob.skmesh, nb.skmesh) and ob.element == nb.element and ob.model.ndofs == nb.model.ndofs:
            x_new[lo:lo + nb.model.ndofs] = xo
        else:
            x_new[lo:lo + nb.model.n_u] = interpolate_displacement(_vector_basis(ob), xo[:ob.model.n_u],
                                                                   _vector_basis(nb))
            if nb.model.n_p and ob.model.n_p:  # the pressure of a mixed body too (zero would unbalance it)
                x_new[lo + nb.model.n_u:lo + nb.model.ndofs] = interpolate_scalar(
                    ob.model.basis_p, xo[ob.model.n_u:ob.model.ndofs], nb.model.basis_p)
        for k, ci in enumerate(nb.interfaces):
            if k < len(ob.interfaces):
                path = None if ci.path is None else ci.path.T
                ci.restore(ci.interface.transfer_state_from(ob.interfaces[k].interface, path=path))
    done = {}
    for op, np_ in zip(old.pairs, new.pairs):
        if op.name != np_.name:
            raise ParameterError("pairs", np_.name, f"the same pairs in the same order after remeshing "
                                 f"(was {op.name!r})")
        new_slave = np_.slave
        np_.slave, np_.history = op.slave, op.history
        # the augmented-Lagrangian multipliers ride on the history's key grid: moved with it (a fresh
        # pair has none, and the first Uzawa update after the remesh then jumps from the bare penalty)
        np_.restore_layer(op.layer_state())
        if _same_surface(op.master, np_.master):
            # anchors on the unchanged master, moved to the nearest old point (current positions, same side)
            np_.rebuild(new_slave, None, positions=(x_old, x_new))
            done[np_.name] = "moved"
        else:
            np_.slave = new_slave
            np_.reset()
            done[np_.name] = "reset"
        np_.dissipation = op.dissipation
    return x_new, done
