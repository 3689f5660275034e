"""The command line: ``srsik reproduce`` writes its report, ``srsik selfcheck`` passes, a bad
argument is a message and exit status 2, not a traceback."""

from __future__ import annotations

import subprocess
import sys

import pytest

from srsik.cli import main
from srsik.solvers.selfcheck import run_selfcheck


def test_reproduce_prints_where_the_report_is(tmp_path, capsys):
    assert main(["reproduce", "--out", str(tmp_path / "out"), "--dt", "0.05", "--no-gif"]) == 0
    out = capsys.readouterr().out
    assert "Report written to" in out and str(tmp_path / "out") in out
    assert "Experiment A" in out and "Experiment B" in out
    report = (tmp_path / "out" / "report.md").read_text()
    details = (tmp_path / "out" / "details.md").read_text()
    assert "J qdot = b twist" in details and "FAIL" not in report + details


def test_selfcheck_measures_and_passes():
    results = run_selfcheck(samples=40, seed=3)
    assert all(r.passed for r in results)
    assert all(r.samples > 10 for r in results)
    # The checks measure something: the finite-difference error is non-zero but small.
    assert 0.0 < results[0].worst < 1e-8


def test_module_entry_point():
    done = subprocess.run(
        [sys.executable, "-m", "srsik", "selfcheck", "--samples", "20"],
        capture_output=True,
        text=True,
        check=False,
    )
    assert done.returncode == 0, done.stderr
    assert "| check |" in done.stdout


@pytest.mark.parametrize(
    ("argv", "message"),
    [
        (["bench", "--samples", "0", "--skip-batch"], "srsik bench: samples=0"),
        (["bench", "--rounds", "-1", "--skip-batch"], "srsik bench: rounds=-1"),
        (["selfcheck", "--samples", "0"], "srsik selfcheck: samples=0"),
        (["selfcheck", "--seed", "-1", "--samples", "5"], "srsik selfcheck: seed=-1"),
        (["bench", "--seed", "-1", "--skip-batch"], "srsik bench: seed=-1"),
    ],
)
def test_a_bad_argument_is_a_message_and_status_2(argv, message, capsys):
    assert main(argv) == 2
    captured = capsys.readouterr()
    assert message in captured.err and "Traceback" not in captured.err


def test_version_and_defaults_in_help(capsys):
    from srsik import __version__

    with pytest.raises(SystemExit) as done:
        main(["--version"])
    assert done.value.code == 0 and capsys.readouterr().out.strip() == f"srsik {__version__}"
    for command, default in (
        ("reproduce", "(default: 0.002)"),
        ("selfcheck", "(default: 300)"),
        ("bench", "(default: 10)"),
    ):
        with pytest.raises(SystemExit):
            main([command, "--help"])
        assert default in capsys.readouterr().out, command


def test_selfcheck_takes_an_arm(capsys):
    assert main(["selfcheck", "--arm", "iiwa14", "--samples", "15", "--seed", "2"]) == 0
    out = capsys.readouterr().out
    assert "Self-check of KUKA" in out and "FAIL" not in out and out.count("| pass |") == 4
    assert main(["selfcheck", "--arm", "ur5", "--samples", "5"]) == 2
    assert "srsik selfcheck: arm='ur5'" in capsys.readouterr().err
    assert main(["selfcheck", "--arm", "robot.urdf", "--samples", "5"]) == 2
    assert "--base, --tip" in capsys.readouterr().err
