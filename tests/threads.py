"""The tests' comparison of a loop across thread counts."""

import numba


def on_threads(fun):
    """``fun(parallel)`` serial, in parallel on one thread and on every thread numba has."""
    serial = fun(False)
    old = numba.get_num_threads()
    try:
        numba.set_num_threads(1)
        one = fun(True)
        numba.set_num_threads(numba.config.NUMBA_NUM_THREADS)
        every = fun(True)
    finally:
        numba.set_num_threads(old)
    return serial, one, every
