"""Fitting the plant (and the least reading of the paper's law that works) to published results.

``uvms calibrate FILE`` (:func:`~uvms_dyn.calibrate.run.run_calibration`): modules by job,

* :mod:`.config` — the calibration file, validated;
* :mod:`.family` — a point of the unit cube → the plant, sensor, Ts and reading of a run;
* :mod:`.evaluation` — one run as an evaluation of the campaign engine (content-keyed);
* :mod:`.runner` — batches through the engine and its resumable store, one progress bar;
* :mod:`.objective` — log-ratio residuals against the paper's tables;
* :mod:`.screening` — the literal law over the family (is the departure needed?);
* :mod:`.search`, :mod:`.fit` — restarted block CMA-ES, then the discrete reading;
* :mod:`.identifiability` — restart spread, profiles, correlations;
* :mod:`.validation` — the fit and held-out tables;
* :mod:`.ship` — the shipped arm, its overlay and the presets, from the stored result;
* :mod:`.report` — ``report.md``.

See ``docs/calibration.md``.
"""

from uvms_dyn.calibrate.run import run_calibration

__all__ = ["run_calibration"]
