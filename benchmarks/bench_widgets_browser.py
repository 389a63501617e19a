"""Benchmark: click to picture for every control of the notebooks' widgets, in a real browser.

Starts JupyterLab from the project's environment (as ``tools/screenshot_widgets.py`` does),
opens one small notebook per widget in headless Chromium through Playwright, runs its cell and
then, for each control, several times: makes the control's change as a user would (types a
value into a slider's readout and presses Enter, clicks a button, picks a dropdown's option),
and waits until the widget's picture on the page has changed (the ``<img>`` of an image widget
loaded with a new source, or the pixels of a matplotlib canvas widget). Click to picture is the
time between the key press or click and the first animation frame showing the new picture; the
medians and the slowest of each control are printed, against :data:`TARGET_MS`.

Playwright is not one of the project's dependencies: run this with a Python that has it (a
throwaway environment) and Debian's Chromium, e.g.::

    python3 -m venv /tmp/shots && /tmp/shots/bin/pip install playwright pillow
    apt-get install -y chromium
    /tmp/shots/bin/python benchmarks/bench_widgets_browser.py --repeats 5

Note the machine's load (``uptime``) beside the numbers: other work on the cores shows up in
every click.
"""

from __future__ import annotations

import argparse
import json
import os
import statistics
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT / "tools"))

from screenshot_widgets import _free_port, _notebook, _start_lab  # noqa: E402

TARGET_MS = 300.0
"""Click to picture an interaction should stay within, ms."""

WIDGETS = {
    "playground": {
        "source": "from hosekit.interactive import HosePlayground\n\nHosePlayground()",
        "controls": [
            ("target y", ("slider", "target y (m)", ["0.3", "0.1"]), None),
            ("target x", ("slider", "target x (m)", ["0.9", "1.0"]), None),
            ("duration", ("slider", "duration (s)", ["2", "1"]), None),
            ("Young's modulus", ("slider", "Young's E (Pa)", ["2000000", "5000000"]), None),
            ("Coulomb friction", ("slider", "Coulomb μ", ["0.5", "0.3"]), None),
            ("length", ("slider", "length (m)", ["0.9", "1.0"]), None),
            ("control points", ("slider", "control points", ["12", "10"]), None),
            ("undo", ("button", "undo", [None]), [("slider", "target y (m)", ["0.2", "0.15"])]),
            ("reset", ("button", "reset", [None]),
             [("slider", "target y (m)", ["0.25", "0.35"])]),
        ],
    },
    "consensus": {
        "source": "from hosekit.interactive import ConsensusExplorer\n\nConsensusExplorer()",
        "controls": [
            ("Ks", ("slider", "Ks (N/m)", ["120", "40"]), None),
            ("weak Fmax", ("slider", "weak Fmax (N)", ["1.5", "2.5"]), None),
            ("speed", ("slider", "speed v (m/s)", ["0.3", "0.2"]), None),
            ("time", ("slider", "time (share)", ["0.6", "0.33"]), None),
            ("seed", ("text", "seed", ["1", "0"]), None),
            ("experiment", ("toggle", None, ["Exp. B", "Exp. A"]), None),
            ("hose model", ("dropdown", "hose model", ["net", "literal"]), None),
        ],
    },
    "replay_single": {
        "source": "from hosekit.interactive import PolicyReplay\n\n"
                  "PolicyReplay(task='single', profile='smoke', configuration_seed=18)",
        "controls": [
            ("step", ("button", "step", [None]), [("button", "restart", [None])]),
            ("restart", ("button", "restart", [None]),
             [("button", "restart", [None]), ("button", "step", [None])]),
            ("configuration seed", ("text", "config. seed", ["26", "18"]), None),
        ],
    },
    "replay_team": {
        "source": "from hosekit.interactive import PolicyReplay\n\n"
                  "PolicyReplay(task='team', profile='smoke', configuration_seed=8)",
        "controls": [
            ("step", ("button", "step", [None]), [("button", "restart", [None])]),
            ("restart", ("button", "restart", [None]),
             [("button", "restart", [None]), ("button", "step", [None])]),
            ("configuration seed", ("text", "config. seed", ["10", "8"]), None),
        ],
    },
}
"""Each widget's cell and its controls: (name, (kind, label, values cycled through), the
untimed changes made before each timed one, or None). A replay's timed step and restart each
follow a restart, so they never meet an episode that has ended; its configuration seeds are
ones whose greedy episodes at the smoke size last several steps."""

WATCH = """(selector) => {
  const el = document.querySelector(selector);
  const signature = () => {
    if (el.tagName === 'IMG') return el.complete ? el.src : '';
    const ctx = el.getContext('2d');
    const data = ctx.getImageData(0, 0, el.width, el.height).data;
    let sum = 0;
    for (let k = 0; k < data.length; k += 61) sum = (sum * 31 + data[k]) % 1000000007;
    return String(sum);
  };
  const before = signature();
  window.__changed = null;
  const poll = () => {
    const now = performance.now();
    const current = signature();
    if (current !== before && current !== '') { window.__changed = now; return; }
    requestAnimationFrame(poll);
  };
  requestAnimationFrame(poll);
}"""
"""Page script: watch the picture at ``selector`` and note the frame where it changes."""

PICTURES = (".jp-OutputArea-output .jupyter-matplotlib-canvas-div canvas",
            ".jp-OutputArea-output img.widget-image")
"""Where a widget's picture is on the page: a matplotlib canvas widget's canvas, or an image
widget's ``<img>``."""


def _control(page, kind: str, label: str | None):
    if kind == "slider":
        return page.locator(".widget-slider",
                            has=page.locator("label", has_text=label)).first.locator(
                                ".widget-readout")
    if kind == "text":
        return page.locator(".widget-text", has=page.locator("label", has_text=label)
                            ).first.locator("input")
    if kind == "dropdown":
        return page.locator(".widget-dropdown", has=page.locator("label", has_text=label)
                            ).first.locator("select")
    raise ValueError(kind)


def _act(page, kind: str, label: str | None, value: str | None) -> float:
    """Make one change; return the page's clock at the moment it is committed, ms."""
    clock = "performance.now()"
    if kind == "button":
        button = page.locator("button.jupyter-button", has_text=label).first
        button.wait_for()
        if button.is_disabled():
            raise RuntimeError(f"the button {label!r} is disabled (an episode that has ended?)")
        started = page.evaluate(clock)
        button.click()
        return started
    if kind == "toggle":
        button = page.locator(".widget-toggle-buttons button", has_text=value).first
        started = page.evaluate(clock)
        button.click()
        return started
    control = _control(page, kind, label)
    if kind == "dropdown":  # the first option whose label starts with ``value``
        options = control.locator("option").all_text_contents()
        index = next(k for k, text in enumerate(options) if text.strip().startswith(value))
        started = page.evaluate(clock)
        control.select_option(index=index)
        return started
    control.click()
    page.keyboard.press("Control+A")
    page.keyboard.type(value)
    started = page.evaluate(clock)
    page.keyboard.press("Enter")
    return started


def _picture_selector(page) -> str:
    for selector in PICTURES:
        if page.locator(selector).count():
            return selector
    raise RuntimeError("no widget picture on the page")


def _timed(page, selector: str, action, timeout_s: float) -> float:
    page.evaluate(WATCH, selector)
    started = _act(page, *action)
    deadline = time.time() + timeout_s
    while True:
        changed = page.evaluate("window.__changed")
        if changed is not None:
            return changed - started
        if time.time() > deadline:
            raise RuntimeError(f"the picture did not change after {action}")
        time.sleep(0.01)


def _settle(page, selector: str, seconds: float = 0.6) -> None:
    """Wait until the picture has not changed for ``seconds`` (a pending redraw is done)."""
    while True:
        page.evaluate(WATCH, selector)
        time.sleep(seconds)
        if page.evaluate("window.__changed") is None:
            return


def measure(name: str, spec: dict, page, base: str, repeats: int, timeout_s: float) -> list:
    """Open the widget's notebook, run it, time every control ``repeats`` times."""
    page.goto(f"{base}/lab/workspaces/{name}/tree/{name}.ipynb?reset")
    page.get_by_text("Python 3 (ipykernel) | Idle").wait_for(timeout=timeout_s * 1000)
    time.sleep(2.0)  # the kernel's comm target (the widget manager) settles
    page.locator(".jp-Cell .jp-InputArea-editor").first.click()
    page.keyboard.press("Shift+Enter")
    page.locator(", ".join(PICTURES)).first.wait_for(timeout=timeout_s * 1000)
    selector = _picture_selector(page)
    _settle(page, selector, 1.5)
    rows = []
    for control, (kind, label, values), before in spec["controls"]:
        times = []
        for k in range(repeats):
            for before_kind, before_label, before_values in before or ():
                _act(page, before_kind, before_label, before_values[k % len(before_values)])
                _settle(page, selector)
            value = values[k % len(values)]
            times.append(_timed(page, selector, (kind, label, value), timeout_s))
            _settle(page, selector)
        rows.append({"widget": name, "control": control, "median_ms": statistics.median(times),
                     "slowest_ms": max(times), "clicks": repeats})
        print(f"{name:<14} {control:<20} {statistics.median(times):7.0f} ms "
              f"{max(times):7.0f} ms", flush=True)
    return rows


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--chromium", default="/usr/bin/chromium",
                        help="the Chromium executable (default /usr/bin/chromium)")
    parser.add_argument("--jupyter", default=str(ROOT / ".venv" / "bin" / "jupyter"),
                        help="the project's jupyter command (default .venv/bin/jupyter)")
    parser.add_argument("--repeats", type=int, default=5,
                        help="timed changes per control (default 5)")
    parser.add_argument("--timeout", type=float, default=180.0,
                        help="seconds to wait for a kernel, a widget or a redraw")
    parser.add_argument("--json", type=Path, default=None, help="also write the rows here")
    parser.add_argument("--pythonpath", default=None,
                        help="sources the kernels import hosekit from (default the project's; "
                             "an older commit's, exported with git archive, times those)")
    parser.add_argument("widgets", nargs="*", default=list(WIDGETS),
                        help=f"which widgets (default all: {', '.join(WIDGETS)})")
    args = parser.parse_args(argv)
    from playwright.sync_api import sync_playwright

    print(f"load average {os.getloadavg()[0]:.2f} {os.getloadavg()[1]:.2f} "
          f"{os.getloadavg()[2]:.2f} on {os.cpu_count()} cores", flush=True)
    print(f"{'widget':<14} {'control':<20} {'median':>10} {'slowest':>10}")
    port, token = _free_port(), "bench"
    rows = []
    with tempfile.TemporaryDirectory() as folder:
        for name in args.widgets:
            Path(folder, f"{name}.ipynb").write_text(json.dumps(_notebook(WIDGETS[name]["source"])))
        if args.pythonpath:
            os.environ["PYTHONPATH"] = args.pythonpath
        lab = _start_lab(Path(folder), args.jupyter, port, token)
        try:
            with sync_playwright() as playwright:
                browser = playwright.chromium.launch(
                    executable_path=args.chromium,
                    args=["--no-sandbox", "--disable-gpu", "--disable-background-networking",
                          "--disable-component-update", "--disable-sync", "--no-first-run"])
                context = browser.new_context(viewport={"width": 1100, "height": 1000})
                login = context.new_page()
                login.goto(f"http://127.0.0.1:{port}/lab?token={token}")  # sets the cookie
                login.close()
                for name in args.widgets:
                    page = context.new_page()
                    rows += measure(name, WIDGETS[name], page, f"http://127.0.0.1:{port}",
                                    args.repeats, args.timeout)
                    page.close()
                browser.close()
        finally:
            lab.terminate()
            lab.wait(timeout=30)
    slow = [f"{r['widget']} {r['control']}" for r in rows if r["median_ms"] > TARGET_MS]
    print(f"load average {os.getloadavg()[0]:.2f}; target: medians within {TARGET_MS:g} ms; "
          + ("every control within it" if not slow else f"slower: {', '.join(slow)}"))
    if args.json is not None:
        args.json.write_text(json.dumps(rows, indent=1))
    return 0


if __name__ == "__main__":
    sys.exit(main())
