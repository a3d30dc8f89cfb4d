"""Checks of a drawn matplotlib figure that a reader makes at a glance: no text sits on another."""

from __future__ import annotations

import itertools
from typing import Any
from unittest import mock

from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.text import Text


def drawn_texts(figure: Any) -> list[Text]:
    """The non-empty texts that drawing ``figure`` puts on the canvas (hidden ones left out).

    The figure is drawn on a new Agg canvas (a figure closed by pyplot has none).
    """
    drawn: list[Text] = []
    draw = Text.draw

    def recording(text: Text, renderer: Any) -> None:
        draw(text, renderer)
        if text.get_visible() and text.get_text().strip():
            drawn.append(text)

    with mock.patch.object(Text, "draw", recording):
        FigureCanvasAgg(figure).draw()
    return drawn


def overlapping_texts(figure: Any) -> list[tuple[str, str]]:
    """Every pair of drawn texts of ``figure`` whose boxes overlap."""
    texts = drawn_texts(figure)
    renderer = figure.canvas.get_renderer()
    boxes = [(text.get_text(), text.get_window_extent(renderer)) for text in texts]
    return [
        (a, b)
        for (a, box_a), (b, box_b) in itertools.combinations(boxes, 2)
        if box_a.overlaps(box_b)
    ]
