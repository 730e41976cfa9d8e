"""Where the bench keeps what it can rebuild: compiled kernels and compiled report templates.

``$IVDC_CACHE_DIR``, else ``$XDG_CACHE_HOME/ivdc-bench`` (``~/.cache/ivdc-bench``). Everything
under it is keyed on the sources it was built from, so deleting it only costs a rebuild.
"""

from __future__ import annotations

import os
from pathlib import Path


def cache_root() -> Path:
    """The bench's cache directory (not created here)."""
    base = os.environ.get("IVDC_CACHE_DIR") or os.path.join(
        os.environ.get("XDG_CACHE_HOME") or os.path.join(os.path.expanduser("~"), ".cache"), "ivdc-bench")
    return Path(base)
