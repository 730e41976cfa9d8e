"""What the compiled kernels stand on: the numba switch (``jit``: compiled, or plain Python with
``IVDC_NO_JIT=1``) and its on-disk cache, the parameter records the kernels read by field name,
and the elementary functions computed in line."""
