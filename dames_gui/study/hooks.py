"""The Study window's hooks into the main window (a menu entry), the data editor and the
sketch's properties panel ("vary in a study" on a field's context menu): kept here, so
those files change by a few lines."""
from __future__ import annotations

from PySide6.QtGui import QAction
from PySide6.QtWidgets import QMenu


def parameter_path(kind, row: int, col: int) -> str:
    """The study's parameter path of a record field (docs/studies.md): ``characteristic.F``
    or ``elements.N.F`` (N the row, from 1)."""
    attr = kind.attr(col)
    return f"characteristic.{attr}" if kind.key == "char" else f"{kind.key}.{row + 1}.{attr}"


def vary_menu(page, pos, emit) -> QMenu | None:
    """The context menu of a record table's cell: "Vary in a study" for a number
    (``emit(path, value)``); returned (shown unless testing)."""
    from .. import records as rk
    idx = page.view.indexAt(pos)
    if not idx.isValid():
        return None
    value = rk.get_value(page.table_model.doc.model, page.kind, idx.row(), idx.column())
    if isinstance(value, bool) or not isinstance(value, (int, float)):
        return None
    path = parameter_path(page.kind, idx.row(), idx.column())
    menu = QMenu(page.view)
    page.vary_action = _vary_action(menu, path, float(value), emit)
    return menu


def _vary_action(menu, path: str, value: float, emit):
    act = menu.addAction(f"Vary {path} in a study")
    act.triggered.connect(lambda: emit(path, value))
    return act


def field_menu(edit, path: str, emit) -> QMenu:
    """The context menu of a line edit holding a number: its own (cut, copy, paste ...)
    and "Vary PATH in a study" (``emit(path, value)``), unless the text is an expression
    (a study varies numbers); an empty field (a key the file leaves out) is varied from 0."""
    menu = edit.createStandardContextMenu()
    edit.vary_action = None
    text = edit.text().strip()
    try:
        value = float(text) if text else 0.0
    except ValueError:
        return menu
    menu.addSeparator()
    edit.vary_action = _vary_action(menu, path, value, emit)
    return menu


def offer_vary(edit, path: str, emit) -> None:
    """Give a line edit :func:`field_menu` as its context menu (``edit.vary_menu(pos)``
    builds it without showing it, for the tests)."""
    from PySide6.QtCore import Qt
    edit.setContextMenuPolicy(Qt.CustomContextMenu)
    edit.vary_menu = lambda pos=None: field_menu(edit, path, emit)
    edit.customContextMenuRequested.connect(
        lambda pos: edit.vary_menu().exec(edit.mapToGlobal(pos)))


def attach_study(window, menu) -> None:
    """The "Design study" entry of ``menu`` and "vary in a study" of the data editor and
    the sketch's properties panel."""
    def study_window():
        if getattr(window, "study_window", None) is None:
            from .window import StudyWindow
            window.study_window = StudyWindow(window.doc, window.project.open_path)
            window.child_windows.append(window.study_window)
        return window.study_window

    def show():
        w = study_window()
        w.show()
        w.raise_()
    act = QAction("Design s&tudy...", window)
    act.setStatusTip("vary fields of the model in a grid or a Monte Carlo sample, on the "
                     "local Dask cluster")
    act.triggered.connect(show)
    menu.addAction(act)
    window.act_study = act
    window.study_window = None
    for source in (window.data_editor, window.sketch_page.properties):
        source.vary_requested.connect(
            lambda path, value: study_window().add_parameter(path, value))
