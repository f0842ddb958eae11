"""Running a scenario: the parts assembled into arrays, the RK4 engine, the RK45 reference path,
one run and a batch, the result with its run folder, the metrics and the measures' names.
Imports ``config`` and ``core``."""
