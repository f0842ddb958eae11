"""Figures of one run (run_figures, formation, model_figures, timeaxes), of several (compare),
of sweeps (sweep_plots) and of the field study (field_plots), their style and captions, and
export of a result to MATLAB and CSV. Imports ``config``, ``core`` and ``sim``."""
