"""Results of work submitted to any ``concurrent.futures``-style executor, in submission
order, each reported as it finishes (no pushlab imports: the trial runners and the
max-push search both use it)."""

from __future__ import annotations

from collections.abc import Callable, Sequence
from concurrent.futures import Executor, as_completed
from typing import Any


def map_in_order(executor: Executor, fn: Callable[[Any], Any], items: Sequence[Any],
                 on_result: Callable[[Any], None] | None = None) -> list[Any]:
    """``fn(item)`` for every item on ``executor``; the results in item order,
    ``on_result`` called with each as it finishes."""
    futures = {executor.submit(fn, item): k for k, item in enumerate(items)}
    results: list[Any] = [None] * len(items)
    for future in as_completed(futures):
        results[futures[future]] = future.result()
        if on_result is not None:
            on_result(results[futures[future]])
    return results
