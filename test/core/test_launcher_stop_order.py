"""The launcher stops its processes one at a time, the last started first.

A DDS participant destroyed while peers leave at the same moment can deadlock in Fast DDS 2.14
(process_launcher.Launcher.stop_all), and a controller's final zero command must find its
driver still running; both need the next process stopped only once the previous one is gone.
The children here are plain Python processes that note when Ctrl-C reached them.
"""
from __future__ import annotations

import subprocess
import sys
import textwrap
from pathlib import Path

from follower_bringup.process_launcher import STOP_TIMEOUT, Launcher
from follower_ros.runner import TEARDOWN_LIMIT

CHILD = textwrap.dedent('''
    import signal, sys, time
    name, log = sys.argv[1], sys.argv[2]

    def stop(*_):
        with open(log, 'a') as out:
            out.write(f'{name} stop {time.monotonic()}\\n')
        time.sleep(0.3)                      # a node's teardown takes a moment
        with open(log, 'a') as out:
            out.write(f'{name} gone {time.monotonic()}\\n')
        sys.exit(0)

    signal.signal(signal.SIGINT, stop)
    print('ready', flush=True)
    while True:
        time.sleep(0.05)
''')


def test_processes_stop_one_at_a_time_the_last_started_first(tmp_path: Path) -> None:
    script = tmp_path / 'child.py'
    script.write_text(CHILD, encoding='utf-8')
    log = tmp_path / 'events.log'
    launcher = Launcher([], stop_timeout=STOP_TIMEOUT)
    for name in ('driver', 'odometry', 'controller'):       # start order
        child = subprocess.Popen([sys.executable, str(script), name, str(log)],
                                 stdout=subprocess.PIPE, start_new_session=True, text=True)
        assert child.stdout.readline().strip() == 'ready'
        launcher.processes[name] = child

    launcher.stop_all()

    assert all(child.returncode == 0 for child in launcher.processes.values())
    events = [line.split() for line in log.read_text(encoding='utf-8').splitlines()]
    assert [(name, what) for name, what, _ in events] == [
        ('controller', 'stop'), ('controller', 'gone'), ('odometry', 'stop'),
        ('odometry', 'gone'), ('driver', 'stop'), ('driver', 'gone')]
    times = [float(at) for _, _, at in events]
    assert times == sorted(times)


def test_a_hung_teardown_reports_itself_before_the_launcher_escalates() -> None:
    # A node whose teardown hangs prints its threads and exits 1 (follower_ros.runner) while
    # the launcher still waits for it after SIGINT, so the log says where it hung.
    assert TEARDOWN_LIMIT < STOP_TIMEOUT
