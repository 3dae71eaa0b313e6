"""The headless core never imports Qt, pyqtgraph or the GUI (import-linter contract)."""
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
