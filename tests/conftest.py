"""Shared fixtures: the paper's arm, a second geometry, seeded random configurations."""

from __future__ import annotations

import shutil
import warnings
from pathlib import Path

import numpy as np
import pytest

import srsik

GEOMETRIES = {
    "paper": srsik.SRSArm.paper(),
    # iiwa-like proportions with a base offset and d_se > d_ew (beta can exceed alpha).
    "offset": srsik.SRSArm(d_bs=0.36, d_se=0.42, d_ew=0.40, d_wf=0.126),
}


def _rigid(angle: float, axis, translation) -> np.ndarray:
    from srsik.model.rotations import exp_so3

    pose = np.eye(4)
    axis = np.asarray(axis, float)
    pose[:3, :3] = exp_so3(angle * axis / np.linalg.norm(axis))
    pose[:3, 3] = translation
    return pose


#: An arm with every part of the robot convention set: mixed signs, offsets, a base pose and a
#: tip rotation. Its kinematics must equal the plain model's, mapped.
MAPPED = srsik.SRSArm(
    d_bs=0.3,
    d_se=0.4,
    d_ew=0.35,
    d_wf=0.1,
    joint_signs=(1, -1, 1, -1, -1, 1, -1),
    joint_offsets=(0.1, -0.2, 0.3, 0.4, -0.5, 0.6, -0.7),
    base_pose=_rigid(0.7, [1, 2, 3], [0.5, -0.2, 0.1]),
    tip_rotation=_rigid(1.1, [-2, 1, 0.5], [0, 0, 0])[:3, :3],
)
PLAIN = srsik.SRSArm(d_bs=0.3, d_se=0.4, d_ew=0.35, d_wf=0.1)

#: The arm presets by their constructor's name.
PRESETS = {
    name: getattr(srsik.SRSArm, name)()
    for name in ("paper", "kuka_iiwa7", "kuka_iiwa14", "kuka_med7", "kuka_med14", "kuka_lwr4")
}


@pytest.fixture(params=list(GEOMETRIES), ids=list(GEOMETRIES))
def arm(request: pytest.FixtureRequest) -> srsik.SRSArm:
    return GEOMETRIES[request.param]


@pytest.fixture
def paper_arm() -> srsik.SRSArm:
    return srsik.SRSArm.paper()


def random_configurations(count: int, seed: int = 0) -> np.ndarray:
    """(count, 7) joint angles uniform in [-pi, pi]."""
    return np.random.default_rng(seed).uniform(-np.pi, np.pi, (count, 7))


def skew_to_vector(skew: np.ndarray) -> np.ndarray:
    return np.array([skew[2, 1], skew[0, 2], skew[1, 0]])


def angular_velocity_fd(rotation_of, q: np.ndarray, qdot: np.ndarray, h: float = 1e-6):
    """Angular velocity (base frame) of rotation_of(q) moving along qdot, central differences."""
    plus, minus = rotation_of(q + h * qdot), rotation_of(q - h * qdot)
    return skew_to_vector((plus - minus) / (2 * h) @ rotation_of(q).T)


def run_snippets(snippets: list[str], label: str, namespace: dict) -> None:
    """Run the documentation's snippets in order in one ``namespace``, as a reader would paste
    them: a failure names ``{label} snippet {n}`` and shows it; each snippet raises the warnings
    it names (a ReversalWarning where it says so) and no others."""
    for index, snippet in enumerate(snippets):
        name = f"{label} snippet {index + 1}"
        with warnings.catch_warnings(record=True) as caught:
            warnings.simplefilter("always")
            try:
                exec(compile(snippet, name, "exec"), namespace)
            except Exception as error:  # name the snippet in the failure
                raise AssertionError(f"{name} fails:\n{snippet}") from error
        kinds = {type(w.message).__name__ for w in caught}
        expected = {"ReversalWarning"} if "ReversalWarning" in snippet else set()
        assert kinds == expected, (name, [str(w.message) for w in caught])


# The headless Chromium of the viewer's browser tests: Debian's chromium driven through the
# playwright package (never a downloaded browser). A test that takes ``browser`` is skipped,
# with the reason, where the package or Chromium cannot be found (.ci/run installs Debian's
# chromium where apt is available).

#: Chromium's path, or None: Debian's package first, then whatever is on PATH.
CHROMIUM = next(
    (p for p in ("/usr/bin/chromium", shutil.which("chromium") or "") if p and Path(p).exists()),
    None,
)
#: Headless, and quiet on a closed network (no background connections).
ARGS = [
    "--headless",
    "--no-sandbox",
    "--disable-gpu",
    "--disable-background-networking",
    "--disable-component-update",
    "--disable-sync",
    "--no-first-run",
]


def open_page(browser, url: str, settle_ms: int = 2_000):
    """(page, console and page errors, requested URLs) of ``url`` in an 800 x 600 page, once
    its canvas exists and ``settle_ms`` have passed."""
    page = browser.new_page(viewport={"width": 800, "height": 600})
    problems: list[str] = []
    page.on("console", lambda m: problems.append(m.text) if m.type == "error" else None)
    page.on("pageerror", lambda error: problems.append(str(error)))
    requests: list[str] = []
    page.on("request", lambda request: requests.append(request.url))
    page.goto(url)
    page.wait_for_selector("canvas", timeout=30_000)
    page.wait_for_timeout(settle_ms)
    return page, problems, requests


@pytest.fixture(scope="session")
def browser():
    playwright = pytest.importorskip("playwright.sync_api", reason="playwright is missing")
    if CHROMIUM is None:
        pytest.skip("no Chromium at /usr/bin/chromium or on PATH (apt-get install chromium)")
    with playwright.sync_playwright() as p:
        launched = p.chromium.launch(executable_path=CHROMIUM, args=ARGS)
        yield launched
        launched.close()


def cache_stamps(module) -> dict[str, object]:
    """The on-disk cache stamps of the numba functions defined in ``module``."""
    found = {}
    for name, dispatcher in vars(module).items():
        if getattr(getattr(dispatcher, "py_func", None), "__module__", None) != module.__name__:
            continue
        cache = getattr(getattr(dispatcher, "_cache", None), "_cache_file", None)
        if cache is not None:
            found[name] = cache._source_stamp
    return found
