"""Constraints for tests/test_batch.py that make a job fail hard inside its worker, through
ms.plan's ordinary `constraints=` (no hook in the library): the worker process is killed, a
Rust panic is raised (the extension's documented `_panic_for_tests`), or the job never returns.
Module-level functions, so that jobs carrying them pickle by reference."""

import os
import signal
import time


def kill_worker(q):
    os.kill(os.getpid(), signal.SIGKILL)
    return True


def panic(q):
    from multiskill import _native

    _native._panic_for_tests("a job that panics")
    return True


def hang(q):
    time.sleep(3600)
    return True


def slow(q):
    """Every configuration the planner asks about costs 1 ms more: a long-running job."""
    time.sleep(0.001)
    return True


def raise_error(q):
    raise ValueError("a constraint that raises")
