"""DAMES benchmarks (issue 10): ``python3 -m bench --help``.  Not unit tests."""
import os

# On a shared machine OpenBLAS's default thread pool (sized for the host, not for our 2
# cores) makes a 128 x 128 Cholesky ~3000x slower under load: one thread, set before
# numpy is imported (docs/performance.md).
for _var in ("OPENBLAS_NUM_THREADS", "OMP_NUM_THREADS", "MKL_NUM_THREADS"):
    os.environ.setdefault(_var, "1")
