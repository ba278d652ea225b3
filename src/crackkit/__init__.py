"""crackkit: 2D finite-element crack growth along paths not known in advance.

Plug-ins use :data:`hookimpl` to mark their registration hooks, e.g.::

    import crackkit

    @crackkit.hookimpl
    def crackkit_register_criteria(registry):
        registry.add(MyCriterion)
"""
from __future__ import annotations

from ._version import __version__
from .plugin.hookspecs import hookimpl
from .plugin.manager import components

__all__ = ["hookimpl", "components", "__version__"]
