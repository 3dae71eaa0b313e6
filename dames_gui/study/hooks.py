"""The Study window's hooks into the main window (a menu entry) and the data editor
("vary in a study" on a field's context menu): kept here, so those files change by a
few lines."""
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
    act = menu.addAction(f"Vary {path} in a study")
    act.triggered.connect(lambda: emit(path, float(value)))
    page.vary_action = act
    return menu


def attach_study(window, menu) -> None:
    """The "Design study" entry of ``menu`` and the data editor's "vary in a study"."""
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
    window.data_editor.vary_requested.connect(
        lambda path, value: study_window().add_parameter(path, value))
