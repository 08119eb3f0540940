"""The paper's Figures 1-4 (banana-shaped seedpod shells), regenerated from the stated parameters.

:func:`render_figures` writes ``fig1.png`` ... ``fig4.png``, one CSV per plotted
curve (``numpy.savetxt`` with a header line naming the columns) and
``summary.json`` with the key numbers; ``python scripts/reproduce_figures.py``
and ``goursat-sym figures`` call it.  One module per figure (``fig1`` ... ``fig4``,
their docstrings note where the drawing departs from the paper), the shared
writers and styles in ``common``, the curves and meshes in ``geometry``.
Needs Matplotlib (and tqdm for progress bars): ``pip install goursat_sym[plot]``.
"""

from __future__ import annotations

from .render import FIGURES, describe, render_figures

__all__ = ["FIGURES", "render_figures", "describe"]
