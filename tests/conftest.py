"""Run the maths as ./dp and the runner do: one BLAS thread. (Threaded BLAS sums in another order,
so bit-for-bit comparisons with the node graph, whose processes use one thread, need the same
here; it must be set before numpy is first imported.) The packages are imported as installed in
the venv (``./dp setup``): nothing here edits sys.path."""

import os

os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")
os.environ.setdefault("OMP_NUM_THREADS", "1")
