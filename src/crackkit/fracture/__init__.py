"""The crack tip: one linear solve and its SIFs (``lefm``, ``sif``), the Williams series and its fit
(``williams``, ``tipfit``), the tip state (``tip``) and the kink criteria (``criteria``)."""
