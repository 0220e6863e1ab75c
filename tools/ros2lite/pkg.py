"""``ros2 run`` and ``ros2 pkg list|prefix|executables``: the ament index, no ROS graph."""
from __future__ import annotations

import argparse
import os
import shlex
import signal
import subprocess
from pathlib import Path

from ament_index_python.packages import (PackageNotFoundError, get_package_prefix,
                                         get_packages_with_prefixes)

from ros2lite.common import CliError


def _prefix(package: str) -> str:
    try:
        return get_package_prefix(package)
    except (PackageNotFoundError, ValueError):
        raise CliError(f"Package '{package}' not found") from None


def package_executables(package: str) -> list[str]:
    """Names of the executable files in <prefix>/lib/<package>/, sorted."""
    lib = Path(_prefix(package)) / 'lib' / package
    if not lib.is_dir():
        return []
    return sorted(p.name for p in lib.iterdir()
                  if p.is_file() and os.access(p, os.X_OK))


def _without_ros2lite(python_path: str) -> str:
    """PYTHONPATH minus the tools/ folder the launcher added for ros2lite itself."""
    tools = str(Path(__file__).resolve().parents[1])
    return os.pathsep.join(p for p in python_path.split(os.pathsep)
                           if p and str(Path(p).resolve()) != tools)


def cmd_run(args: argparse.Namespace) -> int:
    """Run <prefix>/lib/<package>/<executable> with its arguments; return its status.

    As ros2run 0.32: the executable is a child process that gets the terminal's Ctrl-C itself
    (this process waits for it to finish), and a non-zero status is reported as
    '[ros2run]: Process exited with failure N' (or the name of the signal that ended it).
    """
    if args.executable not in package_executables(args.package):
        raise CliError('No executable found')
    path = str(Path(_prefix(args.package)) / 'lib' / args.package / args.executable)
    argv = [path, *args.argv]
    if args.prefix:
        argv = [*shlex.split(args.prefix), *argv]
    env = dict(os.environ, PYTHONPATH=_without_ros2lite(os.environ.get('PYTHONPATH', '')))
    process = subprocess.Popen(argv, env=env)
    while process.returncode is None:
        try:
            process.wait()
        except KeyboardInterrupt:
            pass   # the child got the signal too and shuts down; wait for it
    if process.returncode != 0:
        if -process.returncode in signal.Signals._value2member_map_:
            print(f'[ros2run]: {signal.Signals(-process.returncode).name}')
        else:
            print(f'[ros2run]: Process exited with failure {process.returncode}')
    return process.returncode


def cmd_executables(args: argparse.Namespace) -> int:
    packages = [args.package] if args.package else sorted(get_packages_with_prefixes())
    for package in packages:
        for executable in package_executables(package):
            if args.full_path:
                print(Path(_prefix(package)) / 'lib' / package / executable)
            else:
                print(f'{package} {executable}')
    return 0


def cmd_prefix(args: argparse.Namespace) -> int:
    print(_prefix(args.package))
    return 0


def cmd_list(args: argparse.Namespace) -> int:
    for package in sorted(get_packages_with_prefixes()):
        print(package)
    return 0


def add_commands(commands: argparse._SubParsersAction) -> None:
    run = commands.add_parser('run', help='Run a package specific executable')
    run.add_argument('--prefix', help="Prefix command, e.g. 'gdb -ex run --args'")
    run.add_argument('package', help='Name of the ROS package')
    run.add_argument('executable', help='Name of the executable')
    run.add_argument('argv', nargs=argparse.REMAINDER,
                     help='Pass arbitrary arguments to the executable')
    run.set_defaults(func=cmd_run)

    pkg = commands.add_parser('pkg', help='Various package related sub-commands')
    verbs = pkg.add_subparsers(dest='verb', metavar='<verb>', required=True)
    executables = verbs.add_parser('executables', help='Output a list of package specific '
                                                       'executables')
    executables.add_argument('package', nargs='?', help='The package name')
    executables.add_argument('--full-path', action='store_true',
                             help='Output the full path of the executables')
    executables.set_defaults(func=cmd_executables)
    prefix = verbs.add_parser('prefix', help='Output the prefix path of a package')
    prefix.add_argument('package', help='The package name')
    prefix.set_defaults(func=cmd_prefix)
    listing = verbs.add_parser('list', help='Output a list of available packages')
    listing.set_defaults(func=cmd_list)
