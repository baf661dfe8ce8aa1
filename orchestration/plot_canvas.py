"""An Agg canvas that draws the result figures' pixels with less work: text laid out and glyphs rendered once.

Drawing a scenario's figure with matplotlib's Agg backend spends most of its
time on text (every tick label and legend entry is laid out by FreeType and
each of its glyphs rendered one by one) and on placing ``loc="best"``
legends. The figures of a scenario repeat the same strings at the same
sizes (the facets of a figure share their tick labels and legends), so:

- :class:`TextCache` keeps each string's layout (glyphs and their offsets)
  and each glyph's bitmap per sub-pixel phase of its origin: FreeType
  renders a glyph translated by whole pixels into the same bitmap, moved by
  those pixels, so a cached bitmap drawn at the new origin gives the same
  pixels as rendering it again;
- :func:`best_legend` places a ``loc="best"`` legend by matplotlib's own
  rule (:meth:`matplotlib.legend.Legend._find_best_position`: the fewest
  line vertices, boxes and line crossings under it, the lowest location
  code on a tie), counting the vertices of all lines at once.

Both rely on matplotlib internals (the text path of ``RendererAgg`` since
matplotlib 3.11, ``Legend._auto_legend_data``); where those are missing the
plain canvas and legend are used. ``tests/orchestration/test_plot_canvas.py``
checks the pixels equal the plain canvas's.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from types import MethodType

import numpy as np
from matplotlib.backends.backend_agg import FigureCanvasAgg, RendererAgg, get_hinting_flag
from matplotlib.figure import Figure
from matplotlib.ft2font import FT2Font
from matplotlib.legend import Legend
from matplotlib.transforms import Bbox

try:
    from matplotlib.ft2font import RenderMode
except ImportError:  # matplotlib < 3.11 renders a string in C, not glyph by glyph
    RenderMode = None

FAST_TEXT = (RenderMode is not None
             and all(hasattr(RendererAgg, name) for name in ("_draw_text_glyphs_and_boxes", "_prepare_font"))
             and all(hasattr(FT2Font, name) for name in ("_layout", "_render_glyph", "_set_transform")))
"""Whether this matplotlib draws text glyph by glyph in Python (3.11 on), the path :class:`TextCache` caches."""

FAST_LEGEND = all(hasattr(Legend, name) for name in ("_find_best_position", "_auto_legend_data", "_get_anchored_bbox"))
"""Whether this matplotlib's "best" legend placement has the parts :func:`best_legend` reuses."""


@dataclass
class TextCache:
    """Layouts of strings and bitmaps of glyphs, shared by the canvases of one set of figures.

    ``max_entries`` bounds each table; a full table is emptied and refilled.
    """

    max_entries: int = 50_000
    layouts: dict = field(default_factory=dict, repr=False)
    """(font properties, string, dpi, hinting, features, language) -> [(font, size, glyph, x, y), ...] [px]"""
    glyphs: dict = field(default_factory=dict, repr=False)
    """(font, size, dpi, glyph, transform, x and y phase [1/64 px], hinting, mode) -> (bitmap, left, top) [px]"""

    def remember(self, table: dict, key, value):
        if len(table) >= self.max_entries:
            table.clear()
        table[key] = value
        return value


class CachingRenderer(RendererAgg):
    """``RendererAgg`` whose text drawing goes through a :class:`TextCache` (same pixels)."""

    def __init__(self, width, height, dpi, cache: TextCache):
        super().__init__(width, height, dpi)
        self.text_cache = cache

    def draw_text(self, gc, x, y, s, prop, angle, ismath=False, mtext=None):
        if ismath:
            return super().draw_text(gc, x, y, s, prop, angle, ismath, mtext)
        flags = get_hinting_flag()
        features = mtext.get_fontfeatures() if mtext is not None else None
        language = mtext.get_language() if mtext is not None else None
        items = self.text_cache.layouts.get((prop, s, self.dpi, flags, features, language))
        if items is None:
            font = self._prepare_font(prop)
            size = prop.get_size_in_points()
            key = (prop.copy(), s, self.dpi, flags, features, language)  # a copy: prop may change later
            items = self.text_cache.remember(self.text_cache.layouts, key, [
                (item.ft_object, size, item.glyph_index, 0, 1, item.x, item.y)
                for item in font._layout(s, flags=flags, features=features, language=language)])
        self._draw_text_glyphs_and_boxes(gc, x, y, angle, items, [])

    def _draw_text_glyphs_and_boxes(self, gc, x, y, angle, glyphs, boxes):
        # RendererAgg's loop (y downwards, the glyphs' dy upwards), each bitmap rendered once per phase
        cos, sin = math.cos(math.radians(angle)), math.sin(math.radians(angle))
        flags = get_hinting_flag()
        antialiased = gc.get_antialiased()
        mode = RenderMode.NORMAL if antialiased else RenderMode.MONO
        transforms = {}
        glyph_table = self.text_cache.glyphs
        for font, size, glyph_index, slant, extend, dx, dy in glyphs:
            matrix = transforms.get((slant, extend))
            if matrix is None:
                matrix = transforms[(slant, extend)] = (
                    0x10000 * np.array([[cos, -sin], [sin, cos]]) @ [[extend, extend * slant], [0, 1]]
                ).round().astype(int)
            origin_x = round(0x40 * (x + dx * cos - dy * sin))
            origin_y = round(0x40 * (self.height - y + dx * sin + dy * cos))  # FreeType's y is upwards
            key = (font, size, self.dpi, glyph_index, matrix.tobytes(), origin_x & 0x3F, origin_y & 0x3F, flags,
                   mode)
            cached = glyph_table.get(key)
            if cached is None:
                font.set_size(size, self.dpi)
                font._set_transform(matrix, [origin_x & 0x3F, origin_y & 0x3F])
                bitmap = font._render_glyph(glyph_index, flags, mode)
                buffer = np.array(bitmap.buffer)
                if not antialiased:
                    buffer *= 0xFF
                cached = self.text_cache.remember(glyph_table, key, (buffer, bitmap.left, bitmap.top))
            buffer, left, top = cached
            # draw_text_image's y is downwards and the bitmap's bottom side
            self._renderer.draw_text_image(buffer, left + (origin_x >> 6),
                                           int(self.height) - (top + (origin_y >> 6)) + buffer.shape[0], 0, gc)
        if not (isinstance(boxes, list) and not boxes):
            super()._draw_text_glyphs_and_boxes(gc, x, y, angle, (), boxes)


class CachingCanvas(FigureCanvasAgg):
    """``FigureCanvasAgg`` drawing with a :class:`CachingRenderer` over ``cache``."""

    def __init__(self, figure: Figure, cache: TextCache):
        super().__init__(figure)
        self.text_cache = cache

    def get_renderer(self):
        w, h = self.get_width_height(physical=True)
        key = w, h, self.figure.dpi
        if getattr(self, "_caching_key", None) != key:
            self.renderer = CachingRenderer(w, h, self.figure.dpi, self.text_cache)
            self._caching_key = key
        return self.renderer


def attach_canvas(fig: Figure, cache: TextCache | None = None) -> Figure:
    """Give ``fig`` a :class:`CachingCanvas` (a new cache if None) if it has the plain Agg canvas; return it.

    A figure with any other canvas (another backend) is left as it is, as is every figure
    when this matplotlib draws text otherwise (:data:`FAST_TEXT`).
    """
    if FAST_TEXT and type(fig.canvas) is FigureCanvasAgg:
        CachingCanvas(fig, cache if cache is not None else TextCache())
    return fig


def new_figure(nrows: int, figsize: tuple[float, float], dpi: float, cache: TextCache | None = None):
    """A figure (no pyplot state) of ``nrows`` panels in one column sharing x, on a :class:`CachingCanvas`.

    Parameters
    ----------
    nrows : int
    figsize : (float, float)
        Width and height [in].
    dpi : float
        Resolution [dots per inch].
    cache : TextCache, optional
        Shared with the other figures of a scenario (default: a new one).

    Returns
    -------
    fig, axes
        The figure and its axes, shape (nrows, 1).
    """
    fig = Figure(figsize=figsize, dpi=dpi)
    FigureCanvasAgg(fig)
    attach_canvas(fig, cache)
    return fig, fig.subplots(nrows, 1, sharex=True, squeeze=False)


def best_legend(ax, **kwargs) -> Legend:
    """``ax.legend(loc="best", **kwargs)`` placed by :func:`find_best_position` (the same place, faster)."""
    legend = ax.legend(loc="best", **kwargs)
    if FAST_LEGEND:
        legend._find_best_position = MethodType(find_best_position, legend)
    return legend


def find_best_position(legend: Legend, width: float, height: float, renderer) -> tuple[float, float]:
    """Lower-left corner [px] of the "best" place of ``legend``: matplotlib's rule, the vertices counted at once.

    Each candidate location's badness is the number of line vertices strictly inside the legend's
    box, plus the collection offsets inside it, the boxes (patches, texts) overlapping it and the
    lines crossing it; the first location of badness 0 wins, else the least bad, the lower code
    on a tie (as :meth:`matplotlib.legend.Legend._find_best_position`).
    """
    bboxes, lines, offsets = legend._auto_legend_data(renderer)
    vertices = np.concatenate([line.vertices for line in lines]) if lines else np.empty((0, 2))
    x, y = vertices[:, 0], vertices[:, 1]
    bbox = Bbox.from_bounds(0, 0, width, height)
    candidates = []
    for idx in range(1, len(legend.codes)):
        left, bottom = legend._get_anchored_bbox(idx, bbox, legend.get_bbox_to_anchor(), renderer)
        box = Bbox.from_bounds(left, bottom, width, height)
        (x0, y0), (x1, y1) = box.min, box.max
        with np.errstate(invalid="ignore"):
            inside = int(np.count_nonzero((x0 < x) & (x < x1) & (y0 < y) & (y < y1)))
        badness = (inside + box.count_contains(offsets) + box.count_overlaps(bboxes)
                   + sum(line.intersects_bbox(box, filled=False) for line in lines))
        candidates.append((badness, idx, (left, bottom)))
        if badness == 0:
            break
    return min(candidates)[2]
