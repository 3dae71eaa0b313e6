"""Files made from what a window shows: PNG, SVG, PDF of a chart or drawing, CSV of a
table, GIF or MP4 of an animation (imageio; MP4 needs the imageio-ffmpeg plugin)."""
from __future__ import annotations

import csv
from pathlib import Path

import numpy as np
from PySide6.QtCore import QRectF, QSize
from PySide6.QtGui import QImage, QPainter
from PySide6.QtSvg import QSvgGenerator
from PySide6.QtWidgets import QGraphicsView

from dames_core.errors import DamesError

from . import printing


def save_png(widget, path) -> Path:
    path = Path(path)
    if not widget.grab().save(str(path), "PNG"):
        raise DamesError(f"cannot write the picture {path}")
    return path


def save_svg(widget, path, title: str = "") -> Path:
    """Vector drawing of the widget (a pyqtgraph view paints its scene as vectors)."""
    path = Path(path)
    gen = QSvgGenerator()
    gen.setFileName(str(path))
    size = QSize(max(widget.width(), 1), max(widget.height(), 1))
    gen.setSize(size)
    gen.setViewBox(QRectF(0, 0, size.width(), size.height()))
    gen.setTitle(title or "DAMES")
    painter = QPainter()
    if not painter.begin(gen):
        raise DamesError(f"cannot write the drawing {path}")
    try:
        if isinstance(widget, QGraphicsView):
            widget.render(painter, QRectF(0, 0, size.width(), size.height()),
                          widget.viewport().rect())
        else:
            widget.render(painter)
    finally:
        painter.end()
    return path


def save_pdf(path, job: printing.PrintJob) -> Path:
    """The printed pages (title block and chart or table) as a PDF file."""
    path = Path(path)
    try:
        printing.print_to_pdf(path, job)
    except OSError as exc:
        raise DamesError(str(exc)) from None
    return path


def write_csv(path, headers, columns) -> Path:
    """One header row, then the numbers at full precision (repr: they read back exactly)."""
    path = Path(path)
    rows = np.column_stack([np.asarray(c, dtype=float) for c in columns]) if columns else []
    try:
        with path.open("w", newline="", encoding="utf-8") as f:
            w = csv.writer(f)
            w.writerow(headers)
            for row in rows:
                w.writerow(["" if np.isnan(v) else repr(float(v)) for v in row])
    except OSError as exc:
        raise DamesError(f"cannot write {path}: {exc.strerror or exc}") from None
    return path


def image_array(widget) -> np.ndarray:
    """The widget as it is drawn now, (height, width, 3) uint8 RGB."""
    img = widget.grab().toImage().convertToFormat(QImage.Format.Format_RGB888)
    h, w = img.height(), img.width()
    buf = np.frombuffer(img.constBits(), np.uint8).reshape(h, img.bytesPerLine())
    return buf[:, :3 * w].reshape(h, w, 3).copy()


def save_animation(path, frames, fps: float) -> int:
    """Write the frames (an iterable of RGB arrays) as a GIF or MP4; returns their count.

    MP4 frames are cropped to even sizes (what the H.264 encoder needs).
    """
    import imageio.v2 as imageio
    path = Path(path)
    suffix = path.suffix.lower()
    if suffix == ".gif":
        writer = imageio.get_writer(str(path), mode="I", duration=1000.0 / fps, loop=0)
    elif suffix == ".mp4":
        try:
            writer = imageio.get_writer(str(path), fps=fps, macro_block_size=1)
        except (ImportError, RuntimeError, ValueError) as exc:
            raise DamesError(f"cannot write MP4 video: {exc} (install imageio-ffmpeg)") from None
    else:
        raise DamesError(f"unknown animation format {suffix!r}: use .gif or .mp4")
    count = 0
    try:
        for frame in frames:
            if suffix == ".mp4":
                h, w = frame.shape[0] // 2 * 2, frame.shape[1] // 2 * 2
                frame = frame[:h, :w]
            writer.append_data(frame)
            count += 1
    except OSError as exc:
        raise DamesError(f"cannot write {path}: {exc}") from None
    finally:
        writer.close()
    return count
