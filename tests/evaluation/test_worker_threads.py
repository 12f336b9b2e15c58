"""Each worker's threads: an equal share of the cores, set for OpenCV and for the libraries that read the
thread variables, without overriding what the user or the cluster set."""

import os

import cv2
import pytest

from fcbt.evaluation.worker_threads import limit_threads, share_of_cores


def test_workers_share_the_cores_equally_and_each_gets_at_least_one_thread():
    assert share_of_cores(1, cores=2) == 2
    assert share_of_cores(2, cores=2) == 1
    assert share_of_cores(3, cores=2) == 1
    assert share_of_cores(3, cores=16) == 5


def test_a_limited_worker_runs_opencv_on_its_threads_and_keeps_a_thread_variable_already_set(monkeypatch):
    monkeypatch.setattr(os, "environ", {"OMP_NUM_THREADS": "3"})
    threads_before = cv2.getNumThreads()
    try:
        limit_threads(1)
        assert cv2.getNumThreads() == 1
        assert os.environ["LP_NUM_THREADS"] == "1" and os.environ["OPENBLAS_NUM_THREADS"] == "1"
        assert os.environ["OMP_NUM_THREADS"] == "3"
    finally:
        cv2.setNumThreads(threads_before)


def test_a_worker_cannot_be_limited_to_no_thread():
    with pytest.raises(ValueError, match="at least 1 thread"):
        limit_threads(0)
