"""Put the repository root on sys.path so that ``import static_tool`` works without installing, and
run the maths as ./dp and the runner do: one BLAS thread. (Threaded BLAS sums in another order, so
bit-for-bit comparisons with the node graph, whose processes use one thread, need the same here;
it must be set before numpy is first imported.)"""

import os
import sys
from pathlib import Path

os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")
os.environ.setdefault("OMP_NUM_THREADS", "1")
sys.path.insert(0, str(Path(__file__).resolve().parent.parent))
