"""Analyses: what ``crackkit run`` does with a problem, one module each.

========================  =====================================================
``lefm_growth``           quasi-static LEFM growth with remeshing
``cohesive_growth``       cohesive zones, growth by cohesive insertion
``static``                one (nonlinear) continuum solve
``contact``               frictional contact between bodies
``contact_growth``        cohesive insertion in bodies in contact
========================  =====================================================

:mod:`crackkit.analyses.base` holds the registry (``register_analysis``,
``get_analysis``). An analysis imports only lower layers (see
``docs/architecture.md``).
"""
