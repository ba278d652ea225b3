"""The edge: the command line (``cli``, ``cli_run``), the Python entry points (``api``), sweeps and
their job runner (``sweep``, ``parallel``), config files (``config``), parameter tables (``paramdoc``).

Users import from :mod:`crackkit.api` (the public namespace), not from here."""
