"""Screenshots of the notebooks' widgets in a running JupyterLab, after the interactions that
show what the widgets draw at their edges (a developer's tool; see docs/interactive.md).

Starts JupyterLab from the project's environment on a free local port, in a temporary folder
holding one small notebook per widget (the cell the chapter notebook places), opens each in
headless Chromium through Playwright, runs it, makes its interactions as a user would (types a
value into a slider's readout, picks a dropdown's option, clicks a button) and takes the
screenshots its steps name. The PNGs go to ``docs/images/widget_<shot>_<label>.png``, reduced
to 128 colours; ``--label before`` with ``--pythonpath`` pointing at an older checkout's
sources (exported with ``git archive``) shows the same steps on the older widgets.

Playwright is not one of the project's dependencies: run this with a Python that has it, e.g.::

    python3 -m venv /tmp/shots && /tmp/shots/bin/pip install playwright pillow
    apt-get install -y chromium
    /tmp/shots/bin/python tools/screenshot_widgets.py --chromium /usr/bin/chromium
"""

from __future__ import annotations

import argparse
import json
import os
import secrets
import socket
import subprocess
import sys
import tempfile
import time
import urllib.request
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent

WIDGETS = {
    "playground": {
        "source": "from hosekit.interactive import HosePlayground\n\nHosePlayground()",
        "steps": [("slider", "target y (m)", "0.45"), ("shot", "playground"),
                  ("slider", "length (m)", "1.4"), ("slider", "target y (m)", "0.2"),
                  ("shot", "playground_length")],
        "what": "HosePlayground().move_to(1.0, 0.45) (a pull of about 100 N: the arrow, the "
                "legend); then a 1.4 m hose and a move of the y slider alone (the axes, the "
                "sliders' range, the x slider at the robot)",
    },
    "consensus": {
        "source": "from hosekit.interactive import ConsensusExplorer\n\nConsensusExplorer()",
        "steps": [("select", "hose model", "one_sided"), ("shot", "consensus")],
        "what": "the hose model one_sided (the dropdown's label)",
    },
    "replay_single": {
        "source": "from hosekit.interactive import PolicyReplay\n\n"
                  "PolicyReplay(task='single', profile='smoke', configuration_seed=3)",
        "steps": [("button", "step", 3), ("shot", "replay_single")],
        "what": "the smoke agent's episode stepped past its end (the step button, the Q "
                "chart at a terminal state, the labels, the legend)",
    },
}
"""Each widget's cell and its steps: ("slider", label, value typed), ("select", label,
option), ("button", label, clicks) or ("shot", the screenshot's name)."""


def _free_port() -> int:
    with socket.socket() as sock:
        sock.bind(("127.0.0.1", 0))
        return sock.getsockname()[1]


def _notebook(source: str) -> dict:
    return {"cells": [{"cell_type": "code", "execution_count": None, "id": "widget",
                       "metadata": {}, "outputs": [], "source": source}],
            "metadata": {"kernelspec": {"display_name": "Python 3", "language": "python",
                                        "name": "python3"}},
            "nbformat": 4, "nbformat_minor": 5}


def _start_lab(folder: Path, jupyter: str, port: int, token: str) -> subprocess.Popen:
    env = {k: v for k, v in os.environ.items() if not k.startswith("HOSEKIT_WIDGETS")}
    env["HOSEKIT_COMPILE_NOTICE"] = "0"  # a first call's compile line is not the widget
    process = subprocess.Popen(
        [jupyter, "lab", "--no-browser", f"--port={port}", "--ip=127.0.0.1",
         f"--IdentityProvider.token={token}", f"--ServerApp.root_dir={folder}",
         "--ServerApp.allow_root=True"],
        cwd=folder, env=env, stdout=subprocess.DEVNULL, stderr=subprocess.STDOUT)
    for _ in range(480):
        try:
            urllib.request.urlopen(f"http://127.0.0.1:{port}/api/status?token={token}",
                                   timeout=2)
            return process
        except OSError:
            time.sleep(0.5)
    process.terminate()
    raise RuntimeError("JupyterLab did not start within 4 min")


def _compress(path: Path) -> None:
    try:
        from PIL import Image
    except ImportError:
        return
    with Image.open(path) as image:
        reduced = image.convert("RGB").quantize(colors=128)
    reduced.save(path, optimize=True)


PICTURE = (".jp-OutputArea-output .jupyter-matplotlib-canvas-div canvas, "
           ".jp-OutputArea-output img.widget-image")
"""The widget's picture: a matplotlib canvas widget's canvas, or an image widget's <img>."""


def _interact(page, kind: str, label: str, value) -> None:
    if kind == "button":
        for _ in range(int(value)):
            button = page.locator("button.jupyter-button", has_text=label).first
            if button.is_enabled():
                button.click()
            time.sleep(1.0)
            _idle(page, 180.0)
        return
    if kind == "select":  # the first option whose label starts with ``value``
        select = page.locator(".widget-dropdown", has=page.locator("label", has_text=label)
                              ).first.locator("select")
        options = select.locator("option").all_text_contents()
        select.select_option(index=next(k for k, text in enumerate(options)
                                        if text.strip().startswith(value)))
        return
    slider = page.locator(".widget-slider", has=page.locator("label", has_text=label)).first
    readout = slider.locator(".widget-readout")
    readout.click()
    page.keyboard.press("Control+A")
    page.keyboard.type(value)
    page.keyboard.press("Enter")


def _idle(page, timeout_s: float) -> None:
    page.get_by_text("Python 3 (ipykernel) | Idle").wait_for(timeout=timeout_s * 1000)


def shoot(name: str, spec: dict, page, base: str, out: Path, label: str,
          timeout_s: float) -> dict:
    """Open the widget's notebook, run it, make its steps and take its screenshots."""
    page.goto(f"{base}/lab/workspaces/{name}/tree/{name}.ipynb?reset")
    page.locator(".jp-Notebook .jp-Cell").first.wait_for(timeout=timeout_s * 1000)
    page.get_by_text("Python 3 (ipykernel) | Idle").wait_for(timeout=timeout_s * 1000)
    time.sleep(2.0)  # the kernel's comm target (the widget manager) settles
    page.locator(".jp-Cell .jp-InputArea-editor").first.click()
    page.keyboard.press("Shift+Enter")
    page.locator(PICTURE).first.wait_for(timeout=timeout_s * 1000)
    output = page.locator(".jp-OutputArea").first
    time.sleep(2.0)
    shots = []
    for step in spec["steps"]:
        if step[0] == "shot":
            path = out / f"widget_{step[1]}_{label}.png"
            output.screenshot(path=str(path))
            _compress(path)
            shots.append(path.name)
        else:
            _interact(page, *step)
            time.sleep(1.0)
            _idle(page, timeout_s)  # the callback ran
            time.sleep(1.0)  # the redraw reached the page
    return {"widget": name, "steps": spec["what"], "screenshots": shots}


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--chromium", default="/usr/bin/chromium",
                        help="the Chromium executable (default /usr/bin/chromium)")
    parser.add_argument("--jupyter", default=str(ROOT / ".venv" / "bin" / "jupyter"),
                        help="the project's jupyter command (default .venv/bin/jupyter)")
    parser.add_argument("--out", default=str(ROOT / "docs" / "images"),
                        help="where the PNGs go (default docs/images)")
    parser.add_argument("--label", default="after",
                        help="the screenshots' last name part (default after)")
    parser.add_argument("--pythonpath", default=None,
                        help="sources the kernels import hosekit from (default the project's)")
    parser.add_argument("--timeout", type=float, default=180.0,
                        help="seconds to wait for a kernel, a widget or a redraw")
    parser.add_argument("widgets", nargs="*", default=list(WIDGETS),
                        help=f"which widgets (default all: {', '.join(WIDGETS)})")
    args = parser.parse_args(argv)
    from playwright.sync_api import sync_playwright

    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    port, token = _free_port(), secrets.token_hex(16)
    with tempfile.TemporaryDirectory() as folder:
        for name in args.widgets:
            Path(folder, f"{name}.ipynb").write_text(json.dumps(_notebook(WIDGETS[name]["source"])))
        if args.pythonpath:
            os.environ["PYTHONPATH"] = args.pythonpath
        lab = _start_lab(Path(folder), args.jupyter, port, token)
        report = []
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
                    report.append(shoot(name, WIDGETS[name], page,
                                        f"http://127.0.0.1:{port}", out, args.label,
                                        args.timeout))
                    page.close()
                    print(json.dumps(report[-1]), flush=True)
                browser.close()
        finally:
            lab.terminate()
            lab.wait(timeout=30)
    return 0


if __name__ == "__main__":
    sys.exit(main())
