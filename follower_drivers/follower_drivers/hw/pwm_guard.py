"""Turn the motors' PWM outputs off when the motor_driver process ends, however it ends.

The kernel keeps a sysfs PWM channel running after the process that set it has gone: a
motor_driver killed with SIGKILL (a launcher's last escalation, ``kill -9``, the OOM killer) or
crashed inside a C extension never runs its shutdown code and would leave the wheels turning
at their last duty. So :class:`PwmGuard` starts this module as a small process of its own
(``python -m follower_drivers.hw.pwm_guard CHANNEL_FOLDER...``) in a session of its own (a
signal to the driver's process group does not reach it), with a pipe on its standard input.
It blocks reading the pipe; the kernel closes the pipe when the driver exits for any reason,
and at that end-of-file the guard writes ``duty_cycle`` 0 and ``enable`` 0 to every channel it
was given, then exits. Disabled PWM is the coast state of both bridges (L298N ENA low,
DRV8833/TB6612 both inputs low). Only the standard library is imported, to start fast.
"""
from __future__ import annotations

import os
import signal
import subprocess
import sys
from collections.abc import Iterable
from pathlib import Path


def outputs_off(folders: Iterable[str | Path]) -> list[str]:
    """duty_cycle 0, then enable 0, on every channel folder that exists (one never exported
    is off); the failures as text."""
    failures = []
    for folder in folders:
        if not Path(folder).is_dir():
            continue
        for name in ('duty_cycle', 'enable'):
            try:
                with open(Path(folder) / name, 'w', encoding='ascii') as stream:
                    stream.write('0')
            except OSError as exc:
                failures.append(f'{folder}/{name}: {exc}')
    return failures


class PwmGuard:
    """The guard process of a set of PWM channel folders (see the module docstring)."""

    def __init__(self, folders: Iterable[str | Path]) -> None:
        self.folders = [str(folder) for folder in folders]
        package_root = str(Path(__file__).resolve().parents[2])
        env = dict(os.environ)
        env['PYTHONPATH'] = os.pathsep.join(
            [package_root] + [p for p in env.get('PYTHONPATH', '').split(os.pathsep) if p])
        read_end, self._write_end = os.pipe()
        try:
            self.process = subprocess.Popen(
                [sys.executable, '-m', 'follower_drivers.hw.pwm_guard', *self.folders],
                stdin=read_end, stdout=subprocess.DEVNULL, env=env, start_new_session=True,
                close_fds=True)
        except OSError:
            os.close(self._write_end)
            raise
        finally:
            os.close(read_end)
        # The write end is not inheritable (PEP 446): only this process holds it, so the
        # guard sees end-of-file exactly when this process closes it or ends.

    def close(self, timeout: float = 2.0) -> None:
        """Release the guard: it turns the outputs off (again) and exits; wait for that, so a
        driver started next is not switched off by a late write."""
        if self._write_end >= 0:
            os.close(self._write_end)
            self._write_end = -1
        try:
            self.process.wait(timeout=timeout)
        except subprocess.TimeoutExpired:
            self.process.kill()
            self.process.wait(timeout=timeout)


def main(argv: list[str] | None = None) -> int:
    """Wait for end-of-file on stdin, then turn the given channels off."""
    folders = sys.argv[1:] if argv is None else argv
    # Ctrl-C in the driver's terminal or a hang-up must not end the guard before the driver.
    for name in ('SIGINT', 'SIGHUP', 'SIGTERM'):
        signal.signal(getattr(signal, name), signal.SIG_IGN)
    stdin = sys.stdin.buffer
    while stdin.read(4096):
        pass
    failures = outputs_off(folders)
    for failure in failures:
        print(f'pwm_guard: cannot turn off {failure}', file=sys.stderr)
    return 1 if failures else 0


if __name__ == '__main__':
    sys.exit(main())
