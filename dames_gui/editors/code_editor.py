"""The expression editor: the three code sections with line numbers, syntax colours
and the language's errors marked where they are (message on hover).

Typing is committed to the document after a short pause (one undoable command
per section, merged while typing); the document then re-checks the code and the
markers follow its ``code_errors``.
"""
from __future__ import annotations

from PySide6.QtCore import QRect, QSize, Qt, QTimer, Signal
from PySide6.QtGui import QColor, QFontDatabase, QPainter, QTextCharFormat, QTextCursor, QTextFormat
from PySide6.QtWidgets import (QCheckBox, QHBoxLayout, QLabel, QPlainTextEdit, QSplitter,
                               QTabWidget, QTextEdit, QToolTip, QTreeWidget, QTreeWidgetItem,
                               QVBoxLayout, QWidget)

from .. import commands
from dames_core.lang import section_locals
from dames_core.model import SECTION_NAMES
from .highlighter import COMMON_VARIABLES, FUNCTION_ENTRIES, SECTION_VARIABLES, DamesHighlighter

COMMIT_DELAY_MS = 400
ERROR_COLOUR = QColor(200, 0, 0)


class _LineNumberArea(QWidget):
    def __init__(self, editor: "CodeEditor"):
        super().__init__(editor)
        self.editor = editor

    def sizeHint(self):
        return QSize(self.editor.line_number_width(), 0)

    def paintEvent(self, event):
        self.editor.paint_line_numbers(event)


class CodeEditor(QPlainTextEdit):
    """A plain text editor with a line-number gutter and error markers."""

    def __init__(self, parent=None):
        super().__init__(parent)
        self.setFont(QFontDatabase.systemFont(QFontDatabase.FixedFont))
        self.setLineWrapMode(QPlainTextEdit.NoWrap)
        self.errors: list = []     # objects with line, column (1-based), message
        self.highlighter = DamesHighlighter(self.document())
        self.gutter = _LineNumberArea(self)
        self.blockCountChanged.connect(self._update_margin)
        self.updateRequest.connect(self._update_gutter)
        self._update_margin()

    # -- gutter --------------------------------------------------------------------
    def line_number_width(self) -> int:
        digits = len(str(max(1, self.blockCount())))
        return 14 + self.fontMetrics().horizontalAdvance("9") * max(2, digits)

    def _update_margin(self, *_):
        self.setViewportMargins(self.line_number_width(), 0, 0, 0)

    def _update_gutter(self, rect, dy):
        if dy:
            self.gutter.scroll(0, dy)
        else:
            self.gutter.update(0, rect.y(), self.gutter.width(), rect.height())

    def resizeEvent(self, event):
        super().resizeEvent(event)
        cr = self.contentsRect()
        self.gutter.setGeometry(QRect(cr.left(), cr.top(), self.line_number_width(),
                                      cr.height()))

    def paint_line_numbers(self, event):
        painter = QPainter(self.gutter)
        painter.fillRect(event.rect(), QColor(240, 240, 240))
        bad = {e.line for e in self.errors if e.line}
        block = self.firstVisibleBlock()
        top = round(self.blockBoundingGeometry(block).translated(self.contentOffset()).top())
        height = self.fontMetrics().height()
        while block.isValid() and top <= event.rect().bottom():
            number = block.blockNumber() + 1
            if block.isVisible():
                if number in bad:
                    painter.setBrush(ERROR_COLOUR)
                    painter.setPen(Qt.NoPen)
                    painter.drawEllipse(3, top + height // 2 - 3, 6, 6)
                painter.setPen(ERROR_COLOUR if number in bad else QColor(120, 120, 120))
                painter.drawText(0, top, self.gutter.width() - 4, height, Qt.AlignRight,
                                 str(number))
            top += round(self.blockBoundingRect(block).height())
            block = block.next()

    # -- errors --------------------------------------------------------------------
    def set_errors(self, errors) -> None:
        """Mark each error's line and, from its column, the word it is about."""
        self.errors = list(errors)
        marks = []
        for err in self.errors:
            if not err.line:
                continue
            block = self.document().findBlockByNumber(err.line - 1)
            if not block.isValid():
                continue
            line_sel = QTextEdit.ExtraSelection()
            line_sel.format.setBackground(QColor(255, 235, 235))
            line_sel.format.setProperty(QTextFormat.FullWidthSelection, True)
            line_sel.cursor = QTextCursor(block)
            marks.append(line_sel)
            word = QTextEdit.ExtraSelection()
            word.format.setUnderlineStyle(QTextCharFormat.WaveUnderline)
            word.format.setUnderlineColor(ERROR_COLOUR)
            cur = QTextCursor(block)
            col = max(0, min((err.column or 1) - 1, max(0, block.length() - 2)))
            cur.setPosition(block.position() + col)   # not col moves: slow on a long line
            cur.movePosition(QTextCursor.EndOfWord, QTextCursor.KeepAnchor)
            if not cur.hasSelection():
                cur.movePosition(QTextCursor.Right, QTextCursor.KeepAnchor)
            word.cursor = cur
            marks.append(word)
        self.setExtraSelections(marks)
        self.gutter.update()

    def errors_at_line(self, line: int) -> list:
        return [e for e in self.errors if e.line == line]

    def go_to(self, line: int, column: int | None = None) -> None:
        block = self.document().findBlockByNumber(max(0, line - 1))
        cur = QTextCursor(block)
        if column:
            cur.movePosition(QTextCursor.Right, QTextCursor.MoveAnchor,
                             min(column - 1, max(0, block.length() - 1)))
        self.setTextCursor(cur)
        self.setFocus()

    def event(self, e):
        if e.type() == e.Type.ToolTip:
            pos = e.pos() - QRect(0, 0, self.line_number_width(), 0).topRight()
            line = self.cursorForPosition(pos).blockNumber() + 1
            found = self.errors_at_line(line)
            if found:
                QToolTip.showText(e.globalPos(), "\n".join(_describe(x) for x in found), self)
            else:
                QToolTip.hideText()
            return True
        return super().event(e)


def _describe(err) -> str:
    col = f", col {err.column}" if err.column else ""
    return f"line {err.line}{col}: {err.message}"


class ExpressionEditor(QWidget):
    """The three sections, the 'derive the derivatives' switch and the variables list."""

    committed = Signal(str)   # a section's text went into the document

    def __init__(self, doc, parent=None):
        super().__init__(parent)
        self.doc = doc
        self.derive = QCheckBox("Derive the derivatives automatically "
                                "(ptc, pttc, dptc, dpttc, psc, dpsc from tc and sc)")
        self.derive.toggled.connect(self._derive_toggled)
        self.tabs = QTabWidget()
        self.editors: dict[str, CodeEditor] = {}
        self._timers: dict[str, QTimer] = {}
        for name in SECTION_NAMES:
            ed = CodeEditor()
            self.editors[name] = ed
            self.tabs.addTab(ed, f"#{name}")
            timer = QTimer(self, singleShot=True, interval=COMMIT_DELAY_MS)
            timer.timeout.connect(lambda n=name: self.commit(n))
            self._timers[name] = timer
            ed.textChanged.connect(timer.start)
        self.variables = QTreeWidget()
        self.variables.setHeaderLabels(["variable", "meaning"])
        self.variables.setRootIsDecorated(False)
        self.tabs.currentChanged.connect(self._show_variables)

        side = QWidget()
        sl = QVBoxLayout(side)
        sl.setContentsMargins(0, 0, 0, 0)
        sl.addWidget(QLabel("Variables, local variables and functions this section may use:"))
        sl.addWidget(self.variables)
        split = QSplitter()
        split.addWidget(self.tabs)
        split.addWidget(side)
        split.setStretchFactor(0, 3)
        split.setStretchFactor(1, 1)
        top = QHBoxLayout()
        top.addWidget(self.derive)
        top.addStretch()
        layout = QVBoxLayout(self)
        layout.addLayout(top)
        layout.addWidget(split)

        doc.reset.connect(self.load)
        doc.changed.connect(self._on_changed)
        doc.problems_changed.connect(self.show_errors)
        self.load()

    # -- document -> editors ---------------------------------------------------------
    def load(self) -> None:
        derived = self.doc.model.mechanism is not None   # built from a description
        for name, ed in self.editors.items():
            self._set_text(name, self.doc.model.code.get(name))
            ed.setReadOnly(derived)
        self.derive.blockSignals(True)
        self.derive.setChecked(bool(self.doc.model.settings.derive))
        self.derive.blockSignals(False)
        self.show_errors()

    def _set_text(self, name: str, text: str) -> None:
        ed = self.editors[name]
        if ed.toPlainText() == text:
            return
        cursor_pos = ed.textCursor().position()
        ed.blockSignals(True)
        ed.setPlainText(text)
        ed.blockSignals(False)
        cur = ed.textCursor()
        cur.setPosition(min(cursor_pos, len(text)))
        ed.setTextCursor(cur)

    def _on_changed(self, key: str, _row: int):
        if key == "code":   # an undo or redo of a code edit
            for name in self.editors:
                if self._timers[name].isActive():
                    continue
                self._set_text(name, self.doc.model.code.get(name))
        elif key in ("settings", "mechanism"):
            self.load()

    def show_errors(self) -> None:
        for i, (name, ed) in enumerate(self.editors.items()):
            errs = [e for e in self.doc.code_errors
                    if (e.section or "").lstrip("#") == name]
            ed.set_errors(errs)
            ed.highlighter.set_locals(section_locals(ed.toPlainText(), name))
            self.tabs.setTabText(i, f"#{name}" + (f"  ({len(errs)} error"
                                                 f"{'s' if len(errs) > 1 else ''})"
                                                 if errs else ""))
        self._show_variables(self.tabs.currentIndex())   # the local names may have changed

    # -- editors -> document ---------------------------------------------------------
    def commit(self, name: str) -> None:
        self._timers[name].stop()
        text = self.editors[name].toPlainText()
        if text != self.doc.model.code.get(name):
            self.doc.push(commands.SetCode(self.doc, name, text))
            self.committed.emit(name)

    def commit_all(self) -> None:
        """Before save or run: what is typed counts, even within the pause."""
        for name in self.editors:
            self.commit(name)

    def _derive_toggled(self, on: bool):
        self.doc.push(commands.SetAttribute(self.doc, "settings", "derive", bool(on)))

    def _show_variables(self, index: int):
        """The current section's variables, its local variables (from its text as it
        stands) and the functions."""
        name = SECTION_NAMES[index] if 0 <= index < len(SECTION_NAMES) else SECTION_NAMES[0]
        self.variables.clear()
        own = tuple((local, f"local variable, first assigned at line {line}")
                    for local, line in section_locals(self.editors[name].toPlainText(),
                                                      name).items())
        for var, meaning in SECTION_VARIABLES[name] + own + COMMON_VARIABLES + \
                FUNCTION_ENTRIES:
            item = QTreeWidgetItem([var, meaning])
            item.setToolTip(1, meaning)
            self.variables.addTopLevelItem(item)
        self.variables.resizeColumnToContents(0)

    def show_section(self, name: str, line: int | None = None, column: int | None = None):
        name = name.lstrip("#")
        self.tabs.setCurrentIndex(list(self.editors).index(name))
        if line:
            self.editors[name].go_to(line, column)

    def shutdown(self) -> None:
        for t in self._timers.values():
            t.stop()
