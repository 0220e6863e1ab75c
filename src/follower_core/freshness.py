"""When an input is too old to act on: the one rule every watchdog of the graph uses.

An input's age is the caller's clock now minus the time it arrived, in seconds. It is stale
when it is older than the timeout, when there is none (an infinite or NaN age), and also when
the age is negative: the clock went backwards since it arrived (a restarted ``sim_world``, a
replayed bag, a stepped system clock), so how old it really is cannot be known. Counting such
an input as fresh would keep a watchdog silent until the clock caught up again (90 s of
silence after a 90 s jump back) while the motors run on the last command. Nothing here reads
a clock.
"""
from __future__ import annotations


def is_stale(age: float, timeout: float) -> bool:
    """True when an input ``age`` s old must not be used any more (see the module docstring)."""
    return not 0.0 <= age <= timeout
