"""DVC stages: simulate -> aggregate -> plot -> report (and record). Each is a thin ``main()``.

Importing this package (every stage does, before NumPy loads) sets ``OPENBLAS_NUM_THREADS=1``
unless it is already set: NumPy's OpenBLAS otherwise starts one thread per core for each matrix
product, and the bootstrap's (``weights @ values``, :mod:`latent.analysis.stats`) are small and
many, so its threads mostly spin waiting for work. Measured on 2 shared cores (issue 21, load
average 7-9): stochastic-dyna-maze's aggregate step took 24.3 and 5.0 s of CPU with OpenBLAS's
threads against 3.7 s with one, the same bytes out (``benchmarks/chain_cpu.py`` compares whole
chains). The runs' own threads (:mod:`latent.run.simulate`) are not BLAS's and are unchanged.
"""

import os

os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")
