"""CMHANet training package: model, losses, data, training loop and export."""
import os

# Debian's OpenBLAS (libopenblas0-pthread) keeps its own thread pool beside
# torch's OpenMP one, and on a 2-core machine the two fight: single-threaded
# BLAS made a forward pass about 2x faster and far steadier here. Torch still
# uses its threads across operators. Must be set before torch is imported.
os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")
