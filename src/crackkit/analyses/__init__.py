"""Analyses: what ``crackkit run`` does with a problem, one module each.

========================  =====================================================
``lefm_growth``           quasi-static LEFM growth with remeshing
``cohesive_growth``       cohesive zones, growth by cohesive insertion
``static``                one (nonlinear) continuum solve
``contact``               frictional contact between bodies
``contact_growth``        cohesive insertion in bodies in contact
========================  =====================================================

:mod:`crackkit.analyses.base` holds the protocol (``Analysis``, ``RunResult``,
``Stop``, ``recording``, ``get_analysis``); each module's analysis class is
registered through the hook ``crackkit_register_analyses`` by
:mod:`crackkit.plugin.builtin`. An analysis imports only lower layers (see
``docs/architecture.md``).
"""
