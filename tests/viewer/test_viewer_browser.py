"""The viewer in a real browser: headless Chromium opens the exported HTML file (file:// URL,
no server, no network) and the live viewer (a loopback server), draws the arm, logs no
error, and scrubbing the timeline moves the arm on the screen.

Skipped, with the reason, where Chromium or the playwright package cannot be found (.ci/run
installs Debian's chromium where apt is available)."""

from __future__ import annotations

import io

import numpy as np
import pytest

import srsik
from conftest import open_page
from srsik.viewer import LiveViewer, Timeline, export_html

pytest.importorskip("viser", reason="viser (srsik[view]) is missing")


def _arm_pixels(png: bytes) -> np.ndarray:
    """Boolean mask of the arm's orange (ARM_COLOR under the scene's lights) in a screenshot,
    the timeline bar at the bottom and the notification stripe at the left cut off."""
    from PIL import Image

    image = np.asarray(Image.open(io.BytesIO(png)).convert("RGB")).astype(int)[:-60, 40:]
    r, g, b = image[..., 0], image[..., 1], image[..., 2]
    return (r > 120) & (r - g > 45) & (g - b > 20) & (b < 110)


@pytest.fixture(scope="module")
def crossing(tmp_path_factory):
    """The iiwa pushed out through full extension, exported as HTML."""
    arm = srsik.SRSArm.kuka_iiwa14()
    q = np.radians([0, 30, 0, 60, 0, -60, 0])
    out = arm.fk(q)[:3, 3] - arm.shoulder
    twist = np.concatenate([0.3 * out / np.linalg.norm(out), np.zeros(3)])
    solver = srsik.SingularityConsistentSolver(arm, backend="numpy")
    trajectory = srsik.simulate(solver, q, srsik.ConstantTwist(twist), 2.0, 0.01, progress=False)
    timeline = Timeline.from_run(trajectory, arm)
    path = export_html(timeline, tmp_path_factory.mktemp("export") / "run.html", fps=20)
    return timeline, path


def test_the_exported_file_plays_offline_and_scrubbing_moves_the_arm(browser, crossing) -> None:
    timeline, path = crossing
    assert 0.5e6 < path.stat().st_size < 5e6
    page, problems, requests = open_page(browser, path.resolve().as_uri())
    page.keyboard.press("Space")  # pause the playback
    bar = page.locator(".mantine-Slider-root").first.bounding_box()
    assert bar is not None
    shots = []
    for fraction in (0.03, 0.45):
        page.mouse.click(bar["x"] + fraction * bar["width"], bar["y"] + bar["height"] / 2)
        page.wait_for_timeout(1_500)
        shots.append(_arm_pixels(page.screenshot()))
    early, late = shots
    # The canvas is not blank: the arm is drawn in both, and where it is differs.
    assert early.sum() > 800 and late.sum() > 800
    assert (early & ~late).sum() > 300 and (late & ~early).sum() > 300
    assert problems == []
    assert all(url.startswith(("file:", "data:", "blob:")) for url in requests), requests
    page.close()


def test_the_live_viewer_serves_on_loopback_and_draws_the_arm(browser, crossing) -> None:
    timeline, _ = crossing
    viewer = LiveViewer(timeline, port=0)
    try:
        assert viewer.server.get_host() == "127.0.0.1"
        page, problems, _ = open_page(browser, f"http://127.0.0.1:{viewer.port}/")
        viewer.tick(0.0)
        page.wait_for_timeout(1_000)
        assert _arm_pixels(page.screenshot()).sum() > 800
        assert page.get_by_text("time (s)").count() >= 1
        assert problems == []
        page.close()
    finally:
        viewer.close()
