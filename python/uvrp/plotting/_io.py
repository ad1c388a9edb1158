"""Figures are rendered to bytes first and written afterwards, so a figure that fails to draw
leaves no file behind, and a command that writes several writes all or none of them."""

from __future__ import annotations

import io
from pathlib import Path

from ..errors import UvrpError
from ..io import as_path, write_bytes
from ..limits import shown


def pyplot():
    """matplotlib.pyplot on the off-screen Agg backend (no display needed). Its warnings about
    a cache folder it cannot write (no writable HOME) are kept off the terminal: the command's
    own error, if any, must stay one line."""
    import logging

    logging.getLogger("matplotlib").setLevel(logging.ERROR)
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    return plt


def render(fig, fmt: str = "png") -> bytes:
    """The figure as an image file's bytes; the figure is closed either way."""
    try:
        buf = io.BytesIO()
        fig.savefig(buf, format=fmt, bbox_inches="tight")
        return buf.getvalue()
    finally:
        pyplot().close(fig)


def save(data: bytes, path: str | Path) -> Path:
    """Writes one rendered figure atomically."""
    return write_bytes(path, data)


def image_format(path: str | Path) -> str:
    """The format a figure's file name asks for (png without a suffix), checked before any
    drawing."""
    return checked_format(as_path(path).suffix.lstrip(".") or "png", f"{path}: its suffix")


def checked_format(fmt: object, where: str = "fmt") -> str:
    """An image format matplotlib writes (png, svg, pdf, ...)."""
    from matplotlib.backend_bases import FigureCanvasBase

    known = sorted(FigureCanvasBase.get_supported_filetypes())
    if not isinstance(fmt, str) or fmt.lower() not in known:
        raise UvrpError(f"{where}: an image format matplotlib writes ({', '.join(known)}), got {shown(fmt)}")
    return fmt.lower()
