"""``srsik reproduce`` end to end with a coarse step: every promised file, plain JSON."""

from __future__ import annotations

import contextlib
import io
import json
import re
from html.parser import HTMLParser

import pytest

from srsik.cli import main

#: What ``srsik reproduce`` printed on stderr while the module's report was made.
PROGRESS: list[str] = []


@pytest.fixture(scope="module")
def report_folder(tmp_path_factory):
    out = tmp_path_factory.mktemp("report")
    stderr = io.StringIO()
    with contextlib.redirect_stderr(stderr):
        assert main(["reproduce", "--out", str(out), "--dt", "0.02", "--jobs", "2"]) == 0
    PROGRESS.append(stderr.getvalue())
    return out


class _Text(HTMLParser):
    """The visible text of an HTML page (no tags, no attributes, no style)."""

    def __init__(self) -> None:
        super().__init__()
        self.parts: list[str] = []
        self._skip = False

    def handle_starttag(self, tag, attrs):
        self._skip = tag in ("style", "script")

    def handle_endtag(self, tag):
        self._skip = False

    def handle_data(self, data):
        if not self._skip:
            self.parts.append(data)


def visible_text(html: str) -> str:
    parser = _Text()
    parser.feed(html)
    return "".join(parser.parts)


def test_report_files_exist(report_folder):
    for name in ("report.md", "report.html", "metrics.json"):
        assert (report_folder / name).stat().st_size > 1000
    figures = sorted(p.name for p in (report_folder / "figures").iterdir())
    assert "A_time_series.png" in figures and "B_wrist_paths.png" in figures
    assert "A_animation.gif" in figures and "B_animation.gif" in figures
    assert len(list((report_folder / "trajectories").glob("*.npz"))) == 16
    assert "C_comparison.png" in figures and "D_wrist_paths.png" in figures


def test_metrics_json_has_every_method_with_plain_numbers(report_folder):
    text = (report_folder / "metrics.json").read_text()
    assert "NaN" not in text and "Infinity" not in text
    metrics = json.loads(text)
    a, b = metrics["experiments"]["A"], metrics["experiments"]["B"]
    assert set(a["methods"]) >= {"srsik SC (n=2)", "pseudoinverse", "DLS fixed (lambda=0.05)"}
    assert "srsik path factor (positioning)" in b["methods"]
    sc = a["methods"]["srsik SC (n=2)"]
    for key in (
        "crossing_times_s",
        "max_linear_error_to_line_rad",
        "max_linear_error_against_scaled_rad",
        "linear_backwards_fraction",
        "gets_through",
        "max_path_deviation_m",
        "peak_joint_rate_rad_s",
        "time_in_singular_region_s",
    ):
        assert key in sc
    assert a["paper"]["crossing_times_s"] == [3.63, 7.6]
    assert metrics["dt_s"] == 0.02
    # The convergence reruns at 2 dt: srsik in both experiments, the pseudoinverse in B.
    assert set(a["coarse_step"]) == {"srsik SC (n=2)"}
    assert set(b["coarse_step"]) == {"srsik path factor (positioning)", "pseudoinverse"}
    assert b["methods"]["srsik path factor (positioning)"]["max_angular_error_to_line_rad"] is None


def test_report_tables_and_embedded_figures(report_folder, capsys):
    markdown = (report_folder / "report.md").read_text()
    details = (report_folder / "details.md").read_text()
    assert "| paper |" in details and "| srsik SC (n=2) |" in markdown
    assert "![" in markdown and "figures/A_time_series.png" in markdown
    html = (report_folder / "report.html").read_text()
    html += (report_folder / "details.html").read_text()
    assert html.count("data:image/png;base64,") >= 17 and "data:image/gif;base64," in html


def test_report_text_quotes_the_measured_numbers(report_folder):
    """The narrative is built from metrics.json: its numbers appear in the text."""
    metrics = json.loads((report_folder / "metrics.json").read_text())
    markdown = (report_folder / "report.md").read_text()
    sc = metrics["experiments"]["A"]["methods"]["srsik SC (n=2)"]
    assert ", ".join(f"{t:.3f}" for t in sc["crossing_times_s"]) in markdown
    pf = metrics["experiments"]["B"]["methods"]["srsik path factor (positioning)"]
    added = pf["max_path_deviation_m"] - pf["initial_path_deviation_m"]
    claim = "adds nothing measurable to that offset"
    assert (claim in markdown) == (added < 1e-8)
    assert "np.float64" not in markdown


def test_bad_arguments_are_reported_before_any_work(tmp_path, capsys):
    for argv in (["--dt", "-0.01"], ["--dt", "20"], ["--jobs", "0"]):
        assert main(["reproduce", "--out", str(tmp_path / "x"), *argv]) == 2
        assert "srsik reproduce:" in capsys.readouterr().err
    blocker = tmp_path / "file"
    blocker.write_text("not a folder")
    assert main(["reproduce", "--out", str(blocker)]) == 2
    assert "not a folder" in capsys.readouterr().err


def test_the_report_has_the_path_following_section(report_folder):
    """Every group's figure, the metrics of every case, and the text's numbers."""
    metrics = json.loads((report_folder / "metrics.json").read_text())
    following = metrics["path_following"]
    assert set(following) == {
        "tangent_circles",
        "inner_tangent_line",
        "tangent_spline",
        "corner",
        "exit",
    }
    markdown = (report_folder / "report.md").read_text()
    markdown += (report_folder / "details.md").read_text()
    assert "### Path following through the elbow boundary" in markdown
    for group in following.values():
        assert (report_folder / group["figure"]).stat().st_size > 10_000
        assert group["figure"] in markdown
    cases = {key: m for group in following.values() for key, m in group["cases"].items()}
    tangent = [m for m in cases.values() if m["contacts"][0]["kind"] == "tangent"]
    with_factor = [m for m in tangent if m["path_factor"]]
    assert len(with_factor) == 5 and all(m["full_speed"] for m in with_factor)
    (alone,) = [m for m in tangent if not m["path_factor"]]  # the SC scale alone stalls
    assert alone["scale_min"] < 0.01 and alone["final_s_m"] < alone["contacts"][0]["s_m"]
    assert "5 of 5 tangent paths" in markdown
    assert cases["corner_hold"]["held_at_s"] is not None
    assert f"held from t = {cases['corner_hold']['held_at_s']:.3f} s" in markdown
    assert [e["kind"] for e in cases["exit_pass"]["events"]] == ["hold"]


def test_the_report_leads_with_the_summary_then_the_paper_then_beyond(report_folder):
    """The result first: the summary table (one row per experiment and method, from
    metrics.json), then the paper's section V, then what goes beyond it."""
    markdown = (report_folder / "report.md").read_text()
    headings = re.findall(r"(?m)^## (.+)$", markdown)
    assert headings[:3] == ["Summary", "The paper's section V", "Beyond the paper"]
    metrics = json.loads((report_folder / "metrics.json").read_text())
    summary = markdown.split("## Summary", 1)[1].split("## The paper's", 1)[0]
    rows = [line for line in summary.splitlines() if line.startswith("| ") and "---" not in line]
    expected = [(k, n) for k, e in metrics["experiments"].items() for n in e["methods"]]
    assert len(rows) == 1 + len(expected)  # the header and one row per run
    for (key, name), row in zip(expected, rows[1:], strict=True):
        m = metrics["experiments"][key]["methods"][name]
        through = ("yes" if m["gets_through"] else "no") if m["status"] == "completed" else ""
        assert row.startswith(f"| {key} (") and f"| {name} |" in row and through in row


def test_detail_tables_are_on_the_linked_details_page(report_folder):
    report = (report_folder / "report.md").read_text()
    details = (report_folder / "details.md").read_text()
    assert (
        "(details.md)" in report
        and 'href="details.html"' in (report_folder / "report.html").read_text()
    )
    assert report.count("\n|---") == 1  # the summary is the report's only table
    assert details.count("\n|---") >= 8 and "| paper |" in details
    assert (report_folder / "details.html").stat().st_size > 100_000  # its figures embedded
    # Every figure is shown once, in the report or on the details page.
    shown = re.findall(r"\]\((figures/[^)]+)\)", report + details)
    assert sorted(shown) == sorted(set(shown))
    assert {p.name for p in (report_folder / "figures").iterdir()} == {
        p.split("/", 1)[1] for p in shown
    }


def test_no_literal_markup_survives_in_the_html(report_folder):
    for page in ("report.html", "details.html"):
        html = (report_folder / page).read_text()
        text = visible_text(html)
        assert "**" not in text and "`" not in text and "](" not in text, page
        assert re.search(r"(?<![\w*])\*[^\s*][^*]*?[^\s*]\*(?![\w*])", text) is None, page
        assert "<em>line</em>" in html or page == "details.html"


def test_the_paper_numbers_belong_to_experiment_a_only(report_folder):
    experiments = json.loads((report_folder / "metrics.json").read_text())["experiments"]
    assert experiments["A"]["paper"]["crossing_times_s"] == [3.63, 7.6]
    assert [key for key, e in experiments.items() if "paper" in e] == ["A"]


def test_progress_says_what_it_compiles_and_shows_each_result_as_it_comes():
    (printed,) = PROGRESS
    assert printed.index("Loading srsik's compiled kernels") < printed.index("Kernels ready")
    ready = printed.index("Kernels ready")
    for key in "ABCD":
        assert ready < printed.index(f"Experiment {key} (")
    assert "simulating 19 runs" in printed and "figures and analysis" in printed


def test_the_viewer_hook_writes_one_page_per_experiment_and_the_report_links_them(report_folder):
    pytest.importorskip("viser", reason="the viewer pages need the view extra (viser)")
    markdown = (report_folder / "report.md").read_text()
    metrics = json.loads((report_folder / "metrics.json").read_text())
    pages = sorted((report_folder / "viewer").glob("*.html"))
    keys = [p.name[0] for p in pages]
    assert "A" in keys and set(keys) <= set(metrics["experiments"])  # A moves all seven joints
    for page in pages:
        assert f"](viewer/{page.name})" in markdown
        assert page.stat().st_size > 100_000  # viser's client and the recording, in one file
