"""Run files: the run writer and its plots (``writer``), comparisons (``compare``), ``--out`` checks and
summaries on every stop (``runfiles``), JSON of numpy values (``jsonio``)."""
