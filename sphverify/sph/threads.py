"""The one rule for a compiled loop's ``parallel`` argument."""

import numba


def use_threads(parallel: bool | None) -> bool:
    """``parallel`` as given; ``None`` (every loop's default): whether numba has more than one
    thread. Each loop's serial and parallel variants give the same bits, so this is a cost
    choice only."""
    return numba.get_num_threads() > 1 if parallel is None else bool(parallel)
