"""Measured test data: track logs judged like the bench's own runs (``ivdc-bench evaluate``).

* :mod:`.mapping` -- the mapping schema of a log's columns / MDF channels and units, and the
  channels' signals of the signal table;
* :mod:`.readers` -- CSV, ASAM MDF 3/4 and the bench's own time series into one
  :class:`~.log_run.LoggedRun` in SI;
* :mod:`.classify` -- SIS or SwD, direction and amplitude from the handwheel; the amplitude
  series of A; the sign check;
* :mod:`.judge` -- one run judged by the regulation's evaluators;
* :mod:`.evaluate` -- :func:`~.evaluate.evaluate_logs`: every file, A, the SwD series, the
  verdict, written in the layout of a simulated run.
"""
