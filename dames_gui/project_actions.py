"""File menu behaviour: new, open, save, decks, examples, recent files, print and
crash recovery.  Every failure becomes a message that says what and where."""
from __future__ import annotations

from importlib.resources import files
from pathlib import Path

from PySide6.QtCore import QSettings, Qt
from PySide6.QtGui import QPainter
from PySide6.QtWidgets import QFileDialog, QMessageBox

from dames_core.errors import DamesError
from dames_core.model import Model

from . import messages
from .document import discard_recovery, pending_recoveries

#: the shipped examples: package data of dames_core (``dames_core/examples`` is a link to
#: the top-level ``examples/`` the README's commands use; a wheel holds copies); an
#: installed package is a folder, so this is a plain path
EXAMPLES = Path(str(files("dames_core") / "examples"))
PROJECT_FILTER = ("DAMES projects (*.dames);;Mechanism files (*.toml);;Decks (*.dat);;"
                  "All files (*)")
DECK_FILTER = "Decks (*.dat);;All files (*)"
MECHANISM_FILTER = "Mechanism files (*.toml);;All files (*)"
MAX_RECENT = 10
RECENT_KEY = "recentFiles"


def shipped_examples() -> list[Path]:
    """The *.dames, *.dat and *.toml files shipped in the dames_core package."""
    return sorted(list(EXAMPLES.glob("*.dames")) + list(EXAMPLES.glob("*.dat"))
                  + list(EXAMPLES.glob("*.toml")))


def mechanism_templates() -> dict:
    """Template name -> its mechanism file (the core's list; none in a core without)."""
    try:
        from dames_core.mechanism.templates import templates
    except ImportError:
        return {}
    return dict(templates())


def recent_files() -> list[str]:
    value = QSettings().value(RECENT_KEY, [])
    if isinstance(value, str):   # one entry comes back as a plain string from ini files
        value = [value]
    return [v for v in (value or []) if v]


def remember(path) -> None:
    items = [str(Path(path).resolve())]
    items += [p for p in recent_files() if p != items[0]]
    QSettings().setValue(RECENT_KEY, items[:MAX_RECENT])


class ProjectActions:
    def __init__(self, window):
        self.window = window

    @property
    def doc(self):
        return self.window.doc

    # -- asking ----------------------------------------------------------------------
    def maybe_keep_changes(self) -> bool:
        """True when it is fine to drop the current model (saved, or the user agreed)."""
        self.window.code_editor.commit_all()
        if not self.doc.dirty:
            return True
        answer = messages.ask(self.window, "Unsaved changes",
                              f"{self.doc.name} has unsaved changes. Save them first?",
                              QMessageBox.Save | QMessageBox.Discard | QMessageBox.Cancel,
                              QMessageBox.Save)
        if answer == QMessageBox.Save:
            return self.save()
        return answer == QMessageBox.Discard

    # -- files -----------------------------------------------------------------------
    def new(self):
        if self.maybe_keep_changes():
            self.doc.remove_recovery()
            self.doc.set_model(Model(), None)

    def open_path(self, path, ask: bool = True) -> bool:
        if ask and not self.maybe_keep_changes():
            return False
        self.doc.remove_recovery()
        if not self._attempt("Cannot open the file", lambda: self.doc.open(path)):
            return False
        remember(path)
        self.window.notify(f"opened {Path(path).name}")
        return True

    def open_dialog(self):
        path, _ = QFileDialog.getOpenFileName(self.window, "Open a project or a deck",
                                              self._folder(), PROJECT_FILTER)
        if path:
            self.open_path(path)

    def import_dialog(self):
        path, _ = QFileDialog.getOpenFileName(self.window, "Import a deck", self._folder(),
                                              DECK_FILTER)
        if path:
            self.open_path(path)

    def save(self) -> bool:
        if self.doc.path is None:
            return self.save_as()
        return self.save_to(self.doc.path)

    def save_as(self) -> bool:
        source = self.doc.model.source
        start = str(self.doc.path or (Path(source).with_suffix(".dames") if source else
                                      Path(self._folder()) / "untitled.dames"))
        path, _ = QFileDialog.getSaveFileName(self.window, "Save the project", start,
                                              "DAMES projects (*.dames)")
        return bool(path) and self.save_to(Path(path))

    def save_to(self, path: Path) -> bool:
        self.window.code_editor.commit_all()
        sketch = self.window.sketch_page.sketch
        if sketch.is_mechanism and sketch.build_error is not None:
            # (a project stores a mechanism as the model built from it: an unbuilt
            # sketch would be saved as an empty model, its drawing lost)
            messages.show_error(self.window, "Cannot save the project", DamesError(
                f"the sketch does not build yet ({sketch.status.text}): fix what the "
                f"sketch lists, or keep the drawing with File > Export mechanism file"))
            return False
        if not self._attempt("Cannot save the project", lambda: self.doc.save(path)):
            return False
        remember(self.doc.path)
        self.window.notify(f"saved {self.doc.path.name}")
        return True

    def export_dialog(self):
        start = str((self.doc.path or Path(self._folder()) / "untitled").with_suffix(".dat"))
        path, _ = QFileDialog.getSaveFileName(self.window, "Export a deck", start, DECK_FILTER)
        if path:
            self.export_to(path)

    def export_to(self, path) -> bool:
        self.window.code_editor.commit_all()
        return self._attempt("Cannot export the deck", lambda: self.doc.export_deck(path))

    def new_from_template(self, path) -> bool:
        """A new, untitled mechanism drawn as the template file ``path`` is: saving it
        asks for a name (the template is not overwritten)."""
        if not self.open_path(path):
            return False
        self.doc.model.source = None
        self.doc.state_changed.emit()
        self.window.notify(f"new mechanism from the template {Path(path).stem}")
        return True

    def export_mechanism_dialog(self):
        start = str((self.doc.path or Path(self._folder()) / "untitled").with_suffix(".toml"))
        path, _ = QFileDialog.getSaveFileName(self.window, "Export the mechanism file", start,
                                              MECHANISM_FILTER)
        if path:
            self.export_mechanism_to(path)

    def export_mechanism_to(self, path) -> bool:
        """Write the sketch's description as a mechanism file (TOML)."""
        data = self.window.sketch_page.sketch.data
        if data is None:
            messages.show_error(self.window, "Cannot export the mechanism file", DamesError(
                "this model is records (a deck or a detached mechanism), not a mechanism "
                "description: export it as a deck"))
            return False

        def write():
            from dames_core.mechanism.write import to_toml
            Path(path).write_text(to_toml(data), encoding="utf-8")
        if not self._attempt("Cannot export the mechanism file", write):
            return False
        self.window.notify(f"exported {Path(path).name}")
        return True

    def _attempt(self, title: str, action) -> bool:
        """Run a file action; a failure is a message that says what and where."""
        try:
            action()
        except (DamesError, OSError, ValueError) as exc:
            messages.show_error(self.window, title, exc)
            return False
        return True

    def _folder(self) -> str:
        recent = recent_files()
        return str(Path(recent[0]).parent) if recent else str(Path.home())

    # -- menus -----------------------------------------------------------------------
    def fill_examples(self, menu):
        menu.clear()
        examples = shipped_examples()
        for path in examples:
            menu.addAction(path.name, lambda p=path: self.open_path(p))
        if not examples:
            menu.addAction("(no examples installed)").setEnabled(False)

    def fill_templates(self, menu):
        menu.clear()
        for name, path in mechanism_templates().items():
            menu.addAction(name, lambda p=path: self.new_from_template(p))
        if menu.isEmpty():
            menu.addAction("(no templates installed)").setEnabled(False)

    def fill_recent(self, menu):
        menu.clear()
        for path in recent_files():
            menu.addAction(path, lambda p=path: self.open_path(p))
        if menu.isEmpty():
            menu.addAction("(none yet)").setEnabled(False)

    # -- print -----------------------------------------------------------------------
    def print_picture(self):
        from PySide6.QtPrintSupport import QPrintDialog, QPrinter
        printer = QPrinter(QPrinter.HighResolution)
        dialog = QPrintDialog(printer, self.window)
        if dialog.exec() == QPrintDialog.Accepted:
            self.render_picture(printer)

    def render_picture(self, device) -> None:
        """The mechanism picture, scaled to the page, with the project's name above."""
        picture = self.window.data_editor.picture
        painter = QPainter(device)
        page = painter.viewport()
        title = f"{self.doc.name} - {self.doc.model.title}".strip(" -")
        painter.drawText(page.adjusted(0, 0, 0, -page.height() * 0.95), Qt.AlignLeft, title)
        size = picture.size()
        size.scale(page.width(), int(page.height() * 0.9), Qt.KeepAspectRatio)
        painter.setViewport(page.x(), page.y() + int(page.height() * 0.06), size.width(),
                            size.height())
        painter.setWindow(picture.rect())
        picture.render(painter)
        painter.end()

    # -- crash recovery ----------------------------------------------------------------
    def offer_recovery(self) -> bool:
        """Offer back each recovery copy a crashed session left; True if one was loaded."""
        for path, original in pending_recoveries():
            name = Path(original).name if original else "an untitled model"
            answer = messages.ask(
                self.window, "Recover unsaved changes",
                f"DAMES did not end normally last time. Unsaved changes to {name} were "
                f"kept ({path.name}). Recover them?",
                QMessageBox.Yes | QMessageBox.No, QMessageBox.Yes)
            if answer != QMessageBox.Yes:
                discard_recovery(path)
                continue
            if self._attempt("Cannot recover the changes",
                             lambda: self.doc.recover_from(path, original)):
                return True
        return False
