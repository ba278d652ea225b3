"""The built-in plug-in: registers crackkit's own components through the public hooks."""
from __future__ import annotations

from .hookspecs import hookimpl


@hookimpl
def crackkit_register_criteria(registry) -> None:
    from ..fracture.criteria import merr, msed, mts

    registry.add(mts.MaximumTangentialStress)
    registry.add(msed.MinimumStrainEnergyDensity)
    registry.add(merr.MaximumEnergyReleaseRate)


@hookimpl
def crackkit_register_cohesive_laws(registry) -> None:
    try:
        from ..cohesive import laws
    except ImportError:  # cohesive engine not built yet
        return
    for cls in laws.BUILTIN_LAWS:
        registry.add(cls)


@hookimpl
def crackkit_register_materials(registry) -> None:
    from ..materials import BUILTIN_MATERIALS

    for cls in BUILTIN_MATERIALS:
        registry.add(cls)


@hookimpl
def crackkit_register_problems(registry) -> None:
    from ..problems import BUILTIN_PROBLEMS

    for cls in BUILTIN_PROBLEMS:
        registry.add(cls)


@hookimpl
def crackkit_register_analyses(registry) -> None:
    from ..analyses import cohesive_growth, contact, contact_growth, lefm_growth, static

    for cls in (lefm_growth.LefmGrowthAnalysis, cohesive_growth.CohesiveAnalysis, static.StaticAnalysis,
                contact.ContactAnalysis, contact_growth.ContactGrowthAnalysis):
        registry.add(cls)
