"""Files made from what a window shows: PNG, SVG, PDF of a chart or drawing, CSV of a
table, GIF (Pillow) or MP4 (imageio with the imageio-ffmpeg plugin) of an animation."""
from __future__ import annotations

import csv
import io
from pathlib import Path

import numpy as np
from PySide6.QtCore import QPoint, QRectF, QSize
from PySide6.QtGui import QImage, QPainter
from PySide6.QtSvg import QSvgGenerator
from PySide6.QtWidgets import QGraphicsView

from dames_core.errors import DamesError
from dames_core.io.atomic import atomic_open

from . import printing


def writable(path) -> Path:
    """The path, after checking that a file can be written there (a clear error before
    Qt or a codec meets the problem and says less)."""
    path = Path(path)
    try:
        with path.open("ab"):
            pass
    except OSError as exc:
        raise DamesError(f"cannot write {path}: {exc.strerror or exc}") from None
    return path


def save_png(widget, path) -> Path:
    """The widget's picture (:func:`printing.picture_of`) as drawn on the screen."""
    path = writable(path)
    widget = printing.picture_of(widget)
    if not widget.grab().save(str(path), "PNG"):
        raise DamesError(f"cannot write the picture {path}")
    return path


def save_svg(widget, path, title: str = "") -> Path:
    """Vector drawing of the widget's picture (a pyqtgraph view paints its scene as
    vectors)."""
    path = writable(path)
    widget = printing.picture_of(widget)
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
            widget.render(painter, QPoint(0, 0))
    finally:
        painter.end()
    return path


def save_pdf(path, job: printing.PrintJob) -> Path:
    """The printed pages (title block and chart or table) as a PDF file."""
    path = writable(path)
    try:
        printing.print_to_pdf(path, job)
    except OSError as exc:
        raise DamesError(str(exc)) from None
    return path


def write_csv(path, headers, columns) -> Path:
    """One header row, then the rows; numbers at full precision (repr: they read back
    exactly; NaN an empty cell), integers as integers, text columns (numpy str or object arrays) as they are,
    quoted where CSV needs it.  Written column by column and atomically
    (:mod:`dames_core.io.atomic`: the old file or the complete new one)."""
    path = writable(path)
    cols = [np.asarray(c) for c in columns]
    cells = [_csv_cells(c) for c in cols]
    buf = io.StringIO()
    csv.writer(buf).writerow(headers)
    try:
        with atomic_open(path, "w", newline="") as f:
            f.write(buf.getvalue())           # csv's own line ends, CRLF
            if cells and len(cells[0]):
                f.write("\r\n".join(",".join(row) for row in zip(*cells)) + "\r\n")
    except OSError as exc:
        raise DamesError(f"cannot write {path}: {exc.strerror or exc}") from None
    return path


def _csv_cells(column) -> list[str]:
    """The CSV cells of one column (see write_csv)."""
    if column.dtype.kind in "biu":
        return [str(v) for v in column.tolist()]
    if column.dtype.kind == "f":
        return ["" if v != v else repr(v) for v in column.astype(float).tolist()]
    cells = [str(v) for v in column.tolist()]
    joined = "".join(cells)
    if not any(c in joined for c in ',"\n\r'):     # the usual case: nothing to quote
        return cells
    return ['"' + v.replace('"', '""') + '"' if any(c in v for c in ',"\n\r') else v
            for v in cells]


def image_array(widget) -> np.ndarray:
    """The widget as it is drawn now, (height, width, 3) uint8 RGB."""
    img = widget.grab().toImage().convertToFormat(QImage.Format.Format_RGB888)
    h, w = img.height(), img.width()
    buf = np.frombuffer(img.constBits(), np.uint8).reshape(h, img.bytesPerLine())
    return buf[:, :3 * w].reshape(h, w, 3).copy()


def save_animation(path, frames, fps: float) -> int:
    """Write the frames (an iterable of RGB arrays) as a GIF or MP4; returns their count.

    GIF frames are quantized with Pillow's fast octree (imageio's own Pillow backend
    quantizes by median cut, ten times slower for no visible gain on line drawings);
    MP4 goes through imageio's ffmpeg plugin, with frames cropped to even sizes (what
    the H.264 encoder needs).
    """
    suffix = Path(path).suffix.lower()
    if suffix not in (".gif", ".mp4"):
        raise DamesError(f"unknown animation format {suffix!r}: use .gif or .mp4")
    path = writable(path)
    if suffix == ".gif":
        return _save_gif(path, frames, fps)
    import imageio.v2 as imageio
    try:
        writer = imageio.get_writer(str(path), fps=fps, macro_block_size=1)
    except (ImportError, RuntimeError, ValueError) as exc:
        raise DamesError(f"cannot write MP4 video: {exc} (install imageio-ffmpeg)") from None
    count = 0
    try:
        for frame in frames:
            h, w = frame.shape[0] // 2 * 2, frame.shape[1] // 2 * 2
            writer.append_data(np.ascontiguousarray(frame[:h, :w]))
            count += 1
    except OSError as exc:
        raise DamesError(f"cannot write {path}: {exc}") from None
    finally:
        writer.close()
    return count


def _save_gif(path: Path, frames, fps: float) -> int:
    from PIL import Image
    images = [Image.fromarray(f).quantize(colors=255, method=Image.Quantize.FASTOCTREE)
              for f in frames]
    if not images:
        raise DamesError("there are no frames to write")
    try:
        images[0].save(path, save_all=True, append_images=images[1:], loop=0,
                       duration=int(round(1000.0 / fps)), optimize=False)
    except OSError as exc:
        raise DamesError(f"cannot write {path}: {exc}") from None
    return len(images)
