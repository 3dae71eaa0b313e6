"""Printing a chart, a drawing or a table through QtPrintSupport, with a title block.

Every page starts with a framed title block naming the project, the analysis and
the date; below it a chart or drawing is scaled to fit (rendered as vectors: a
pyqtgraph view paints its scene straight onto the printer), or a table is laid out
over as many pages as its rows need.  ``print_with_preview`` opens the standard
preview dialog; ``print_to_pdf`` writes the same pages to a PDF file.
"""
from __future__ import annotations

import datetime as _dt
from dataclasses import dataclass, field

import numpy as np
from PySide6.QtCore import QMarginsF, QPoint, QPointF, QRectF, Qt
from PySide6.QtGui import QFont, QFontMetricsF, QPageLayout, QPageSize, QPainter, QPen
from PySide6.QtPrintSupport import QPrinter, QPrintPreviewDialog
from PySide6.QtWidgets import QGraphicsView


@dataclass
class PrintJob:
    """What to print: the title block's lines, then a widget or a table."""

    project: str
    analysis: str
    subject: str = ""                     # the presentation, e.g. 'Coordinates: positions'
    widget: object = None                 # a chart or drawing
    headers: list = field(default_factory=list)
    columns: list = field(default_factory=list)
    when: _dt.datetime | None = None

    def title_lines(self) -> list[str]:
        when = (self.when or _dt.datetime.now()).strftime("%Y-%m-%d %H:%M")
        lines = [f"DAMES - {self.project}", f"{self.analysis}    {when}"]
        if self.subject:
            lines.append(self.subject)
        return lines


def make_printer(pdf_path=None) -> QPrinter:
    # screen resolution: a pyqtgraph scene then paints with its screen metrics (fonts,
    # pens), still as vectors; at printer resolution its pixel-sized text would blow up
    printer = QPrinter(QPrinter.PrinterMode.ScreenResolution)
    printer.setPageLayout(QPageLayout(QPageSize(QPageSize.PageSizeId.A4),
                                      QPageLayout.Orientation.Landscape,
                                      QMarginsF(12, 12, 12, 12), QPageLayout.Unit.Millimeter))
    if pdf_path is not None:
        printer.setOutputFormat(QPrinter.OutputFormat.PdfFormat)
        printer.setOutputFileName(str(pdf_path))
    return printer


def print_job(printer: QPrinter, job: PrintJob) -> int:
    """Paint the job's pages on the printer; returns the number of pages."""
    painter = QPainter()
    if not painter.begin(printer):
        raise OSError(f"cannot print to {printer.outputFileName() or printer.printerName()}")
    try:
        page = QRectF(printer.pageLayout().paintRectPixels(printer.resolution()))
        page.moveTo(0, 0)
        if job.widget is not None:
            body = _title_block(painter, page, job.title_lines(), printer.resolution())
            _paint_widget(painter, body, job.widget)
            return 1
        return _paint_table(printer, painter, page, job)
    finally:
        painter.end()


def print_to_pdf(path, job: PrintJob) -> int:
    return print_job(make_printer(path), job)


def print_with_preview(parent, job: PrintJob) -> QPrintPreviewDialog:
    """The print preview dialog (shown, not run modally: the caller may exec it)."""
    printer = make_printer()
    dialog = QPrintPreviewDialog(printer, parent)
    dialog.printer_ref = printer   # the dialog does not own it: keep it alive as long
    dialog.paintRequested.connect(lambda p: print_job(p, job))
    return dialog


# -- the parts of a page ----------------------------------------------------------------
def _points(resolution: int, pt: float) -> float:
    return pt * resolution / 72.0


def _title_block(painter: QPainter, page: QRectF, lines, resolution) -> QRectF:
    """Draw the framed title block at the top of the page; return the rest of the page."""
    big, small = QFont("Sans Serif"), QFont("Sans Serif")
    big.setPixelSize(int(_points(resolution, 14)))
    small.setPixelSize(int(_points(resolution, 10)))
    pad = _points(resolution, 6)
    heights = [QFontMetricsF(big if i == 0 else small).height() for i in range(len(lines))]
    box = QRectF(page.left(), page.top(), page.width(), sum(heights) + 2 * pad)
    painter.setPen(QPen(Qt.black, max(1.0, _points(resolution, 0.8))))
    painter.drawRect(box)
    y = box.top() + pad
    for i, (text, h) in enumerate(zip(lines, heights)):
        painter.setFont(big if i == 0 else small)
        painter.drawText(QRectF(box.left() + pad, y, box.width() - 2 * pad, h),
                         Qt.AlignLeft | Qt.AlignVCenter, text)
        y += h
    gap = _points(resolution, 8)
    return QRectF(page.left(), box.bottom() + gap, page.width(),
                  page.bottom() - box.bottom() - gap)


def picture_of(widget):
    """What of ``widget`` is printed and exported: a page with controls around its
    drawing (the Structure page) offers it as ``picture()``; any other widget is its
    own picture."""
    picture = getattr(widget, "picture", None)
    return picture() if callable(picture) else widget


def _paint_widget(painter: QPainter, rect: QRectF, widget) -> None:
    """Scale the widget (its picture) into rect, keeping its aspect ratio."""
    widget = picture_of(widget)
    w, h = max(widget.width(), 1), max(widget.height(), 1)
    s = min(rect.width() / w, rect.height() / h)
    target = QRectF(rect.left(), rect.top(), w * s, h * s)
    if isinstance(widget, QGraphicsView):
        widget.render(painter, target, widget.viewport().rect())
        return
    painter.save()
    painter.translate(target.topLeft())
    painter.scale(s, s)
    widget.render(painter, QPoint(0, 0))
    painter.restore()


def _paint_table(printer, painter, page: QRectF, job: PrintJob) -> int:
    """The table over as many pages as needed, the header row repeated on each."""
    res = printer.resolution()
    font = QFont("Monospace")
    font.setStyleHint(QFont.StyleHint.TypeWriter)
    font.setPixelSize(int(_points(res, 8)))
    fm = QFontMetricsF(font)
    row_h = fm.height() * 1.25
    ncol = len(job.headers)
    col_w = page.width() / max(ncol, 1)
    nrows = len(job.columns[0]) if job.columns else 0
    pages, start = 0, 0
    while True:
        if pages:
            printer.newPage()
        body = _title_block(painter, page, job.title_lines(), res)
        painter.setFont(font)
        per_page = max(int(body.height() // row_h) - 1, 1)
        y = body.top()
        for c, text in enumerate(job.headers):
            painter.drawText(QRectF(body.left() + c * col_w, y, col_w, row_h),
                             Qt.AlignLeft | Qt.AlignVCenter,
                             fm.elidedText(str(text), Qt.ElideRight, col_w - 4))
        y += row_h
        painter.drawLine(QPointF(body.left(), y), QPointF(body.right(), y))
        stop = min(start + per_page, nrows)
        for r in range(start, stop):
            for c, col in enumerate(job.columns):
                painter.drawText(QRectF(body.left() + c * col_w, y, col_w, row_h),
                                 Qt.AlignLeft | Qt.AlignVCenter, format_number(col[r]))
            y += row_h
        pages += 1
        start = stop
        if start >= nrows:
            return pages


def format_number(v) -> str:
    v = float(v)
    return "" if np.isnan(v) else f"{v:.6g}"
