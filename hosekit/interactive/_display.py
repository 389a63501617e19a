"""What every widget of :mod:`hosekit.interactive` shares: one matplotlib figure, built once and
updated in place, shown live in a matplotlib canvas widget (``ipympl``, which sends only the
pixels that changed) when the notebook is live, or in an ``ipywidgets.Image`` where ``ipympl``
is not installed, and as a plain PNG (the widget's static frame) in a batch run
(:func:`hosekit.report.show_widgets`)."""

from __future__ import annotations

import functools
import io
import warnings

from hosekit.report import show_widgets

DPI = 80
"""Resolution of a widget's picture, dots per inch (our choice: sharp enough on a screen, and
a redraw within about 0.1 s)."""

FONT = 9
"""The smallest font of a widget's picture, points (our choice: 10 pixels at :data:`DPI`)."""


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


def png_bytes(fig) -> bytes:
    """The PNG of ``fig``'s canvas as last rendered (at :data:`DPI`)."""
    import numpy as np
    from PIL import Image

    buffer = io.BytesIO()
    Image.fromarray(np.asarray(fig.canvas.buffer_rgba())).save(buffer, format="png")
    return buffer.getvalue()


def _data_url(fig) -> str:
    import base64

    return "data:image/png;base64," + base64.b64encode(png_bytes(fig)).decode("ascii")


def canvas_widget(fig, render):
    """``fig`` on an ``ipympl`` canvas widget (no toolbar, header or footer, fixed size), or
    None where ``ipympl`` is not installed. ``render()`` brings the canvas's pixels up to date
    (:meth:`Widget.render`); every frame the canvas sends, those the browser asks for
    included, is rendered by it, and only the pixels that changed since the last frame go to
    the browser."""
    try:
        from ipympl.backend_nbagg import Canvas, FigureManager
    except ImportError:
        return None

    class WidgetCanvas(Canvas):
        def draw(self):
            self._png_is_old = True
            try:
                render()
            finally:
                self.manager.refresh_all()

        def send_binary(self, data):
            if self.syncing_data_url:  # no browser view yet: the whole frame as a data URL
                self._data_url = _data_url(self.figure)
            self.send({"data": '{"type": "binary"}'}, buffers=[data])

    canvas = WidgetCanvas(fig)
    canvas._size = fig.canvas.get_width_height()  # the view's size before its first frame
    canvas.header_visible = canvas.footer_visible = canvas.resizable = False
    canvas.toolbar_visible = False
    canvas.capture_scroll = False
    with warnings.catch_warnings():  # ipympl's toolbar (hidden) passes traitlets a canvas
        warnings.simplefilter("ignore", DeprecationWarning)
        FigureManager(canvas, 0)
    return canvas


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
    Updating the artists in place and sending the canvas's changed pixels, rather than
    building a new figure and shipping its whole PNG per change, is what keeps a click to
    picture within 0.3 s in the browser (``benchmarks/bench_widgets_browser.py``)."""

    redraws: int = 0
    """Pictures drawn so far (the initial one included)."""

    def _build_figure(self):
        """The widget's figure with its artists, drawn once (their data set by
        :meth:`_update_figure`)."""
        raise NotImplementedError

    def _update_figure(self) -> None:
        """Bring the figure's artists up to the current state, in place; set
        :attr:`_background` to None when something of the still part changed (an axis's
        limits, say)."""
        raise NotImplementedError

    def _moving(self) -> list:
        """The artists :meth:`_update_figure` changes at every step (lines, markers, titles);
        the rest of the figure is the still part."""
        raise NotImplementedError

    _background = None
    _background_size = None
    """The still part of the figure as last rendered (``copy_from_bbox``), None when it must
    be rendered again."""

    def render(self) -> None:
        """Bring the canvas's pixels up to the current state: the still part from
        :attr:`_background` (rendered again only when it changed), the moving artists drawn
        over it (matplotlib's blitting)."""
        from matplotlib.backends.backend_agg import FigureCanvasAgg

        fig = self.fig
        self._update_figure()
        moving = self._moving()
        for artist in moving:
            artist.set_animated(True)
        canvas = fig.canvas
        size = (canvas.get_width_height(), fig.dpi)
        if self._background is None or size != self._background_size:
            FigureCanvasAgg.draw(canvas)  # the still part (animated artists are left out)
            self._background = canvas.copy_from_bbox(fig.bbox)
            self._background_size = size
        else:
            canvas.restore_region(self._background)
        for artist in moving:
            fig.draw_artist(artist)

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
        """The live picture: the figure's canvas widget (:func:`canvas_widget`), else an
        ``ipywidgets.Image`` holding its PNG."""
        canvas = canvas_widget(self.fig, self.render)
        if canvas is not None:
            self._background = None
            self.redraws += 1
            canvas.draw()
            return canvas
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
            if hasattr(self.image, "value"):
                self.image.value = self.picture()
            else:
                self.redraws += 1
                self.image.draw()  # renders and sends the changed pixels
        if "status" in self.__dict__:
            self.status.value = self.status_html()
        if "controls" in self.__dict__:
            self._sync_controls()

    def live_png(self) -> bytes:
        """The PNG of the live picture as it is now (without drawing the state anew)."""
        if hasattr(self.image, "value"):
            return bytes(self.image.value)
        return png_bytes(self.fig)  # the canvas's last frame

    def _ipython_display_(self):
        from IPython.display import HTML, Image, display

        if show_widgets():
            display(self.widget)
        else:
            display(Image(data=self.static_frame(), format="png"))
            text = self.status_html()
            if text:
                display(HTML(text))
