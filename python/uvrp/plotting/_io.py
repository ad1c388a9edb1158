"""Saving figures atomically, like every other output file."""

from __future__ import annotations

import io
from pathlib import Path

from ..io import write_bytes


def save(fig, path: str | Path) -> Path:
    import matplotlib.pyplot as plt

    buf = io.BytesIO()
    fig.savefig(buf, format=Path(path).suffix.lstrip(".") or "png", bbox_inches="tight")
    plt.close(fig)
    return write_bytes(path, buf.getvalue())
