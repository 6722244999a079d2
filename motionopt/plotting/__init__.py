"""Figures. matplotlib is imported here only, and lazily (Agg backend): this package is
imported where a figure is drawn, and it imports matplotlib's extension modules at once,
with SIGINT and SIGTERM held back until they are initialised.

Why the hold: an interrupt raised while one of them initialises can leave the process to
abort at its exit. matplotlib's ft2font binds its enums in its module init by calling
Python's ``enum`` (where a signal handler can raise); cut there, its C++ static map keeps
the last references to Python objects, and that map is destroyed after the interpreter
has finalised: "Fatal Python error: PyThreadState_Get ... finalizing", exit 134 instead
of 130 or 143 (seen once in CI; here 2 of ~250 runs signalled at random moments; reproduced
every time by ``tests/robustness/test_interrupts.py``'s signal inside that binding).
"""

from __future__ import annotations

import io
from pathlib import Path
from typing import Any

from motionopt.fileio import atomic_write_bytes
from motionopt.interrupts import deferred

with deferred():
    # ft2font, _backend_agg, _image and _path, and the font cache (an interrupted
    # FT2Font constructor is a known double free: matplotlib issue 21364). The backend
    # module is imported, not selected (the figures choose Agg themselves).
    import matplotlib.backends.backend_agg  # noqa: F401

__all__ = ["png_bytes", "write_png", "readable_log_axis"]


def png_bytes(fig: Any, dpi: int) -> bytes:
    """The figure rendered as PNG in memory (so that files are written atomically)."""
    buf = io.BytesIO()
    fig.savefig(buf, format="png", dpi=dpi)
    return buf.getvalue()


def write_png(fig: Any, path: str | Path, dpi: int) -> Path:
    """Render ``fig`` as PNG and write it atomically to ``path``."""
    return atomic_write_bytes(Path(path), png_bytes(fig, dpi))


def readable_log_axis(axis: Any) -> None:
    """Label a logarithmic axis at 1, 2 and 5 per decade in plain numbers (0.02, 0.5).

    matplotlib's default labels only the decades (two labels on a short range) or, on
    a range under a decade, writes crowded ``4x10^-2`` labels.
    """
    from matplotlib.ticker import LogLocator, NullFormatter, StrMethodFormatter

    axis.set_major_locator(LogLocator(base=10.0, subs=(1.0, 2.0, 5.0)))
    axis.set_major_formatter(StrMethodFormatter("{x:g}"))
    axis.set_minor_formatter(NullFormatter())
