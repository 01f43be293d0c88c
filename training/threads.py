"""One BLAS thread beside torch's OpenMP threads, whatever was imported first.

Debian's OpenBLAS (libopenblas0-pthread) keeps its own thread pool beside
torch's OpenMP one, and on a 2-core machine the two fight: single-threaded BLAS
made a forward pass about 2x faster and far steadier here. The environment
variable only counts when it is set before OpenBLAS loads, so when numpy or
torch came first (a test, a user's script) the pool already loaded is resized
through openblas_set_num_threads, as the C++ runtime does with dlsym. An
inherited OPENBLAS_NUM_THREADS is overridden: results and speed must not
depend on the caller's shell."""
import ctypes
import os


def loaded_blas_libraries():
    """Paths of the BLAS libraries mapped into this process."""
    try:
        with open("/proc/self/maps") as maps:
            paths = {line.split()[-1] for line in maps if "blas" in line.rsplit("/", 1)[-1]}
    except OSError:  # not Linux
        return []
    return sorted(p for p in paths if p.startswith("/"))


def single_threaded_blas():
    os.environ["OPENBLAS_NUM_THREADS"] = "1"
    for path in loaded_blas_libraries():
        try:
            set_threads = ctypes.CDLL(path).openblas_set_num_threads
        except (OSError, AttributeError):  # not OpenBLAS
            continue
        set_threads(1)
