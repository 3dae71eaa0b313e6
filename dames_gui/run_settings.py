"""Analysis > Run settings: the project's run settings (``dames_core.model.Settings``) as a form.

One field a setting, made from the settings' own schema (kind and meaning), so a new
setting of the core shows here without a change.  A text setting with a fixed set of
values is a list of those values, read from where the core checks them.  Every change
is one undoable edit of the document (``commands.SetAttribute``), applied at once: the
next run uses it.
"""
from __future__ import annotations

import math

from PySide6.QtWidgets import (QCheckBox, QComboBox, QDialog, QDialogButtonBox, QFormLayout,
                               QLabel, QLineEdit, QSpinBox, QVBoxLayout)

from dames_core import integrators
from dames_core.analyses import equilibrium, forward
from dames_core.model import BOOL, INT, OBJECT, REAL, Settings

from .commands import SetAttribute

#: the text settings whose values are a fixed list: the core's own lists
CHOICES = {
    "units": ("SI", "IPS"),
    "integrator": integrators.INTEGRATORS,
    "method": integrators.ADAPTIVE_METHODS,
    "formulation": forward.FORMULATIONS,
    "equilibrium_derivatives": equilibrium.DERIVATIVES,
}
#: the settings other pages edit (units: the results window, derive: the code editor)
#: are here too; the window layout is not a run setting
HIDDEN = ("gui",)
LABELS = {"modes": "natural frequencies (modes)", "quasi_static_ratio": "quasi-static ratio",
          "output_every": "keep every N-th output step"}


class RunSettingsDialog(QDialog):
    def __init__(self, doc, parent=None):
        super().__init__(parent)
        self.setWindowTitle("Run settings")
        self.doc = doc
        self.editors: dict = {}
        form = QFormLayout()
        for a in Settings.ATTRIBUTES:
            if a.attr in HIDDEN or a.kind == OBJECT:
                continue
            w = self._editor(a)
            w.setToolTip(a.meaning)
            label = QLabel(LABELS.get(a.attr, a.attr.replace("_", " ")))
            label.setToolTip(a.meaning)
            form.addRow(label, w)
            self.editors[a.attr] = w
        self.error = QLabel()
        self.error.setStyleSheet("color: #b00020")
        self.error.setWordWrap(True)
        buttons = QDialogButtonBox(QDialogButtonBox.Close)
        buttons.rejected.connect(self.close)
        layout = QVBoxLayout(self)
        layout.addLayout(form)
        layout.addWidget(self.error)
        layout.addWidget(buttons)
        self.show_values()
        doc.changed.connect(lambda key, _row: key == "settings" and self.show_values())
        doc.reset.connect(self.show_values)

    # -- one editor a kind ---------------------------------------------------------------
    def _editor(self, a):
        name = a.attr
        if a.kind == BOOL:
            w = QCheckBox()
            w.toggled.connect(lambda on, n=name: self.set(n, bool(on)))
        elif a.kind == INT:
            w = QSpinBox(minimum=0, maximum=10**6)
            w.valueChanged.connect(lambda v, n=name: self.set(n, int(v)))
        elif name in CHOICES:
            w = QComboBox()
            w.addItems(list(CHOICES[name]))
            w.currentTextChanged.connect(lambda t, n=name: self.set(n, t))
        elif a.kind == REAL:
            w = QLineEdit()
            w.editingFinished.connect(lambda n=name, e=w: self.set_real(n, e.text()))
        else:
            w = QLineEdit()
            w.editingFinished.connect(lambda n=name, e=w: self.set(n, e.text().strip()))
        return w

    def show_values(self) -> None:
        """The editors show the document's settings (after an edit, undo or a new model)."""
        s = self.doc.model.settings
        for name, w in self.editors.items():
            v = getattr(s, name)
            w.blockSignals(True)
            if isinstance(w, QCheckBox):
                w.setChecked(bool(v))
            elif isinstance(w, QSpinBox):
                w.setValue(int(v))
            elif isinstance(w, QComboBox):
                if w.findText(str(v)) < 0:      # a value the list lacks (an old project)
                    w.addItem(str(v))
                w.setCurrentText(str(v))
            else:
                w.setText(repr(v) if isinstance(v, float) else str(v))
            w.blockSignals(False)

    def set(self, name: str, value) -> None:
        self.error.clear()
        if value != getattr(self.doc.model.settings, name):
            self.doc.push(SetAttribute(self.doc, "settings", name, value))

    def set_real(self, name: str, text: str) -> None:
        try:
            value = float(text)
            if not math.isfinite(value):
                raise ValueError
        except ValueError:
            self.error.setText(f"{name}: '{text}' is not a finite number; the setting "
                               f"stays {getattr(self.doc.model.settings, name)!r}")
            self.show_values()
            return
        self.set(name, value)


def show_run_settings(window) -> RunSettingsDialog:
    """The window's one Run settings dialog (made on first use), brought forward."""
    d = getattr(window, "_run_settings", None)
    if d is None:
        d = window._run_settings = RunSettingsDialog(window.doc, window)
    d.show()
    d.raise_()
    d.activateWindow()
    return d
