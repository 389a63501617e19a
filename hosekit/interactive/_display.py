"""What every widget of :mod:`hosekit.interactive` shares: one matplotlib figure, built once and
updated in place (only what changed is rendered again), shown live in an ``ipywidgets.Image``
that receives the picture's PNG after each change when the notebook is live, and as a plain PNG
(the widget's static frame) in a batch run (:func:`hosekit.report.show_widgets`)."""

from __future__ import annotations

import functools
import io

from hosekit.report import show_widgets

DPI = 80
"""Resolution of a widget's picture, dots per inch (our choice: sharp enough on a screen, and
a redraw within about 0.1 s)."""

FONT = 9
"""The smallest font of a widget's picture, points (our choice: 10 pixels at :data:`DPI`)."""

PNG_COMPRESSION = 1
"""zlib level of a picture's PNG (our choice: the fastest; the picture goes to a browser on
the same machine, where a few more kilobytes cost nothing)."""

_PAD = 3.0
"""Pixels around an artist's extent that its drawing may reach (line widths, antialiasing)."""


def figure(width: float, height: float, **margins):
    """A matplotlib ``Figure`` of ``width`` x ``height`` inches on its own Agg canvas (a widget
    never touches the session's backend or its list of open figures), its subplots placed by
    ``margins`` (``Figure.subplots_adjust``'s fractions).

    Notes
    -----
    A fixed layout rather than matplotlib's constrained one: the constrained layout took about
    40 % of a redraw (see ``benchmarks/bench_interactive.py``)."""
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure

    fig = Figure(figsize=(width, height), dpi=DPI)
    FigureCanvasAgg(fig)
    fig.subplots_adjust(**{"left": 0.08, "right": 0.98, "bottom": 0.13, "top": 0.88,
                           "wspace": 0.3, **margins})
    return fig


def nice_ceiling(value: float) -> float:
    """The smallest of 1, 2, 2.5, 5 times a power of ten at or above ``value`` (> 0): an axis
    scaled by it changes only when the values cross one of these."""
    import numpy as np

    value = max(float(value), 1e-12)
    power = 10.0 ** np.floor(np.log10(value))
    return float(next(power * m for m in (1, 2, 2.5, 5, 10) if power * m >= value))


def png_bytes(fig) -> bytes:
    """The PNG of ``fig``'s canvas as last rendered (at :data:`DPI`, without its alpha
    channel: the figure is opaque)."""
    import numpy as np
    from PIL import Image

    buffer = io.BytesIO()
    Image.fromarray(np.asarray(fig.canvas.buffer_rgba())[..., :3]).save(
        buffer, format="png", compress_level=PNG_COMPRESSION)
    return buffer.getvalue()


def _drawn_extent(pixels, blank):
    """The box (display pixels, y up) holding every pixel of ``pixels`` that differs from
    ``blank``; an empty box at the origin if none does."""
    import numpy as np
    from matplotlib.transforms import Bbox

    drawn = np.any(pixels != blank, axis=2)
    rows, columns = np.flatnonzero(drawn.any(axis=1)), np.flatnonzero(drawn.any(axis=0))
    if not len(rows):
        return Bbox([[0, 0], [0, 0]])
    height = pixels.shape[0]
    return Bbox([[columns[0], height - rows[-1] - 1], [columns[-1] + 1, height - rows[0]]])


class Widget:
    """Base of the widgets: subclasses hold their state, build their picture once in
    :meth:`_build_figure`, bring it up to date in place in :meth:`_update_figure`, and build
    their controls in :meth:`_build_controls`; the callbacks are plain methods.

    The figure, the ipywidgets controls (:attr:`controls`) and the box that places them
    (:attr:`widget`) are built on first use, so a batch run, which shows :meth:`static_frame`
    only, opens no widget at all. :attr:`redraws` counts the pictures drawn (one per
    interaction).

    Notes
    -----
    A change updates the artists in place and renders only what changed (:meth:`render`),
    toward a click to picture of 0.3 s in the browser (``benchmarks/bench_widgets_browser.py``
    measures it). The picture goes to the browser as one PNG
    in an ``ipywidgets.Image``: an ``ipympl`` canvas, which sends only the changed pixels,
    answered more slowly there, its browser side encoding every frame again as a data URL
    (``docs/interactive.md``)."""

    redraws: int = 0
    """Pictures drawn so far (the initial one included)."""

    def _build_figure(self):
        """The widget's figure with its artists, drawn once (their data set by
        :meth:`_update_figure`)."""
        raise NotImplementedError

    def _update_figure(self) -> None:
        """Bring the figure's artists up to the current state, in place; call
        :meth:`_still_changed` with the axes whose still part changed (their limits, ticks or
        still artists), or set :attr:`_background` to None to render the whole still part
        again."""
        raise NotImplementedError

    def _moving(self) -> list:
        """The artists :meth:`_update_figure` changes at every step (lines, markers, titles);
        the rest of the figure is the still part."""
        raise NotImplementedError

    _background = None
    _background_size = None
    """The still part of the figure as last rendered (a copy of the canvas's pixels), None
    when it must be rendered again."""

    def _still_changed(self, *axes) -> None:
        """Note that the still part of ``axes`` changed: :meth:`render` renders it again in
        those axes' region of the picture only."""
        self.__dict__.setdefault("_stale_axes", set()).update(axes)

    def render(self) -> None:
        """Bring the canvas's pixels up to the current state: the still part from
        :attr:`_background` (rendered again where it changed: the whole figure, or the regions
        of the axes :meth:`_still_changed` names), the moving artists drawn over it
        (matplotlib's blitting)."""
        import numpy as np
        from matplotlib.backends.backend_agg import FigureCanvasAgg

        fig = self.fig
        self._update_figure()
        moving = self._moving()
        for artist in moving:
            artist.set_animated(True)
        canvas = fig.canvas
        size = (canvas.get_width_height(), fig.dpi)
        stale = self.__dict__.pop("_stale_axes", set())
        if self._background is None or size != self._background_size:
            FigureCanvasAgg.draw(canvas)  # the still part (animated artists are left out)
            renderer = canvas.get_renderer()
            self._extents = {ax: ax.get_tightbbox(renderer) for ax in fig.axes}
        elif stale:
            np.copyto(np.asarray(canvas.buffer_rgba()), self._background)
            for ax in fig.axes:
                if ax in stale:
                    self._render_region(ax)
        else:
            np.copyto(np.asarray(canvas.buffer_rgba()), self._background)
            stale = None
        if stale is not None:
            self._background = np.array(canvas.buffer_rgba())
            self._background_size = size
        for artist in moving:
            fig.draw_artist(artist)

    _extents = None
    """The extents on the picture (pixels) of the figure's still artists as last rendered: an
    axes's tight box, a figure legend's box."""

    def _extent(self, artist):
        extents = self._extents
        if artist not in extents:
            extents[artist] = artist.get_window_extent(self.fig.canvas.get_renderer())
        return extents[artist]

    def _render_region(self, ax) -> None:
        """Render the still part again inside the region ``ax`` covered and covers now, a few
        pixels wider: ``ax`` is drawn anew (where it reaches is read from the pixels it
        draws), with every still artist of the figure that reaches into the region, and the
        pixels outside the region are put back. A still artist of the figure other than an
        axes (a figure legend) is taken not to move."""
        import numpy as np
        from matplotlib.transforms import Bbox

        fig, canvas = self.fig, self.fig.canvas
        renderer = canvas.get_renderer()
        pixels = np.asarray(canvas.buffer_rgba())
        before = pixels.copy()
        renderer.clear()
        fig.patch.draw(renderer)
        blank = pixels.copy()
        ax.apply_aspect()
        ax.draw(renderer)
        extent = _drawn_extent(pixels, blank)
        box = Bbox.intersection(Bbox.union([self._extents[ax], extent]).padded(_PAD),
                                fig.bbox)
        self._extents[ax] = extent
        still = sorted((a for a in fig.get_children()
                        if a is not fig.patch and a.get_visible() and not a.get_animated()),
                       key=lambda a: a.get_zorder())
        reaching = [a for a in still if a is not ax and self._extent(a).padded(_PAD).overlaps(box)]
        if reaching:  # drawn again with ax, in the figure's order
            np.copyto(pixels, blank)
            for artist in still:
                if artist is ax or artist in reaching:
                    artist.draw(renderer)
        height = pixels.shape[0]
        columns = slice(int(np.floor(box.x0)), int(np.ceil(box.x1)))
        rows = slice(height - int(np.ceil(box.y1)), height - int(np.floor(box.y0)))
        region = pixels[rows, columns].copy()
        np.copyto(pixels, before)
        pixels[rows, columns] = region

    def _build_controls(self) -> dict:
        """The ipywidgets controls by name, their observers attached."""
        raise NotImplementedError

    def _layout(self, controls: dict, image, status):
        """The box placing ``controls``, the picture ``image`` and the ``status`` text."""
        raise NotImplementedError

    def status_html(self) -> str:
        """A short HTML summary of the current state shown beside the picture."""
        return ""

    def _sync_controls(self) -> None:
        """Bring the controls up to the state (a slider to the robot, a button's state);
        called after each change, when the controls exist."""

    @functools.cached_property
    def fig(self):
        """The widget's figure (built once, updated in place)."""
        return self._build_figure()

    def draw(self):
        """The widget's picture of its current state, a matplotlib ``Figure`` (rendered)."""
        self.render()
        return self.fig

    def picture(self) -> bytes:
        """The PNG of :meth:`draw`."""
        self.redraws += 1
        return png_bytes(self.draw())

    def static_frame(self) -> bytes:
        """The PNG a batch run shows instead of the live widget (the current state)."""
        return self.picture()

    @functools.cached_property
    def controls(self) -> dict:
        """The ipywidgets controls by name (sliders, dropdowns, buttons)."""
        return self._build_controls()

    @functools.cached_property
    def image(self):
        """The live picture: an ``ipywidgets.Image`` holding the PNG of :meth:`picture`."""
        import ipywidgets

        return ipywidgets.Image(value=self.picture(), format="png")

    @functools.cached_property
    def status(self):
        """The ``ipywidgets.HTML`` holding :meth:`status_html`."""
        import ipywidgets

        return ipywidgets.HTML(value=self.status_html())

    @functools.cached_property
    def widget(self):
        """The live widget: the controls, the picture and the status text in one box."""
        box = self._layout(self.controls, self.image, self.status)
        self._sync_controls()
        return box

    def refresh(self) -> None:
        """Redraw the picture and the status text, and bring the controls up to the state
        (if the live widget exists)."""
        if "image" in self.__dict__:
            self.image.value = self.picture()
        if "status" in self.__dict__:
            self.status.value = self.status_html()
        if "controls" in self.__dict__:
            self._sync_controls()

    def live_png(self) -> bytes:
        """The PNG of the live picture as it is now (without drawing the state anew)."""
        return bytes(self.image.value)

    def _ipython_display_(self):
        from IPython.display import HTML, Image, display

        if show_widgets():
            display(self.widget)
        else:
            display(Image(data=self.static_frame(), format="png"))
            text = self.status_html()
            if text:
                display(HTML(text))
