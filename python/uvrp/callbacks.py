"""What a callback's answer means, one rule for every callback of the API that can stop its
work (`progress` of `solve`, `proceed` of `lower_bound`): returning False stops the work
(numpy's False too); anything else goes on, None included, so a callback that only reports
need not return. The `progress` of `uvrp.sim.simulate` and `uvrp.flight.fly` only reports: a
flight is not left half-flown, and its answer is ignored."""

from __future__ import annotations

from typing import Any

import numpy as np

from .errors import UvrpError


def check_callback(f: Any, name: str) -> None:
    if f is not None and not callable(f):
        raise UvrpError(f"{name}: must be a function or None, got {type(f).__name__}")


def says_stop(answer: Any) -> bool:
    return answer is False or answer is np.False_
