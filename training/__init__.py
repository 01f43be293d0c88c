"""CMHANet training package: model, losses, data, training loop and export."""

from .threads import single_threaded_blas

single_threaded_blas()

# glibc hands every block over 128 kB (adaptively up to 32 MB) straight back to
# the kernel, so each forward pass page-faults its large tensors in afresh;
# keeping freed memory in the heap makes the encoder faster (the C++ runtime
# does the same, cmhanet_model.cpp). 32 MB is the largest
# mmap threshold every 64-bit glibc accepts; the trim threshold is only raised
# when that took (alone it would pin the mmap threshold at 128 kB).
try:
    import ctypes

    _libc = ctypes.CDLL(None)
    if _libc.mallopt(-3, 32 << 20) == 1:  # M_MMAP_THRESHOLD
        _libc.mallopt(-1, 1 << 30)  # M_TRIM_THRESHOLD
except (OSError, AttributeError):  # not glibc: nothing to tune
    pass
