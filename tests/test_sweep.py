"""Sweeps over any Executor give the same, ordered results; the progress bar is quiet off a TTY."""

import io
from concurrent.futures import ThreadPoolExecutor

import pytest

from constitutive.sweep import Progress, sweep_map


def _square(x):
    return x * x


def test_serial_pool_and_custom_executor_agree_in_order():
    items = list(range(7))
    expected = [x * x for x in items]
    assert sweep_map(_square, items, "serial") == expected
    assert sweep_map(_square, items, None) == expected  # local process pool
    with ThreadPoolExecutor(3) as ex:
        assert sweep_map(_square, items, ex) == expected


def test_progress_is_silent_when_not_a_terminal_and_draws_when_asked():
    quiet = io.StringIO()
    with Progress(3, "x", stream=quiet) as p:
        for _ in range(3):
            p.update()
    assert quiet.getvalue() == ""
    loud = io.StringIO()
    with Progress(2, "solve", stream=loud, quiet=False) as p:
        p.update()
        p.update()
    assert "2/2" in loud.getvalue() and "solve" in loud.getvalue()


def test_bad_executor_name_is_rejected():
    with pytest.raises(ValueError, match="executor"):
        sweep_map(_square, [1, 2], "threads")
