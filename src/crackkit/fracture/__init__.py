"""The crack tip: one linear solve and its SIFs (``lefm``, ``sif``), the Williams series and its fit
(``williams``, ``tipfit``), the tip state (``tip``) and its one builder for LEFM, cohesive and contact
tips (``tipstate``), the default crack increment (``increment``) and the kink criteria with their
factory (``criteria``)."""
