"""Start a node graph as separate processes: the stand-in for launch files.

ros2 launch and launch_ros are not available from the PyPI wheels, so this small supervisor does
what a launch file would: start each node's executable with its parameter files, forward every
line it prints prefixed with the node name, and stop every process it started when the user
presses Ctrl-C or when one of them dies. No process outlives the launcher: children run in their
own session (so a terminal's Ctrl-C reaches them only through the launcher, in order) and ask
the kernel to send them SIGTERM if the launcher itself is killed (PR_SET_PDEATHSIG).

Exit status: 0 when the run ended as asked (Ctrl-C / SIGTERM, or a node marked ``ends_launch``
finished with status 0, e.g. a simulated scenario ran to its end) and every node then exited
cleanly (status 0); 1, with the node named, when a node died, could not be started or did not
exit cleanly when stopped.
"""
from __future__ import annotations

import ctypes
import dataclasses
import os
import signal
import subprocess
import sys
import tempfile
import threading
from pathlib import Path
from typing import Any, TextIO

import yaml

EXIT_OK = 0
EXIT_NODE_FAILED = 1

_PR_SET_PDEATHSIG = 1
STOP_TIMEOUT = 10.0   # s a process gets after each stop signal before the next one
STILL_RUNNING = '{name} still running after {signal}; escalating'   # said on each escalation


@dataclasses.dataclass
class NodeSpec:
    """One node process: which executable, with which parameters."""

    package: str
    executable: str
    name: str = ''   # node name (the executable's own by default) and label of its log lines
    param_files: list[Path] = dataclasses.field(default_factory=list)
    params: dict[str, Any] = dataclasses.field(default_factory=dict)
    extra_args: list[str] = dataclasses.field(default_factory=list)   # after --ros-args
    args: list[str] = dataclasses.field(default_factory=list)   # before --ros-args
    ends_launch: bool = False   # its clean exit ends the whole launch (e.g. sim_world at the end)
    namespace: str = ''   # '' or 'robot1' (no leading slash): every node of it under /robot1

    def __post_init__(self) -> None:
        if not self.name:
            self.name = self.executable


def package_prefix(package: str) -> Path:
    """Install prefix of a package, found through ament_index (AMENT_PREFIX_PATH)."""
    from ament_index_python.packages import PackageNotFoundError, get_package_prefix
    try:
        return Path(get_package_prefix(package))
    except PackageNotFoundError as error:
        raise LaunchError(f'package {package!r} not found on AMENT_PREFIX_PATH: build the '
                          'workspace and source scripts/env.sh (or install/setup.bash)') from error


def package_share(package: str) -> Path:
    """Share directory of a package (its config/ and models/)."""
    return package_prefix(package) / 'share' / package


def config_file(package: str, file_name: str) -> Path:
    """An installed parameter file of a package; LaunchError if it is missing."""
    path = package_share(package) / 'config' / file_name
    if not path.is_file():
        raise LaunchError(f'parameter file {path} not found')
    return path


class LaunchError(RuntimeError):
    """A launch could not be set up (missing package, executable or file)."""


def namespaced_param_file(path: Path, namespace: str, out_dir: Path) -> Path:
    """A copy of a parameter file whose node keys are moved under /<namespace>.

    rcl matches a key such as ``planner`` against the fully qualified name ``/planner`` only, so
    under a namespace such a file would silently not apply. The shipped files key their node
    sections ``/**/<node>`` (any namespace) and stay as they are, like every key that is
    already absolute ('/**', '/robot1/planner'); a plain-keyed file (a user's own board or
    calibration file) is moved under the namespace.
    """
    document = yaml.safe_load(path.read_text(encoding='utf-8')) or {}
    moved = {(key if str(key).startswith('/') else f'/{namespace}/{key}'): value
             for key, value in document.items()}
    copy = out_dir / f'{namespace.replace("/", "_")}_{path.parent.parent.name}_{path.name}'
    copy.write_text(yaml.safe_dump(moved, sort_keys=False), encoding='utf-8')
    return copy


def command_line(spec: NodeSpec, override_dir: Path) -> list[str]:
    """The argv that starts a node: lib/<package>/<executable> [args] --ros-args ...

    Overrides go into a node-keyed parameter file given last: a value in a node-keyed file
    beats a command-line ``-p`` in rcl, whatever their order, so ``-p`` could not override the
    package's own YAML. A namespace is a ``__ns`` remap, which applies to every node of the
    process (sim_world hosts several).
    """
    executable = package_prefix(spec.package) / 'lib' / spec.package / spec.executable
    if not os.access(executable, os.X_OK):
        raise LaunchError(f'executable {executable} not found (is {spec.package} built?)')
    # No __node remap: in a process that hosts several nodes (sim_world) it would rename all.
    argv = [str(executable), *spec.args, '--ros-args']
    if spec.namespace:
        argv += ['-r', f'__ns:=/{spec.namespace}']
    for path in spec.param_files:
        if spec.namespace:
            path = namespaced_param_file(Path(path), spec.namespace, override_dir)
        argv += ['--params-file', str(path)]
    if spec.params:
        key = f'/{spec.namespace}/{spec.name}' if spec.namespace else spec.name
        override = override_dir / f'{spec.name}_overrides.yaml'
        override.write_text(yaml.safe_dump({key: {'ros__parameters': dict(spec.params)}}),
                            encoding='utf-8')
        argv += ['--params-file', str(override)]
    return argv + spec.extra_args


def _die_with_parent() -> None:
    """Runs in the child before exec: SIGTERM when the launcher dies; own session."""
    os.setsid()
    try:
        libc = ctypes.CDLL('libc.so.6', use_errno=True)
        libc.prctl(_PR_SET_PDEATHSIG, signal.SIGTERM)
    except OSError:
        pass


class Launcher:
    """Supervise a set of node processes (see the module docstring)."""

    def __init__(self, specs: list[NodeSpec], *, out: TextIO = sys.stdout,
                 stop_timeout: float = STOP_TIMEOUT) -> None:
        names = [spec.name for spec in specs]
        if len(set(names)) != len(names):
            raise LaunchError(f'node names must be unique, got {names}')
        self.specs = specs
        self.out = out
        self.stop_timeout = stop_timeout
        self.processes: dict[str, subprocess.Popen] = {}
        self._threads: list[threading.Thread] = []
        self._print_lock = threading.Lock()
        self._stop_requested = threading.Event()
        self._override_dir: tempfile.TemporaryDirectory | None = None

    def say(self, text: str) -> None:
        with self._print_lock:
            print(f'[launcher] {text}', file=self.out, flush=True)

    def _forward(self, name: str, stream) -> None:
        for raw in iter(stream.readline, b''):
            line = raw.decode('utf-8', errors='replace').rstrip('\n')
            with self._print_lock:
                print(f'[{name}] {line}', file=self.out, flush=True)
        stream.close()

    def start(self) -> None:
        self._override_dir = tempfile.TemporaryDirectory(prefix='follower_launch_')
        override_dir = Path(self._override_dir.name)
        # Resolve every command line before starting anything: fail early, start nothing.
        argvs = [(spec, command_line(spec, override_dir)) for spec in self.specs]
        env = dict(os.environ, PYTHONUNBUFFERED='1', RCUTILS_COLORIZED_OUTPUT='0')
        for spec, argv in argvs:
            process = subprocess.Popen(argv, stdout=subprocess.PIPE, stderr=subprocess.STDOUT,
                                       stdin=subprocess.DEVNULL, env=env,
                                       preexec_fn=_die_with_parent)
            self.processes[spec.name] = process
            thread = threading.Thread(target=self._forward, args=(spec.name, process.stdout),
                                      daemon=True)
            thread.start()
            self._threads.append(thread)
            self.say(f'started {spec.name} (pid {process.pid}): {spec.package}/{spec.executable}')

    def request_stop(self, *_: Any) -> None:
        """Signal handler: ask run() to stop everything."""
        self._stop_requested.set()

    def stop_all(self) -> None:
        """Stop the live processes one at a time, the last started first: SIGINT (like Ctrl-C),
        then SIGTERM, then SIGKILL, each after ``stop_timeout`` s.

        One at a time, because a DDS participant being destroyed while peers leave at the same
        moment can deadlock in Fast DDS 2.14 (the rmw of the Jazzy wheels): the destroying
        thread waits in ``DomainParticipant::set_listener`` for a discovery callback about a
        departing peer, which waits for a lock the destroying thread holds. With every node
        stopped at once a stop hung now and then (1 of 62 in a loop of short runs, once in CI;
        docs/ARCHITECTURE.md, "Stopping a graph"). The last started first: the controllers
        stop before the drivers they command, so a final zero command still finds its driver
        running.
        """
        for name in reversed(list(self.processes)):
            self._stop_one(name, self.processes[name])
        for thread in self._threads:
            thread.join(timeout=2.0)
        if self._override_dir is not None:
            self._override_dir.cleanup()
            self._override_dir = None

    def _stop_one(self, name: str, process: subprocess.Popen) -> None:
        """SIGINT, then SIGTERM, then SIGKILL to one process group until it has exited."""
        for escalation in (signal.SIGINT, signal.SIGTERM, signal.SIGKILL):
            if process.poll() is not None:
                return
            try:
                os.killpg(process.pid, escalation)
            except ProcessLookupError:
                pass
            try:
                process.wait(timeout=self.stop_timeout)
                return
            except subprocess.TimeoutExpired:
                if escalation != signal.SIGKILL:
                    self.say(STILL_RUNNING.format(name=name,
                                                  signal=signal.Signals(escalation).name))

    def run(self) -> int:
        """Start the graph, wait for the end, stop everything; return the exit status."""
        previous = {sig: signal.signal(sig, self.request_stop)
                    for sig in (signal.SIGINT, signal.SIGTERM)}
        try:
            try:
                self.start()
            except (LaunchError, OSError) as error:
                self.say(f'cannot start: {error}')
                self.stop_all()
                return EXIT_NODE_FAILED
            failed = self._wait()
            self.stop_all()
            return self._final_status(failed)
        finally:
            for sig, handler in previous.items():
                signal.signal(sig, handler)

    @property
    def interrupted(self) -> bool:
        """True once a stop was asked for (SIGINT or SIGTERM to the launcher)."""
        return self._stop_requested.is_set()

    def _wait(self) -> str:
        """Wait for the end of the run; return the name of a node that died, or ''."""
        ends_launch = {spec.name for spec in self.specs if spec.ends_launch}
        while not self._stop_requested.wait(0.1):
            for name, process in self.processes.items():
                code = process.poll()
                if code is None:
                    continue
                if name in ends_launch and code == 0:
                    self.say(f'{name} finished; stopping the other nodes')
                    return ''
                self.say(f'{name} exited with status {code}; stopping the other nodes')
                return name
        self.say('interrupted; stopping all nodes')
        return ''

    def _final_status(self, failed: str) -> int:
        """0 when no node died and every node exited with status 0 (``failed``: the one seen
        dying first, already reported)."""
        unclean = [f'{name} (status {process.returncode})'
                   for name, process in self.processes.items()
                   if process.returncode != 0 and name != failed]
        if unclean:
            self.say(f'not stopped cleanly: {", ".join(unclean)}')
        if failed or unclean:
            return EXIT_NODE_FAILED
        self.say('every node exited cleanly')
        return EXIT_OK
