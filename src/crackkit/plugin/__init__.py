"""The plug-in system: the one hook specification module (``hookspecs``), the pluggy manager and the
entry-point group ``crackkit`` (``manager``), the built-in plug-in (``builtin``). The registries
themselves are :mod:`crackkit.registry`, below every layer that looks a name up."""
