"""How many threads one worker's episodes may use. OpenCV (the flow, resizing, remapping) and Mesa's
software renderer (llvmpipe, which renders the cameras where there is no GPU) each start one thread per
core of the machine by default; with several workers on one machine their threads then contend for the
same cores, and an episode runs slower beside another than alone. A worker limited to its share of the
cores avoids that."""

from __future__ import annotations

import os

THREAD_VARIABLES = ("LP_NUM_THREADS", "OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS")
"""Read by Mesa's llvmpipe when it opens a display, and by OpenMP and BLAS libraries when they load."""


def share_of_cores(workers: int, cores: int | None = None) -> int:
    """The threads each of ``workers`` workers on a machine with ``cores`` cores (default: this one's) gets:
    an equal share, at least one."""
    cores = cores or os.cpu_count() or 1
    return max(1, cores // workers)


def limit_threads(threads: int) -> None:
    """In a worker, before its first episode: OpenCV uses at most ``threads`` threads from now on, and so do
    the renderer and the OpenMP and BLAS libraries that load after this (a variable of THREAD_VARIABLES that
    is already set, by the user or the cluster, is kept)."""
    if threads < 1:
        raise ValueError(f"a worker needs at least 1 thread, got {threads}")
    for variable in THREAD_VARIABLES:
        os.environ.setdefault(variable, str(threads))
    import cv2

    cv2.setNumThreads(threads)
