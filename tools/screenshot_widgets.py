"""Screenshots of the notebooks' widgets in a running JupyterLab, before and after one
interaction (a developer's tool; see docs/interactive.md).

Starts JupyterLab from the project's environment on a free local port, in a temporary folder
holding one small notebook per widget (the cell the chapter notebook places; the policy replay
trains its agent at the quick size, or reads it from build/agents/), opens each in headless
Chromium through Playwright, runs it, takes a screenshot of the widget, makes one interaction as
a user would (types a value into a slider's readout, or clicks a button), waits for the picture
to change and takes a second screenshot. The PNGs go to
``docs/images/widget_<name>_{before,after}.png``, reduced to 128 colours.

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
        "interaction": ("slider", "target y (m)", "0.45"),
        "what": "target y from 0 to 0.45 m: one GEDS move",
    },
    "consensus": {
        "source": "from hosekit.interactive import ConsensusExplorer\n\nConsensusExplorer()",
        "interaction": ("slider", "Ks (N/m)", "120"),
        "what": "Ks from 40 to 120 N/m: the closed loop again",
    },
    "replay_single": {
        "source": "from hosekit.interactive import PolicyReplay\n\n"
                  "PolicyReplay(task='single', profile='quick', configuration_seed=3)",
        "interaction": ("button", "step", None),
        "what": "one greedy step of the single robot",
    },
    "replay_team": {
        "source": "from hosekit.interactive import PolicyReplay\n\n"
                  "PolicyReplay(task='team', profile='quick', configuration_seed=3)",
        "interaction": ("button", "step", None),
        "what": "one greedy step of the two-robot team",
    },
}
"""Each widget's cell and its one interaction: (kind, the control's label, the value typed)."""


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
    process = subprocess.Popen(
        [jupyter, "lab", "--no-browser", f"--port={port}", "--ip=127.0.0.1",
         f"--IdentityProvider.token={token}", f"--ServerApp.root_dir={folder}",
         "--ServerApp.allow_root=True"],
        cwd=folder, env=env, stdout=subprocess.DEVNULL, stderr=subprocess.STDOUT)
    for _ in range(120):
        try:
            urllib.request.urlopen(f"http://127.0.0.1:{port}/api/status?token={token}",
                                   timeout=2)
            return process
        except OSError:
            time.sleep(0.5)
    process.terminate()
    raise RuntimeError("JupyterLab did not start within 60 s")


def _compress(path: Path) -> None:
    try:
        from PIL import Image
    except ImportError:
        return
    with Image.open(path) as image:
        reduced = image.convert("RGB").quantize(colors=128)
    reduced.save(path, optimize=True)


def _picture(page):
    return page.locator(".jp-OutputArea-output .widget-image").first


def _interact(page, kind: str, label: str, value: str | None) -> None:
    if kind == "button":
        page.locator("button.jupyter-button", has_text=label).first.click()
        return
    slider = page.locator(".widget-slider", has=page.locator("label", has_text=label)).first
    readout = slider.locator(".widget-readout")
    readout.click()
    page.keyboard.press("Control+A")
    page.keyboard.type(value)
    page.keyboard.press("Enter")


def shoot(name: str, spec: dict, page, base: str, out: Path, timeout_s: float) -> dict:
    """Open the widget's notebook, run it, screenshot, interact, screenshot again."""
    page.goto(f"{base}/lab/workspaces/{name}/tree/{name}.ipynb?reset")
    page.locator(".jp-Notebook .jp-Cell").first.wait_for(timeout=timeout_s * 1000)
    page.get_by_text("Python 3 (ipykernel) | Idle").wait_for(timeout=timeout_s * 1000)
    time.sleep(2.0)  # the kernel's comm target (the widget manager) settles
    page.locator(".jp-Cell .jp-InputArea-editor").first.click()
    page.keyboard.press("Shift+Enter")
    picture = _picture(page)
    picture.wait_for(timeout=timeout_s * 1000)
    output = page.locator(".jp-OutputArea").first
    time.sleep(1.0)
    before_src = picture.get_attribute("src")
    before = out / f"widget_{name}_before.png"
    output.screenshot(path=str(before))
    _interact(page, *spec["interaction"])
    deadline = time.time() + timeout_s
    while picture.get_attribute("src") == before_src:
        if time.time() > deadline:
            raise RuntimeError(f"{name}: the picture did not change after the interaction")
        time.sleep(0.2)
    time.sleep(1.0)
    after = out / f"widget_{name}_after.png"
    output.screenshot(path=str(after))
    for path in (before, after):
        _compress(path)
    return {"widget": name, "interaction": spec["what"], "before": before.name,
            "after": after.name}


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--chromium", default="/usr/bin/chromium",
                        help="the Chromium executable (default /usr/bin/chromium)")
    parser.add_argument("--jupyter", default=str(ROOT / ".venv" / "bin" / "jupyter"),
                        help="the project's jupyter command (default .venv/bin/jupyter)")
    parser.add_argument("--out", default=str(ROOT / "docs" / "images"),
                        help="where the PNGs go (default docs/images)")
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
        lab = _start_lab(Path(folder), args.jupyter, port, token)
        report = []
        try:
            with sync_playwright() as playwright:
                browser = playwright.chromium.launch(executable_path=args.chromium,
                                                     args=["--no-sandbox"])
                context = browser.new_context(viewport={"width": 1100, "height": 1000})
                login = context.new_page()
                login.goto(f"http://127.0.0.1:{port}/lab?token={token}")  # sets the cookie
                login.close()
                for name in args.widgets:
                    page = context.new_page()
                    report.append(shoot(name, WIDGETS[name], page,
                                        f"http://127.0.0.1:{port}", out, args.timeout))
                    page.close()
                    print(json.dumps(report[-1]), flush=True)
                browser.close()
        finally:
            lab.terminate()
            lab.wait(timeout=30)
    return 0


if __name__ == "__main__":
    sys.exit(main())
