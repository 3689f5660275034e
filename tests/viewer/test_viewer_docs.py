"""The viewer's example (examples/view_through_the_elbow.py) runs as docs/viewer.md describes
it, and what it writes is what it says (the page's snippets run in tests/test_docs_snippets.py)."""

from __future__ import annotations

import importlib.util
from pathlib import Path

import pytest

from srsik.viewer import load_run

pytest.importorskip("viser", reason="viser (srsik[view]) is missing")
ROOT = Path(__file__).resolve().parents[2]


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
