"""What every widget of :mod:`hosekit.interactive` shares: its picture drawn on an Agg canvas as
a PNG, shown in an ``ipywidgets.Image`` when the notebook is live, and as a plain PNG (the
widget's static frame) in a batch run (:func:`hosekit.report.show_widgets`)."""

from __future__ import annotations

import functools
import io

from hosekit.report import show_widgets

DPI = 80
"""Resolution of a widget's picture, dots per inch (our choice: sharp enough on a screen, and
a redraw within about 0.1 s)."""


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
    """The PNG of ``fig`` (drawn at :data:`DPI`)."""
    buffer = io.BytesIO()
    fig.savefig(buffer, format="png", dpi=DPI)
    return buffer.getvalue()


class Widget:
    """Base of the widgets: subclasses hold their state, draw it with :meth:`draw` and build
    their controls in :meth:`_build_controls`; the callbacks are plain methods.

    The ipywidgets controls (:attr:`controls`) and the box that places them (:attr:`widget`)
    are built on first use, so a batch run, which shows :meth:`static_frame` only, opens no
    widget at all. :attr:`redraws` counts the pictures drawn (one per interaction)."""

    redraws: int = 0
    """Pictures drawn so far (the initial one included)."""

    def draw(self):
        """The widget's picture of its current state, a matplotlib ``Figure``."""
        raise NotImplementedError

    def _build_controls(self) -> dict:
        """The ipywidgets controls by name, their observers attached."""
        raise NotImplementedError

    def _layout(self, controls: dict, image, status):
        """The box placing ``controls``, the picture ``image`` and the ``status`` text."""
        raise NotImplementedError

    def status_html(self) -> str:
        """A short HTML summary of the current state shown beside the picture."""
        return ""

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
        """The ``ipywidgets.Image`` holding the picture."""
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
        return self._layout(self.controls, self.image, self.status)

    def refresh(self) -> None:
        """Redraw the picture and the status text (if the live widget exists)."""
        if "image" in self.__dict__:
            self.image.value = self.picture()
        if "status" in self.__dict__:
            self.status.value = self.status_html()

    def _ipython_display_(self):
        from IPython.display import HTML, Image, display

        if show_widgets():
            display(self.widget)
        else:
            display(Image(data=self.static_frame(), format="png"))
            text = self.status_html()
            if text:
                display(HTML(text))
