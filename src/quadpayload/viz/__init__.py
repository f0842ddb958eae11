"""Figures of one run (run_figures, formation, model_figures, in the time columns of timeaxes),
of several (compare), of sweeps (sweep_plots) and of the field study (field_plots), their style,
presentation data and captions, and export of a result to MATLAB and CSV. Imports ``config``,
``core`` and ``sim``."""
