"""Layout checks of a rendered figure: no text leaves the canvas, no legend covers data or text, no text covers text.

:func:`layout_problems` draws the figure (Agg) and compares the tight bounding boxes (display pixels) of its texts,
legends and data; the test suite runs it on every figure the package makes. Of a 3-D axes only the title is
checked: its tick labels and scene labels are placed by the projection and have no comparable boxes.
"""

from __future__ import annotations

import numpy as np

#: Pixels a text may reach past the canvas edge, and the overlap (pixels) two boxes may share, before it counts.
TOLERANCE_PX = 1.0


def _texts(fig, renderer):
    """(text artist, window bbox) of every visible, non-empty text of the figure."""
    from matplotlib.text import Text

    every_tick, drawn = set(), set()  # tick labels outside the view limits exist but are not drawn
    scene = set()  # texts of 3-D axes other than their titles: placed by the projection, boxes not comparable
    for ax in fig.axes:
        if ax.name == "3d":
            titles = {id(ax.title), id(ax._left_title), id(ax._right_title)}
            scene |= {id(t) for t in ax.findobj(Text) if id(t) not in titles}
            continue
        for axis in ax._axis_map.values():
            for tick in axis.majorTicks + axis.minorTicks:
                every_tick |= {id(tick.label1), id(tick.label2)}
            for tick in axis._update_ticks():
                drawn |= {id(tick.label1), id(tick.label2)}
    out = []
    for t in fig.findobj(Text):
        if not t.get_visible() or not t.get_text().strip() or (id(t) in every_tick and id(t) not in drawn):
            continue
        if id(t) in scene or (t.axes is not None and not t.axes.get_visible()):
            continue
        bb = t.get_window_extent(renderer)
        if bb.width <= 0 or bb.height <= 0:
            continue
        out.append((t, bb))
    return out


def _overlap(a, b) -> float:
    """Side length (pixels) of the overlap of two boxes: the smaller of its width and height, 0 if apart."""
    w = min(a.x1, b.x1) - max(a.x0, b.x0)
    h = min(a.y1, b.y1) - max(a.y0, b.y0)
    return max(0.0, min(w, h))


def _data_hits(ax, box) -> list[str]:
    """What of ``ax``'s data (lines, bars, markers, images) lies inside ``box`` (display pixels)."""
    from matplotlib.path import Path
    from matplotlib.transforms import Bbox

    hits = []
    inner = Bbox.from_extents(box.x0 + TOLERANCE_PX, box.y0 + TOLERANCE_PX, box.x1 - TOLERANCE_PX,
                              box.y1 - TOLERANCE_PX)
    clip = ax.bbox
    for line in ax.get_lines():
        if not line.get_visible() or line.get_transform() != ax.transData:
            continue  # reference lines drawn in axes coordinates (axhline, axvline) span the axes by design
        xy = np.asarray(line.get_xydata(), float)
        xy = xy[np.all(np.isfinite(xy), axis=1)]
        if xy.size == 0:
            continue
        d = ax.transData.transform(xy)
        inside = (d[:, 0] >= clip.x0) & (d[:, 0] <= clip.x1) & (d[:, 1] >= clip.y0) & (d[:, 1] <= clip.y1)
        d = d[inside]
        if d.shape[0] == 0:
            continue
        drawn = line.get_linestyle() not in ("None", "none", "", " ")
        if drawn and d.shape[0] > 1 and Path(d).intersects_bbox(inner, filled=False):
            hits.append(f"line '{line.get_label()}'")
        elif np.any((d[:, 0] > inner.x0) & (d[:, 0] < inner.x1) & (d[:, 1] > inner.y0) & (d[:, 1] < inner.y1)):
            hits.append(f"markers '{line.get_label()}'")
    for p in ax.patches:
        if not p.get_visible() or p is ax.patch:
            continue
        bb = p.get_window_extent()
        if bb.width < 0.5 or bb.height < 0.5:
            continue
        seen = Bbox.intersection(bb, clip)
        if p.get_fill() and seen is not None and _overlap(seen, inner) > 0:
            hits.append(f"patch '{p.get_label()}'")
    for im in ax.images:
        if im.get_visible() and _overlap(im.get_window_extent(), inner) > 0:
            hits.append("image")
    for c in ax.collections:
        if not c.get_visible():
            continue
        offs = np.asarray(c.get_offsets(), float)
        if offs.ndim == 2 and offs.shape[0] > 1 and c.get_offset_transform() == ax.transData:
            d = ax.transData.transform(offs)
            if np.any((d[:, 0] > inner.x0) & (d[:, 0] < inner.x1) & (d[:, 1] > inner.y0) & (d[:, 1] < inner.y1)):
                hits.append(f"markers '{c.get_label()}'")
    return hits


def layout_problems(fig) -> list[str]:
    """One line per problem of ``fig``'s layout (an empty list for a clean figure):

    * a text (title, label, tick label, legend entry, annotation) whose box reaches past the canvas;
    * a legend that covers data (a data line, bar, marker or image of any axes) or another text;
    * two texts that cover each other.
    """
    fig.canvas.draw()
    renderer = fig.canvas.get_renderer()
    W, H = fig.bbox.width, fig.bbox.height
    problems = []
    texts = _texts(fig, renderer)
    for t, bb in texts:
        if bb.x0 < -TOLERANCE_PX or bb.y0 < -TOLERANCE_PX or bb.x1 > W + TOLERANCE_PX or bb.y1 > H + TOLERANCE_PX:
            problems.append(f"text {t.get_text()[:50]!r} leaves the canvas ({bb.x0:.0f}, {bb.y0:.0f}, {bb.x1:.0f}, "
                            f"{bb.y1:.0f} px of {W:.0f} x {H:.0f})")
    legends = [lg for lg in (list(fig.legends) + [ax.get_legend() for ax in fig.axes]) if lg is not None
               and lg.get_visible()]
    own = {id(x) for lg in legends for x in lg.get_texts()} | {id(lg.get_title()) for lg in legends}
    for lg in legends:
        box = lg.get_window_extent(renderer)
        for ax in fig.axes:
            if ax.get_visible() and _overlap(box, ax.bbox) > 0:
                for what in _data_hits(ax, box):
                    problems.append(f"legend of {_where(lg)} covers the {what} of {_where(ax)}")
        mine = {id(x) for x in lg.get_texts()} | {id(lg.get_title())}
        for t, bb in texts:
            if id(t) not in mine and _overlap(box, bb) > TOLERANCE_PX:
                problems.append(f"legend of {_where(lg)} covers the text {t.get_text()[:40]!r}")
    free = [(t, bb) for t, bb in texts if id(t) not in own]
    for i, (t1, b1) in enumerate(free):
        for t2, b2 in free[i + 1:]:
            if _overlap(b1, b2) > 2 * TOLERANCE_PX:
                problems.append(f"texts {t1.get_text()[:40]!r} and {t2.get_text()[:40]!r} cover each other")
    return problems


def _where(artist) -> str:
    ax = artist if hasattr(artist, "get_title") and hasattr(artist, "transData") else getattr(artist, "axes", None)
    if ax is None:
        return "the figure"
    title = ax.get_title() or ax.get_ylabel() or "untitled axes"
    return f"axes {title[:40]!r}"
