"""Results on disk: the store (atomic writes, tables, the summary), the time series, a run's
staging and lock, the typed table rows, provenance, and the regression gate between two results
folders.

The store's, the time series' and the staging's functions are this package's
(``ivdc_bench.results.read_timeseries(DIR, "swd", RUN_ID)``).
"""

from . import staging, store, timeseries
from .staging import *  # noqa: F401,F403
from .store import *  # noqa: F401,F403
from .timeseries import *  # noqa: F401,F403

__all__ = [*store.__all__, *timeseries.__all__, *staging.__all__]
