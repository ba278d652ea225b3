"""The finite-element core: boundary conditions, and the kernels the physics layers share.

``pattern`` (sparsity pattern, scatter), ``basis`` (displacement bases), ``elasticity`` (the
elasticity assembler, point location), ``loads`` (load vectors, boundary DOFs), ``conditions``
(the ``bc`` types turned into loads and fixed DOFs), ``solve`` (solves with prescribed DOFs),
``fields`` (nodal stress, samplers), ``bc`` (boundary-condition types).
"""
