"""The ``follow_*`` examples build their paths on their own, with the public API (a user copies
them); the report builds its cases apart (:mod:`srsik.reproduce.cases`). Each example's path
and start configuration must be the report's case: the same poses along the whole path."""

from __future__ import annotations

import importlib.util
from pathlib import Path

import numpy as np
import pytest

import srsik
from srsik.reproduce.cases import report_cases

EXAMPLES = Path(__file__).resolve().parents[2] / "examples"
ARM = srsik.SRSArm.paper()


def _example(name: str):
    spec = importlib.util.spec_from_file_location(name, EXAMPLES / f"{name}.py")
    assert spec is not None and spec.loader is not None
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


def _circle(k: int):
    module = _example("follow_tangent_circles")
    radius, tilt = module.CIRCLES[k]
    direction, tangent = [0.6, 0.3, 0.74], [0.3, -1.0, 0.2]
    return module.tangent_circle(
        ARM, radius, direction, tangent, tilt=tilt, angle_before=1.4, angle_after=1.4
    )


def _spline():
    module = _example("follow_tangent_spline")
    return module.tangent_spline(ARM, np.array(module.WAYPOINTS) + ARM.shoulder, module.TURNS)


#: Report case key -> the example's call that builds it.
BUILT_BY_EXAMPLES = {
    "tangent_circle_1": lambda: _circle(0),
    "tangent_circle_2": lambda: _circle(1),
    "tangent_circle_3": lambda: _circle(2),
    "inner_tangent_line": lambda: _example("follow_inner_tangent_line").inner_tangent_line(
        ARM, [0.8, -0.5, 0.1], [0.4, 0.7, -0.3]
    ),
    "tangent_spline": _spline,
    "corner_reflect": lambda: _example("follow_corner_policies").corner_path(
        ARM, [0.6, 0.3, 0.74], [0.0, 0.0, 1.0]
    ),
    "exit_reflect": lambda: _example("follow_exit_policies").exit_line(ARM, [0.5, -0.6, 0.6]),
}


@pytest.mark.parametrize("key", list(BUILT_BY_EXAMPLES))
def test_the_example_builds_the_reports_case(key):
    case = {case.key: case for case in report_cases()}[key]
    path, q0 = BUILT_BY_EXAMPLES[key]()
    assert type(path) is type(case.path)
    ends = (case.path.s_start, case.path.s_end)
    assert (path.s_start, path.s_end) == pytest.approx(ends, rel=0.0, abs=1e-12)
    np.testing.assert_allclose(q0, case.q0, rtol=0.0, atol=1e-12)
    for s in np.linspace(case.path.s_start, case.path.s_end, 101):
        np.testing.assert_allclose(path.pose(s), case.path.pose(s), rtol=0.0, atol=1e-12)
        np.testing.assert_allclose(path.tangent(s), case.path.tangent(s), rtol=0.0, atol=1e-12)


def test_the_policy_groups_run_one_path():
    """The corner and exit groups run one path under each policy, so the check of their
    first case above covers all three."""
    cases = report_cases()
    for group in ("corner_", "exit_"):
        paths = [case.path for case in cases if case.key.startswith(group)]
        assert len(paths) == 3
        assert all(p is paths[0] for p in paths)


def test_an_unknown_group_is_refused():
    with pytest.raises(srsik.exceptions.InvalidParameterError, match="group='circles'"):
        report_cases("circles")
