"""Every package's package.xml declares what its Python code imports, by rosdep
key, so that `rosdep install --from-paths ros2_ws/src` on a robot computer
installs everything; the tests of a package (tests/<package>) count as its
test dependencies. A synthetic package shows that an undeclared import fails."""
from __future__ import annotations

import ast
import os
import sys
import xml.etree.ElementTree as ET
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[2]
SRC = ROOT / 'ros2_ws' / 'src'
TESTS = ROOT / 'tests'

# Python modules that are not ROS packages: their rosdep keys (ros/rosdistro
# rosdep/python.yaml; `-pip` keys where only pip has them). dynamixel_sdk is
# the ROS package of that name (ROBOTIS, released for Jazzy), which installs
# the Python module.
ROSDEP_KEYS = {
    'numpy': 'python3-numpy',
    'yaml': 'python3-yaml',
    'torch': 'python3-torch',
    'tqdm': 'python3-tqdm',
    'cv2': 'python3-opencv',
    'mujoco': 'python3-mujoco-pip',
    'gymnasium': 'python3-gymnasium-pip',
    'stable_baselines3': 'python3-stable-baselines3-pip',
    'imageio': 'python3-imageio',
    'matplotlib': 'python3-matplotlib',
    'pytest': 'python3-pytest',
    'dynamixel_sdk': 'dynamixel_sdk',
}
# Test-side modules of this repository (tests/harness, tests/doubles); a
# folder named after a package holds that package's tests, not a module.
TEST_LOCAL = {p.stem if p.is_file() else p.name for p in TESTS.iterdir()
              if (p.suffix == '.py' or (p.is_dir() and not p.name.startswith(('.', '_'))))
              and not (SRC / p.name / 'package.xml').exists()}


def imports(files) -> set[str]:
    """Top-level modules imported anywhere in these files (lazy imports included)."""
    found = set()
    for path in files:
        for node in ast.walk(ast.parse(Path(path).read_text(), str(path))):
            if isinstance(node, ast.Import):
                found.update(a.name.split('.')[0] for a in node.names)
            elif isinstance(node, ast.ImportFrom) and node.level == 0 and node.module:
                found.add(node.module.split('.')[0])
    return found


def is_ros_package(name: str) -> bool:
    """Known to the ament index (the workspace or the ROS install): its own rosdep key."""
    if (SRC / name / 'package.xml').exists():
        return True
    prefixes = os.environ.get('AMENT_PREFIX_PATH', '').split(os.pathsep)
    return any((Path(p) / 'share' / 'ament_index' / 'resource_index' / 'packages' / name).exists()
               for p in prefixes if p)


def rosdep_key(module: str) -> str | None:
    """The key a module needs declared; None for the standard library. Unknown: an error."""
    if module in sys.stdlib_module_names or module == '__future__':
        return None
    if module in ROSDEP_KEYS:
        return ROSDEP_KEYS[module]
    if is_ros_package(module):
        return module
    raise LookupError(f'no rosdep key known for the Python module {module!r}: find it in '
                      'rosdistro rosdep/python.yaml and add it to ROSDEP_KEYS')


def declared(package_xml: Path) -> tuple[set[str], set[str]]:
    """(run, test) dependencies of a package.xml (format 3)."""
    root = ET.parse(package_xml).getroot()
    tags = lambda *names: {e.text.strip() for n in names for e in root.iter(n)}  # noqa: E731
    run = tags('depend', 'exec_depend')
    return run, run | tags('test_depend')


def check_package(pkg_dir: Path, tests_dir: Path | None = None) -> list[str]:
    """What is wrong between a package's imports and its package.xml, one line each."""
    name = pkg_dir.name
    run, test = declared(pkg_dir / 'package.xml')
    code = [p for p in pkg_dir.rglob('*.py') if p.name != 'setup.py']
    need_run = {k for m in imports(code) if m != name and (k := rosdep_key(m))}
    need_test = set()
    if tests_dir is not None and tests_dir.is_dir():
        need_test = {k for m in imports(tests_dir.rglob('*.py'))
                     if m != name and m not in TEST_LOCAL and (k := rosdep_key(m))}
    problems = [f'{name}: imports need <exec_depend>{k}</exec_depend>' for k in sorted(need_run - run)]
    problems += [f'{name}: tests/{name} imports need <test_depend>{k}</test_depend>'
                 for k in sorted(need_test - test)]
    unused = (test - {'ament_copyright', 'ament_flake8', 'ament_pep257'}) - need_run - need_test
    problems += [f'{name}: declares {k}, which neither it nor its tests import' for k in sorted(unused)]
    return problems


PYTHON_PACKAGES = sorted(p.parent.name for p in SRC.glob('*/setup.py'))


def test_every_python_package_is_checked():
    assert set(PYTHON_PACKAGES) == {'dlpg', 'dlpg_learner', 'snapbot_description', 'snapbot_driver',
                                    'snapbot_episode', 'snapbot_evaluation', 'snapbot_localizer',
                                    'snapbot_ros', 'snapbot_sim'}


@pytest.mark.parametrize('package', PYTHON_PACKAGES)
def test_package_xml_declares_every_import(package):
    assert check_package(SRC / package, TESTS / package) == []


PACKAGE_XML = """<?xml version="1.0"?>
<package format="3">
  <name>fake_pkg</name><version>0.0.0</version><description>x</description>
  <maintainer email="someone@example.com">x</maintainer><license>Apache-2.0</license>
  {deps}
</package>
"""


def make_package(tmp_path, deps: str, code: str, test_code: str = 'import pytest\n') -> tuple[Path, Path]:
    pkg = tmp_path / 'src' / 'fake_pkg'
    (pkg / 'fake_pkg').mkdir(parents=True)
    (pkg / 'package.xml').write_text(PACKAGE_XML.format(deps=deps))
    (pkg / 'fake_pkg' / '__init__.py').write_text('')
    (pkg / 'fake_pkg' / 'core.py').write_text(code)
    (pkg / 'setup.py').write_text('from setuptools import setup\n')
    tests = tmp_path / 'tests' / 'fake_pkg'
    tests.mkdir(parents=True)
    (tests / 'test_core.py').write_text(test_code)
    return pkg, tests


CODE = 'import os\nfrom fake_pkg import core\nimport numpy as np\n\ndef f():\n    import torch\n    from rclpy.node import Node\n'


def test_a_synthetic_package_that_declares_its_imports_passes(tmp_path):
    deps = ('<exec_depend>python3-numpy</exec_depend><exec_depend>python3-torch</exec_depend>'
            '<exec_depend>rclpy</exec_depend><test_depend>python3-pytest</test_depend>')
    assert check_package(*make_package(tmp_path, deps, CODE)) == []


def test_an_undeclared_import_fails(tmp_path):
    # torch is imported lazily, inside a function, and not declared; pytest only by the tests.
    deps = '<exec_depend>python3-numpy</exec_depend><exec_depend>rclpy</exec_depend>'
    assert check_package(*make_package(tmp_path, deps, CODE)) == [
        'fake_pkg: imports need <exec_depend>python3-torch</exec_depend>',
        'fake_pkg: tests/fake_pkg imports need <test_depend>python3-pytest</test_depend>']


def test_a_stale_declaration_and_an_unknown_module_fail(tmp_path):
    deps = ('<exec_depend>python3-numpy</exec_depend><exec_depend>python3-torch</exec_depend>'
            '<exec_depend>rclpy</exec_depend><exec_depend>python3-opencv</exec_depend>'
            '<test_depend>python3-pytest</test_depend>')
    assert check_package(*make_package(tmp_path, deps, CODE)) == [
        'fake_pkg: declares python3-opencv, which neither it nor its tests import']
    with pytest.raises(LookupError, match="'left_pad'"):
        check_package(*make_package(tmp_path / 'b', deps, CODE + 'import left_pad\n'))
