"""Real-time pacing of a fixed-step simulation (ROS-free, fed with wall-clock dt).

The simulator steps physics at a fixed simulated ``step`` and wants to run ``real_time_factor``
times faster than the wall clock. The caller measures the wall time that passed since its last
call (a steady clock) and asks :meth:`RealTimePacer.advance` whether one step is due now. At
most one step per call, never a burst: between two steps the host runs the other timers, so
sensor samples stay on the physics grid. When the CPU cannot keep up the pacer drops the
backlog (the run becomes slower than asked) instead of jumping the clock, and says so.
"""
from __future__ import annotations

import math

MAX_LAG_STEPS = 20      # steps behind the wall clock after which the backlog is dropped
STARTUP_GRACE = 2.0     # s of wall time in which falling behind is normal (first renders, DDS)


class RealTimePacer:
    """Decides, call by call, whether the next physics step is due."""

    def __init__(self, step: float, real_time_factor: float,
                 max_lag_steps: int = MAX_LAG_STEPS, startup_grace: float = STARTUP_GRACE
                 ) -> None:
        if not (math.isfinite(step) and step > 0):
            raise ValueError(f'step must be a positive number of seconds, got {step!r}')
        self.step = float(step)
        self.max_lag_steps = int(max_lag_steps)
        self.startup_grace = float(startup_grace)
        self.real_time_factor = real_time_factor
        self.wall_time = 0.0      # s of wall time fed in so far
        self.lagging = False      # the backlog was dropped after the start-up grace
        self._owed = 0.0          # simulated s the wall clock is ahead of the physics

    @property
    def real_time_factor(self) -> float:
        return self._real_time_factor

    @real_time_factor.setter
    def real_time_factor(self, value: float) -> None:
        """Takes effect for the wall time fed after the change."""
        if not (math.isfinite(value) and value > 0):
            raise ValueError(f'real_time_factor must be positive, got {value!r}')
        self._real_time_factor = float(value)

    @property
    def wall_period(self) -> float:
        """Wall seconds per step at the current factor (the host's timer period)."""
        return self.step / self._real_time_factor

    def advance(self, wall_dt: float) -> bool:
        """Feed ``wall_dt`` s of wall time; True when one physics step should run now."""
        wall_dt = max(0.0, float(wall_dt))
        self.wall_time += wall_dt
        self._owed += wall_dt * self._real_time_factor
        if self._owed > self.max_lag_steps * self.step:
            if self.wall_time > self.startup_grace:
                self.lagging = True
            self._owed = self.step          # drop the backlog, keep this step
        if self._owed < self.step * (1.0 - 1e-9):
            return False
        self._owed -= self.step
        return True
