"""Recordings as a reviewer sees them: planned here, served to rerun's web viewer (the one in the
`rerun-sdk` wheel), opened in headless Chromium (Debian's, driven by Playwright) and judged by the
pixels of the screenshot: the map's free space and obstacles, the tree and the red solution in one
view that fills its panel, on every load.

The screenshots are kept in `out/viewer/` (the README shows one)."""

from __future__ import annotations

import os
import shutil
import signal
import socket
import subprocess
import time
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import pytest

try:
    from playwright.sync_api import TimeoutError as PlaywrightTimeout
except ImportError:  # the fixture says what is missing
    PlaywrightTimeout = TimeoutError

import tread

from conftest import REPO, _missing

# The recorder's colours (viz/rerun/src/lib.rs): free cells, obstacles, the solution.
FREE = np.array([250, 246, 235])
OBSTACLE = np.array([52, 56, 66])
LOADS = 3
# how long a load may take to show the plan (s): ~25-30 s here, where Chromium renders with
# SwiftShader (no GPU) and one frame takes 5-10 s
DEADLINE_SECS = 150
OUT = REPO / "out" / "viewer"


@dataclass
class Seen:
    """What a screenshot shows of a plan view."""

    map_box: tuple[int, int, int, int]  # x0, y0, x1, y1 of the map's free space
    obstacles: float  # share of the map box
    tree: int  # pixels
    solution: int  # pixels

    def shows_the_plan(self, width: int, height: int) -> bool:
        x0, y0, x1, y1 = self.map_box
        fills = (x1 - x0) >= 0.3 * width or (y1 - y0) >= 0.4 * height
        return fills and self.obstacles >= 0.03 and self.tree >= 400 and self.solution >= 150


def look(png: bytes) -> tuple[Seen | None, int, int]:
    """Finds the map (its free-space colour) and counts, inside it, the obstacles, the tree's
    blue and the solution's red."""
    from io import BytesIO

    from PIL import Image

    img = np.asarray(Image.open(BytesIO(png)).convert("RGB")).astype(int)
    h, w, _ = img.shape
    free = np.abs(img - FREE).max(axis=2) <= 3
    ys, xs = np.nonzero(free)
    if len(xs) < 1000:
        return None, w, h
    # the box of the bulk of the free pixels (a stray UI pixel of that grey does not widen it)
    x0, x1 = np.percentile(xs, [0.5, 99.5]).astype(int)
    y0, y1 = np.percentile(ys, [0.5, 99.5]).astype(int)
    box = img[y0 : y1 + 1, x0 : x1 + 1]
    r, g, b = box[..., 0], box[..., 1], box[..., 2]
    obstacles = float((np.abs(box - OBSTACLE).max(axis=2) <= 10).mean())
    tree = int(((b - r > 50) & (b - g > 30) & (b > 110)).sum())
    solution = int(((r > 170) & (g < 90) & (b < 90)).sum())
    return Seen((int(x0), int(y0), int(x1), int(y1)), obstacles, tree, solution), w, h


def free_port() -> int:
    s = socket.socket()
    s.bind(("127.0.0.1", 0))
    port = s.getsockname()[1]
    s.close()
    return port


@pytest.fixture(scope="module")
def browser():
    """Headless Chromium (Debian's `chromium`, `TREAD_CHROMIUM` overrides it) through Playwright,
    rendering WebGL with SwiftShader (no GPU here)."""
    try:
        from playwright.sync_api import sync_playwright
    except ImportError:
        _missing("Playwright (scripts/bootstrap installs it for the tests)")
    exe = os.environ.get("TREAD_CHROMIUM") or shutil.which("chromium")
    if not exe:
        _missing("Chromium (scripts/bootstrap installs Debian's chromium for the tests)")
    with sync_playwright() as p:
        b = p.chromium.launch(
            executable_path=exe,
            args=["--use-angle=swiftshader", "--enable-unsafe-swiftshader", "--ignore-gpu-blocklist"],
        )
        yield b
        b.close()


def view(browser, rerun_cli: Path, rrd: Path, name: str, loads: int = LOADS) -> list[tuple[Seen | None, float]]:
    """Serves `rrd` to the web viewer and opens it `loads` times, each in a new page; returns, per
    load, what the last screenshot showed and the seconds until it showed the plan (∞ if never
    within `DEADLINE_SECS`)."""
    web, grpc = free_port(), free_port()
    server = subprocess.Popen(
        [str(rerun_cli), "--serve-web", "--bind", "127.0.0.1", "--web-viewer-port", str(web), "--port", str(grpc), str(rrd)],
        stdout=subprocess.DEVNULL,
        stderr=subprocess.DEVNULL,
        # the venv's `rerun` is a wrapper that starts the real binary: the group is stopped
        start_new_session=True,
    )
    try:
        deadline = time.time() + 60
        while True:
            try:
                socket.create_connection(("127.0.0.1", web), timeout=1).close()
                break
            except OSError:
                assert time.time() < deadline and server.poll() is None, "rerun's web viewer did not start"
                time.sleep(0.2)
        url = f"http://127.0.0.1:{web}/?url=rerun%2Bhttp://127.0.0.1:{grpc}/proxy"
        OUT.mkdir(parents=True, exist_ok=True)
        results = []
        for k in range(loads):
            page = browser.new_page(viewport={"width": 1280, "height": 900})
            t0 = time.time()
            page.goto(url)
            seen, took, png = None, float("inf"), b""
            while time.time() - t0 < DEADLINE_SECS:
                # a software-rendered frame takes seconds (more on a busy machine): a slow one
                # is waited for, and the loop goes on until the deadline
                try:
                    png = page.screenshot(timeout=60_000)
                except PlaywrightTimeout:
                    continue
                seen, w, h = look(png)
                if seen is not None and seen.shows_the_plan(w, h):
                    took = time.time() - t0
                    # a moment more, for the time series and the 3D view, then the kept picture
                    time.sleep(3)
                    png = page.screenshot(timeout=60_000)
                    break
                time.sleep(0.5)
            (OUT / f"{name}-load{k + 1}.png").write_bytes(png)
            page.close()
            results.append((seen, took))
        return results
    finally:
        os.killpg(server.pid, signal.SIGTERM)
        server.wait(timeout=30)


def assert_every_load_shows_the_plan(results, name: str) -> None:
    for k, (seen, took) in enumerate(results):
        assert took < float("inf"), f"{name}, load {k + 1}: the plan view never showed ({seen}); see out/viewer/"


def test_the_demos_city_plan_opens_as_the_plan(tmp_path, tread_bin, rerun_cli, browser):
    rrd = tmp_path / "city.rrd"
    run = subprocess.run(
        # the demo's recording (scripts/demo): its screenshot is the README's
        [str(tread_bin), "plan", "--map", "city:1", "--robot", "first-order", "--planner", "dirt", "--expansion", "rlc",
         "--iterations", "30000", "--seed", "1", "--record", str(rrd)],
        capture_output=True,
        text=True,
        timeout=600,
        cwd=REPO,
    )
    assert run.returncode == 0, run.stderr
    results = view(browser, rerun_cli, rrd, "city")
    assert_every_load_shows_the_plan(results, "city:1")
    print("city:1, seconds to the plan per load:", [round(t, 1) for _, t in results])


def test_a_segway_scene_recorded_from_python_opens_as_the_plan(tmp_path, rerun_cli, browser):
    w = tread.World.scene("corridor")
    r = tread.plan(w.robot(), w, expansion="rlc", blossom=1, iterations=300, seed=1)
    assert r.solved
    rrd = tmp_path / "scene.rrd"
    tread.record(r, rrd)
    results = view(browser, rerun_cli, rrd, "segway-corridor")
    assert_every_load_shows_the_plan(results, "the corridor scene")
    print("corridor, seconds to the plan per load:", [round(t, 1) for _, t in results])
