"""The tree's habits that ruff does not check: no function over 80 lines outside numba kernels.

Numba kernels (decorated with ``jit``) stay in one piece: a call between kernels costs time in the
500 Hz loop. Lines count from the ``def`` (or its first decorator) to the last line, docstring
included. Every Python file that git tracks under src/, bench/, scripts/ and tests/ is read.
"""

import ast
import pathlib
import subprocess

ROOT = pathlib.Path(__file__).resolve().parents[1]
MAX_LINES = 80


def _python_files():
    listed = subprocess.run(
        ["git", "ls-files", "src", "bench", "scripts", "tests"],
        cwd=ROOT,
        capture_output=True,
        text=True,
        check=True,
    ).stdout.split()
    return [ROOT / f for f in listed if f.endswith(".py")]


def _is_kernel(node) -> bool:
    for decorator in node.decorator_list:
        target = decorator.func if isinstance(decorator, ast.Call) else decorator
        name = target.attr if isinstance(target, ast.Attribute) else getattr(target, "id", "")
        if name in ("jit", "njit"):
            return True
    return False


def _long_functions(path: pathlib.Path):
    tree = ast.parse(path.read_text(), filename=str(path))
    for node in ast.walk(tree):
        if isinstance(node, (ast.FunctionDef, ast.AsyncFunctionDef)) and not _is_kernel(node):
            start = min([node.lineno] + [d.lineno for d in node.decorator_list])
            if node.end_lineno - start + 1 > MAX_LINES:
                name = path.relative_to(ROOT) if path.is_relative_to(ROOT) else path.name
                yield f"{name}:{node.lineno} {node.name} ({node.end_lineno - start + 1} lines)"


def test_the_tree_is_read():
    files = _python_files()
    assert len(files) > 100
    assert ROOT / "src/dmp_lfd/dmp_lfd/execution/control_loop.py" in files


def test_no_function_over_80_lines_outside_numba_kernels():
    long = [entry for path in _python_files() for entry in _long_functions(path)]
    assert long == []


def test_a_long_function_is_found(tmp_path):
    body = "\n".join(f"    x{i} = {i}" for i in range(MAX_LINES))
    path = tmp_path / "probe.py"
    path.write_text(f"def probe():\n{body}\n\n\n@jit\ndef kernel():\n{body}\n")
    assert [e.split()[1] for e in _long_functions(path)] == ["probe"]
