"""The finite-element core: boundary conditions, and the kernels the physics layers share."""
