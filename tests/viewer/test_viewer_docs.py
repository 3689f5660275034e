"""The viewer's documented snippet (docs/viewer.md, also the README section) and its example
run as written, and what they write is what they say."""

from __future__ import annotations

import importlib.util
import re
from pathlib import Path

import numpy as np
import pytest

from srsik.viewer import load_run

pytest.importorskip("viser", reason="viser (srsik[view]) is missing")
ROOT = Path(__file__).resolve().parents[2]
SNIPPETS = re.findall(r"```python\n(.*?)```", (ROOT / "docs" / "viewer.md").read_text(), re.S)


def test_the_quick_start_snippet_runs_and_writes_both_files(tmp_path, monkeypatch) -> None:
    assert len(SNIPPETS) == 1
    monkeypatch.chdir(tmp_path)
    namespace: dict = {}
    exec(compile(SNIPPETS[0], "docs/viewer.md quick start", "exec"), namespace)
    timeline = load_run(tmp_path / "through_the_elbow.npz")
    assert np.array_equal(timeline.q, namespace["run"].q)
    assert timeline.s4.min() < 0 < timeline.s4.max()  # it does pass full extension
    html = (tmp_path / "through_the_elbow.html").read_text()
    assert "window.__VISER_EMBED_DATA__=" in html


def test_the_example_passes_the_elbow_and_writes_a_run_and_a_page(tmp_path, capsys) -> None:
    spec = importlib.util.spec_from_file_location(
        "view_through_the_elbow", ROOT / "examples" / "view_through_the_elbow.py"
    )
    assert spec is not None and spec.loader is not None
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    files = module.main(tmp_path, duration=1.5, dt=1e-2)
    out = capsys.readouterr().out
    crossing = float(out.split("S4 = 0 crossings (s): ")[1].split()[0].rstrip(","))
    assert 0.95 < crossing < 1.1
    assert load_run(files["run"]).time[-1] == pytest.approx(1.5)
    assert files["html"].stat().st_size > 0.5e6
