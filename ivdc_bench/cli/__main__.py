"""``python -m ivdc_bench.cli``."""

from .commands import main

main()
