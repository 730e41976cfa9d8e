"""The closed loop: the one simulation loop, its signals, its response, and where it runs.

* :mod:`.signals` -- the one table of recorded signals (name, unit, description);
* :mod:`.loop` -- the compiled step loop that wires plant, actuators, driver and ECU;
* :mod:`.simulate` -- :func:`simulate`: a batch of runs in, a :class:`Response` out;
* :mod:`.response` -- :class:`Response` and the run outcomes;
* :mod:`.executor` -- in this process, on the local cores, or on a Dask cluster.
"""
