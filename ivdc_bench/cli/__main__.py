"""``python -m ivdc_bench.cli``."""

from .entry import main

main()
