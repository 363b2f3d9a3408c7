"""Writing a matplotlib figure reproducibly: the same bytes for the same figure, run after run.

    from gen.planners.figures import save_figure
    save_figure(fig, "docs/images/push_block.png")      # dpi 100, no version or date stamps

matplotlib stamps its version (PNG ``Software``, PDF ``Producer``/``Creator``, SVG
``Creator``) and, for PDF and SVG, the date into the files it writes; :func:`save_figure`
leaves those out (and fixes SVG's element ids), so a plot in the repository changes only
when what it shows changes.
"""

from __future__ import annotations

from pathlib import Path

# Per format, the metadata entries matplotlib would fill in by itself.
_NO_STAMPS = {
    ".png": {"Software": None},
    ".pdf": {"Creator": None, "Producer": None, "CreationDate": None},
    ".svg": {"Creator": None, "Date": None},
}


def save_figure(fig, path, dpi: int = 100) -> None:
    """``fig.savefig(path)`` at ``dpi`` without version or date stamps (format from the suffix)."""
    import matplotlib

    suffix = Path(path).suffix.lower()
    with matplotlib.rc_context({"svg.hashsalt": "nhgen"}):
        fig.savefig(path, dpi=dpi, metadata=_NO_STAMPS.get(suffix))
