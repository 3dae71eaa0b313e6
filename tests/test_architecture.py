"""The headless core never imports Qt, pyqtgraph or the GUI (import-linter contract);
no test module imports another."""
import ast
import subprocess
import sys

from conftest import ROOT


def test_core_does_not_import_qt():
    proc = subprocess.run(["lint-imports", "--config", str(ROOT / "pyproject.toml")],
                          cwd=ROOT, capture_output=True, text=True)
    assert proc.returncode == 0, proc.stdout + proc.stderr


def test_core_imports_without_qt_in_a_fresh_interpreter():
    code = ("import sys, dames_core, dames_core.api, dames_core.cli;"
            "bad=[m for m in sys.modules if m.split('.')[0] in "
            "('PySide6','pyqtgraph','dames_gui','superqt')];"
            "print(bad); sys.exit(1 if bad else 0)")
    proc = subprocess.run([sys.executable, "-c", code], cwd=ROOT, capture_output=True, text=True)
    assert proc.returncode == 0, proc.stdout + proc.stderr


def _test_modules_imported(tree):
    """The test modules (test_*) an ast imports, at any depth (also inside functions)."""
    for node in ast.walk(tree):
        if isinstance(node, ast.Import):
            names = [a.name for a in node.names]
        elif isinstance(node, ast.ImportFrom):
            names = [node.module] if node.module else [a.name for a in node.names]
        else:
            continue
        yield from (name for name in names if name.split(".")[0].startswith("test_"))


def test_the_import_check_sees_imports_of_test_modules():
    tree = ast.parse("import os, test_a\nfrom test_b import x\nfrom . import test_c\n"
                     "def f():\n    from test_d.e import y\n    import tests_f, attest_g\n")
    assert list(_test_modules_imported(tree)) == ["test_a", "test_b", "test_c", "test_d.e"]


def test_no_test_module_imports_another():
    """Shared builders and assertions live in helper modules (tests/models.py,
    tests/checks.py, tests/gui_support.py, conftest.py), never in a test module; the
    helpers do not import test modules either."""
    bad = []
    for path in sorted((ROOT / "tests").glob("*.py")):
        tree = ast.parse(path.read_text(encoding="utf-8"), filename=str(path))
        bad += [f"{path.name} imports {name}" for name in _test_modules_imported(tree)]
    assert not bad, "\n".join(bad)
