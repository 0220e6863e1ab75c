"""Packaging truth: each package.xml names what its Python code imports, as rosdep keys.

An apt-based ROS install (``rosdep install --from-paths . --ignore-src``) installs only what
package.xml declares, so a missing ``exec_depend`` is a node that dies with ImportError on a
real robot while the pip-based workspace here works. Each package's Python files are parsed
(ast: every ``import``, at top level or inside a function, since lazy imports run too); each
imported distribution maps to its rosdep key through the table below and must be an
``exec_depend`` (or ``depend``); a declared run-time key must be imported, unless the table of
run-time-only dependencies gives the reason.

pip names and rosdep keys differ: setup.py (pip) installs ``opencv-python-headless`` and
``pyyaml``; rosdep knows the same modules as ``python3-opencv`` and ``python3-yaml`` (the
Debian/Ubuntu packages). Both are right in their own file.
"""
from __future__ import annotations

import ast
import sys
import xml.etree.ElementTree as ElementTree
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[2]

# package -> (folder holding package.xml and setup.py, folder of its Python modules)
PACKAGES: dict[str, tuple[str, str]] = {
    'follower_core': ('src', 'src/follower_core'),
    'follower_ros': ('src/follower_ros', 'src/follower_ros/follower_ros'),
    'follower_perception': ('follower_perception', 'follower_perception/follower_perception'),
    'follower_planner': ('follower_planner', 'follower_planner/follower_planner'),
    'follower_control': ('follower_control', 'follower_control/follower_control'),
    'follower_drivers': ('follower_drivers', 'follower_drivers/follower_drivers'),
    'follower_bringup': ('follower_bringup', 'follower_bringup/follower_bringup'),
}

# Third-party top-level module -> (rosdep key, pip name).
THIRD_PARTY: dict[str, tuple[str, str]] = {
    'numpy': ('python3-numpy', 'numpy'),
    'cv2': ('python3-opencv', 'opencv-python-headless'),
    'yaml': ('python3-yaml', 'pyyaml'),
    'torch': ('python3-torch', 'torch'),
    'matplotlib': ('python3-matplotlib', 'matplotlib'),
    'tqdm': ('python3-tqdm', 'tqdm'),
    # libgpiod's v2 bindings: Debian/Ubuntu python3-libgpiod (Ubuntu 24.04: libgpiod 2.1),
    # pip gpiod 2.x (requirements.txt).
    'gpiod': ('python3-libgpiod', 'gpiod'),
}
# PyPI-only libraries (no rosdep key): the package.xml must name their pip name in a comment
# (what `pip install` to run), and requirements.txt must pin them.
PIP_ONLY: dict[str, str] = {'rosbags': 'rosbags', 'foxglove': 'foxglove-sdk',
                            'mcap': 'mcap', 'websockets': 'websockets'}
# ROS 2 packages imported under their own name (their rosdep key is the package name).
ROS_PACKAGES = frozenset({
    'rclpy', 'ament_index_python', 'rcl_interfaces', 'builtin_interfaces', 'std_msgs',
    'geometry_msgs', 'sensor_msgs', 'nav_msgs', 'rosgraph_msgs', 'std_srvs', 'diagnostic_msgs'})

# Run-time dependencies that no Python file imports, with the reason.
RUNTIME_ONLY: dict[str, dict[str, str]] = {
    'follower_bringup': {
        name: 'the launchers start its executables as processes'
        for name in ('follower_perception', 'follower_planner', 'follower_control',
                     'follower_drivers')},
}

RUN_TAGS = ('exec_depend', 'depend')


def imported_modules(folder: Path) -> dict[str, set[str]]:
    """Top-level module -> files importing it (absolute imports only)."""
    found: dict[str, set[str]] = {}
    for path in sorted(folder.rglob('*.py')):
        tree = ast.parse(path.read_text(encoding='utf-8'), filename=str(path))
        for node in ast.walk(tree):
            if isinstance(node, ast.Import):
                names = [alias.name for alias in node.names]
            elif isinstance(node, ast.ImportFrom) and node.level == 0 and node.module:
                names = [node.module]
            else:
                continue
            for name in names:
                found.setdefault(name.split('.')[0], set()).add(
                    str(path.relative_to(ROOT)))
    return found


def rosdep_key(module: str) -> str | None:
    """The rosdep key of an imported top-level module; None for the standard library."""
    if module in sys.stdlib_module_names or module == '__future__' or module in PIP_ONLY:
        return None
    if module in THIRD_PARTY:
        return THIRD_PARTY[module][0]
    if module in ROS_PACKAGES or module in PACKAGES:
        return module
    raise AssertionError(f'import of {module!r}: add it to THIRD_PARTY or ROS_PACKAGES in '
                         'test/core/test_packaging.py with its rosdep key, and to package.xml')


def declared(package: str, tags: tuple[str, ...] = RUN_TAGS) -> set[str]:
    """The keys of the given dependency tags in the package's package.xml."""
    root = ElementTree.parse(ROOT / PACKAGES[package][0] / 'package.xml').getroot()
    assert root.findtext('name') == package
    return {element.text.strip() for tag in tags for element in root.iter(tag)}


def needed(package: str) -> dict[str, set[str]]:
    """rosdep key -> files of the package whose imports need it (itself excluded)."""
    out: dict[str, set[str]] = {}
    for module, files in imported_modules(ROOT / PACKAGES[package][1]).items():
        key = rosdep_key(module)
        if key is not None and key != package:
            out.setdefault(key, set()).update(files)
    return out


def test_every_workspace_package_is_in_the_table():
    found = {ElementTree.parse(path).getroot().findtext('name')
             for path in ROOT.glob('**/package.xml')
             if not {'build', 'install', 'log', '.venv'} & set(path.relative_to(ROOT).parts)}
    assert found == set(PACKAGES)


@pytest.mark.parametrize('package', sorted(PACKAGES))
def test_package_xml_declares_every_import(package):
    have = declared(package)
    missing = {key: sorted(files) for key, files in needed(package).items() if key not in have}
    assert not missing, (f'{PACKAGES[package][0]}/package.xml lacks '
                         + ', '.join(f'<exec_depend>{key}</exec_depend> (imported in '
                                     f'{files[0]}{" ..." if len(files) > 1 else ""})'
                                     for key, files in sorted(missing.items())))


@pytest.mark.parametrize('package', sorted(PACKAGES))
def test_package_xml_declares_nothing_unused(package):
    unused = declared(package) - set(needed(package)) - set(RUNTIME_ONLY.get(package, {}))
    assert not unused, (f'{PACKAGES[package][0]}/package.xml declares {sorted(unused)}, which '
                        'no Python file of the package imports (remove it, or give the reason '
                        'in RUNTIME_ONLY)')


@pytest.mark.parametrize('package', sorted(PACKAGES))
def test_pip_only_libraries_are_named_in_package_xml_and_pinned(package):
    modules = imported_modules(ROOT / PACKAGES[package][1])
    xml = (ROOT / PACKAGES[package][0] / 'package.xml').read_text(encoding='utf-8')
    pins = (ROOT / 'requirements.txt').read_text(encoding='utf-8')
    for module in sorted(set(modules) & set(PIP_ONLY)):
        pip_name = PIP_ONLY[module]
        assert pip_name in xml, f'{package}/package.xml: say "pip install {pip_name}" in a comment'
        assert f'\n{pip_name}==' in pins, f'requirements.txt does not pin {pip_name}'


def test_tests_declare_pytest():
    for package in PACKAGES:
        assert 'python3-pytest' in declared(package, ('test_depend',)), package


def test_follower_core_setup_py_names_the_same_modules_by_their_pip_names():
    """follower_core also installs with pip (no ROS): setup.py must pull the same libraries."""
    tree = ast.parse((ROOT / 'src' / 'setup.py').read_text(encoding='utf-8'))
    requirements: set[str] = set()
    for node in ast.walk(tree):
        if isinstance(node, ast.keyword) and node.arg in ('install_requires', 'extras_require'):
            value = ast.literal_eval(node.value)
            items = value if isinstance(value, list) else [v for vs in value.values() for v in vs]
            requirements.update(item.split('=')[0].split('<')[0].split('>')[0].strip()
                                for item in items)
    modules = imported_modules(ROOT / 'src' / 'follower_core')
    pip_names = {THIRD_PARTY[module][1] for module in modules if module in THIRD_PARTY}
    assert pip_names <= requirements, sorted(pip_names - requirements)
    assert requirements - {'setuptools'} <= pip_names, sorted(requirements - pip_names)


def test_the_check_finds_a_missing_dependency(tmp_path, monkeypatch):
    """The comparison itself: an import of cv2 without python3-opencv is reported."""
    package = tmp_path / 'pkg'
    (package / 'pkg').mkdir(parents=True)
    (package / 'pkg' / 'node.py').write_text('def grab():\n    import cv2\n    return cv2\n')
    (package / 'package.xml').write_text(
        '<package format="3"><name>pkg</name><exec_depend>rclpy</exec_depend></package>')
    monkeypatch.setattr(sys.modules[__name__], 'ROOT', tmp_path)
    monkeypatch.setitem(PACKAGES, 'pkg', ('pkg', 'pkg/pkg'))
    assert needed('pkg') == {'python3-opencv': {'pkg/pkg/node.py'}}
    with pytest.raises(AssertionError, match=r'lacks <exec_depend>python3-opencv'):
        test_package_xml_declares_every_import('pkg')
    with pytest.raises(AssertionError, match=r"declares \['rclpy'\]"):
        test_package_xml_declares_nothing_unused('pkg')
