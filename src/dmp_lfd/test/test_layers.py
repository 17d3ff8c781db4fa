"""The packages import one way: dmp_core <- dmp_lfd <- sim_bridge, and only dmp_lfd.ros is ROS.

Every module of the ``dmp_lfd`` and ``dmp_core`` source trees (found from the imported packages,
links followed to the real source directory; no hand-kept module list) is parsed with ``ast``,
and every ``import`` and ``from ... import`` in it is checked, at module level or inside a
function, and ``importlib.import_module``/``__import__`` calls with a literal name:

* only modules under ``dmp_lfd/ros/`` import ``rclpy``, and no other module imports
  ``dmp_lfd.ros`` (which would bring rclpy in through the back door);
* no module of dmp_lfd imports ``sim_bridge`` (it stands above dmp_lfd);
* dmp_core imports neither rclpy nor dmp_lfd nor sim_bridge.

The package manifests say the same: ``sim_bridge`` has ``<exec_depend>dmp_lfd</exec_depend>``
and ``dmp_lfd`` and ``dmp_core`` depend on nothing above them. A failure lists every offending
``module:line imported-name``.
"""

import ast
import os
import xml.etree.ElementTree as ET
from pathlib import Path

import dmp_core
import dmp_lfd

DMP_LFD = Path(os.path.realpath(os.path.dirname(dmp_lfd.__file__)))
DMP_CORE = Path(os.path.realpath(os.path.dirname(dmp_core.__file__)))
SRC = DMP_LFD.parent.parent  # src/: one directory per ROS package
DEPEND_TAGS = (
    "depend",
    "build_depend",
    "build_export_depend",
    "exec_depend",
    "run_depend",
    "test_depend",
)


def _module_name(path: Path, package_dir: Path) -> str:
    parts = list(path.relative_to(package_dir.parent).with_suffix("").parts)
    return ".".join(parts[:-1] if parts[-1] == "__init__" else parts)


def imports_of(source: str, module: str, is_package: bool = False) -> list[tuple[int, str]]:
    """``(line, absolute module name)`` of every import in ``source`` (relative ones resolved
    against ``module``), including those inside functions and literal dynamic imports."""
    found = []
    for node in ast.walk(ast.parse(source)):
        if isinstance(node, ast.Import):
            found += [(node.lineno, alias.name) for alias in node.names]
        elif isinstance(node, ast.ImportFrom):
            if node.level:
                base = module.split(".")
                base = base[: len(base) - node.level + (1 if is_package else 0)]
                name = ".".join(base + ([node.module] if node.module else []))
            else:
                name = node.module
            found.append((node.lineno, name))
            # ``from dmp_lfd import ros`` imports the subpackage dmp_lfd.ros.
            found += [(node.lineno, f"{name}.{alias.name}") for alias in node.names]
        elif (
            isinstance(node, ast.Call)
            and node.args
            and isinstance(node.args[0], ast.Constant)
            and isinstance(node.args[0].value, str)
        ):
            f = node.func
            called = f.attr if isinstance(f, ast.Attribute) else getattr(f, "id", "")
            if called in ("import_module", "__import__"):
                found.append((node.lineno, node.args[0].value))
    return found


def _walk(package_dir: Path) -> dict[str, tuple[Path, list[tuple[int, str]]]]:
    """module name -> (file, imports) of every .py file under ``package_dir``."""
    modules = {}
    for path in sorted(package_dir.rglob("*.py")):
        name = _module_name(path, package_dir)
        modules[name] = (path, imports_of(path.read_text(), name, path.name == "__init__.py"))
    return modules


def _is(name: str, package: str) -> bool:
    return name == package or name.startswith(package + ".")


def _offences(modules, rule) -> list[str]:
    return [
        f"{module}:{line} imports {name}"
        for module, (_, found) in modules.items()
        for line, name in found
        if rule(module, name)
    ]


def test_the_import_finder_sees_every_form_of_import():
    source = (
        "import os, rclpy.node as n\n"
        "from rclpy.action import ActionServer\n"
        "def f():\n"
        "    import sim_bridge.simulation\n"
        "    from . import ros\n"
        "    from ..io.bags import read_task\n"
        "    importlib.import_module('rclpy.executors')\n"
        "    return __import__('dmp_lfd')\n"
    )
    names = [name for _, name in imports_of(source, "dmp_lfd.execution.x")]
    assert names == [
        "os",
        "rclpy.node",
        "rclpy.action",
        "rclpy.action.ActionServer",
        "sim_bridge.simulation",
        "dmp_lfd.execution",
        "dmp_lfd.execution.ros",
        "dmp_lfd.io.bags",
        "dmp_lfd.io.bags.read_task",
        "rclpy.executors",
        "dmp_lfd",
    ]
    assert imports_of("from .conversions import x\n", "dmp_lfd.io", is_package=True)[0] == (
        1,
        "dmp_lfd.io.conversions",
    )


def test_the_walk_finds_the_real_source_trees():
    lfd, core = _walk(DMP_LFD), _walk(DMP_CORE)
    assert DMP_LFD.name == "dmp_lfd" and (DMP_LFD / "__init__.py").is_file()
    # Both layers are there, and the finder sees the node's rclpy import.
    assert "dmp_lfd.execution.control_loop" in lfd and "dmp_lfd.ros.execute_node" in lfd
    assert any(_is(n, "rclpy") for _, n in lfd["dmp_lfd.ros.execute_node"][1])
    assert "dmp_core" in core and len(core) > 5


def test_only_the_ros_layer_imports_rclpy():
    modules = _walk(DMP_LFD)
    bad = _offences(
        modules,
        lambda module, name: (
            not _is(module, "dmp_lfd.ros") and (_is(name, "rclpy") or _is(name, "dmp_lfd.ros"))
        ),
    )
    assert not bad, "outside dmp_lfd/ros/:\n" + "\n".join(bad)


def test_dmp_lfd_never_imports_sim_bridge():
    bad = _offences(_walk(DMP_LFD), lambda module, name: _is(name, "sim_bridge"))
    assert not bad, "\n".join(bad)


def test_dmp_core_imports_nothing_above_it():
    bad = _offences(
        _walk(DMP_CORE),
        lambda module, name: any(_is(name, p) for p in ("rclpy", "dmp_lfd", "sim_bridge")),
    )
    assert not bad, "\n".join(bad)


def _depends(package: str) -> dict[str, list[str]]:
    """tag -> names of ``src/<package>/package.xml``."""
    root = ET.parse(SRC / package / "package.xml").getroot()
    assert root.findtext("name") == package
    return {tag: [e.text.strip() for e in root.iter(tag)] for tag in DEPEND_TAGS}


def test_the_manifests_depend_one_way():
    assert "dmp_lfd" in _depends("sim_bridge")["exec_depend"]
    for package, above in (("dmp_lfd", ("sim_bridge",)), ("dmp_core", ("dmp_lfd", "sim_bridge"))):
        deps = _depends(package)
        bad = [(tag, name) for tag, names in deps.items() for name in names if name in above]
        assert not bad, f"{package}/package.xml depends on {bad}"
