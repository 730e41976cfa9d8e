"""Results on disk: the store (staging, atomic writes, tables, the summary, time series), the typed
table rows, provenance, and the regression gate between two results folders.

The store's functions are this package's (``ivdc_bench.results.read_timeseries(DIR, "swd", RUN_ID)``).
"""

from .store import *  # noqa: F401,F403  (the store's public names are the package's)
from .store import __all__  # noqa: F401
