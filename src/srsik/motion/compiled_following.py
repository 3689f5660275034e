"""The path follower's rates and RK4 step, compiled, for the shipped flange paths.

:func:`compiled_rates` returns a :class:`CompiledRates` where it applies: the solver's backend
is compiled, the speed a constant and the path a :class:`srsik.paths.flange.StraightPath`,
:class:`~srsik.paths.flange.ArcPath`, :class:`~srsik.paths.flange.SplinePath` or a
:class:`~srsik.paths.flange.CompositePath` of them. It evaluates, in
:mod:`srsik._kernels.follow_kernels`, the twins of
:meth:`srsik.motion.following.PathFollower.rates` (the SC rule, and the path-factor rule
inside a tangent window) and of :func:`srsik.motion.integrator.rk4_step` over them, the same
results to ~1e-13; this module packs the path, the settings, the mode and the solver
parameters into the arrays the kernels read (:mod:`srsik._kernels.follow_layout`).

What stays in Python (:mod:`srsik.motion.following`): the events, the splits of a step and the
mode changes; a solve the kernels hand back (it reports or raises), and any other path or
speed profile.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence

import numpy as np

from srsik import _kernels as compiled
from srsik._kernels import follow_layout
from srsik._kernels import layout as results_layout
from srsik.model.arm import SRSArm
from srsik.motion.modes import FollowMode
from srsik.paths.boundary import TangentWindow
from srsik.paths.flange import ArcPath, CompositePath, FlangePath, SplinePath, StraightPath
from srsik.solvers.singularity_consistent import SingularityConsistentSolver

__all__ = ["CompiledRates", "compiled_rates"]

#: The path segments the kernels evaluate (alone or joined in a CompositePath).
COMPILED_SEGMENTS = (StraightPath, ArcPath, SplinePath)

#: The most nodes of a tangent window's factor the kernels take.
MAX_WINDOW_NODES = 4


def compiled_forms(path: FlangePath) -> tuple[list[dict[str, object]], np.ndarray] | None:
    """The segments' ``compiled_form()`` and their offsets in s of a path the compiled
    follower evaluates (the shipped segments, alone or in a CompositePath of them), or None."""
    if type(path) in COMPILED_SEGMENTS:
        return [path.compiled_form()], np.array([path.s_start, path.s_end])  # type: ignore[attr-defined]
    if type(path) is CompositePath and all(
        type(segment) in COMPILED_SEGMENTS for segment in path.segments
    ):
        offsets = np.concatenate([[0.0], path.corners, [path.s_end]])
        return [segment.compiled_form() for segment in path.segments], offsets  # type: ignore[attr-defined]
    return None


def compiled_rates(
    solver: SingularityConsistentSolver,
    path: FlangePath,
    speed: float | Callable[[float], float],
    windows: tuple[TangentWindow, ...],
    turning: Sequence[float],
    *,
    gain: float,
    pass_tolerance: float,
    threshold: float,
) -> CompiledRates | None:
    """The compiled rates and step of a follower, where they apply: the solver's backend is
    compiled, ``speed`` a number (ds/dt) and ``path`` made of the shipped segments, each
    tangent window's factor of at most :data:`MAX_WINDOW_NODES` nodes (else None).

    ``windows`` and ``turning`` (s of the turning contacts): the follower's; ``gain`` (1/s)
    and ``pass_tolerance`` (in s): as :class:`srsik.motion.following.PathFollower` takes them;
    ``threshold``: the |S4| of the SC region's edge (``region_threshold(solver.n)``).
    """
    forms = compiled_forms(path)
    if solver.backend != "compiled" or callable(speed) or forms is None:
        return None
    if any(len(window.factor.compiled_form()["nodes"]) > MAX_WINDOW_NODES for window in windows):  # type: ignore[arg-type]
        return None
    return CompiledRates(
        solver,
        path,
        float(speed),
        (windows, turning),
        forms,
        gain=gain,
        pass_tolerance=pass_tolerance,
        threshold=threshold,
    )


def _is_vector(q: object) -> bool:
    """Whether q is a writable, contiguous float64 array (7,): what the compiled rates are
    compiled for (another layout would compile them again)."""
    return (
        isinstance(q, np.ndarray)
        and q.dtype == np.float64
        and q.shape == (7,)
        and q.flags.c_contiguous
        and q.flags.writeable
    )


class CompiledRates:
    """The follower's rates and RK4 step, compiled (:mod:`srsik._kernels.follow_kernels`): the
    twins of :meth:`srsik.motion.following.PathFollower.rates` and of
    :func:`srsik.motion.integrator.rk4_step` over it, for the shipped paths and a constant
    speed. A call returns None where the Python path must take over (it reports or raises
    there).

    Args:
        solver: The follower's SC solver (its arm, n, regularization and limits).
        path: The flange path (:func:`compiled_forms` gives ``forms`` of it).
        speed: The constant ds/dt.
        contacts: (the follower's tangent windows, s of its turning contacts).
        forms: :func:`compiled_forms` of the path.
        gain, pass_tolerance, threshold: The follower's (:meth:`refresh` reads them again).
    """

    def __init__(
        self,
        solver: SingularityConsistentSolver,
        path: FlangePath,
        speed: float,
        contacts: tuple[tuple[TangentWindow, ...], Sequence[float]],
        forms: tuple[list[dict[str, object]], np.ndarray],
        *,
        gain: float,
        pass_tolerance: float,
        threshold: float,
    ) -> None:
        (windows, turning), arm = contacts, solver.arm
        self.kernels = compiled.load_follow()
        self.windows = {id(window): k for k, window in enumerate(windows)}
        factors = [window.factor.compiled_form() for window in windows]
        self.path = (*follow_layout.path_table(*forms), follow_layout.window_table(factors))
        self._geometry = (arm, path, speed)
        self.settings = _settings(*self._geometry, gain, pass_tolerance, threshold)

        def parameters(rule: str, sign: int) -> np.ndarray:
            return compiled.step_parameters(
                arm,
                rule=rule,
                n=solver.n,
                elbow_sign=sign,
                regularization=solver.regularization,
                limits=solver.limits,
            )

        path_factor = parameters("path_factor", 1)
        self.parameters = {
            sign: (parameters("singularity_consistent", sign), path_factor) for sign in (1, -1)
        }
        self.turning = np.array(turning, dtype=float)
        self._unresolved: tuple[frozenset[float], np.ndarray] = (frozenset(), self.turning)

    def refresh(self, gain: float, pass_tolerance: float, threshold: float) -> None:
        """Read the follower's gain (1/s), pass tolerance (in s) and SC threshold again (at the
        start of a run)."""
        self.settings = _settings(*self._geometry, gain, pass_tolerance, threshold)

    def _mode(self, mode: FollowMode) -> tuple[np.ndarray, bool, int, int, float, float]:
        """The mode as the kernels read it (``follow_kernels.follow_rates``)."""
        turning = self.turning
        if turning.size:
            if self._unresolved[0] != mode.passed:
                left = [c for c in self.turning if c not in mode.passed]
                self._unresolved = (frozenset(mode.passed), np.array(left, dtype=float))
            turning = self._unresolved[1]
        segment = -1 if mode.segment is None else mode.segment
        window = -1 if mode.window is None else self.windows[id(mode.window)]
        return turning, mode.ends, segment, window, float(mode.sigma), float(mode.direction)

    def rates(
        self, q: np.ndarray, s: float, mode: FollowMode
    ) -> tuple[int, np.ndarray, np.ndarray] | None:
        """(status, d[q, s]/dt (8,), the solve's results) at joints q (7,) rad and path
        parameter s, or None (the Python path; also for a q that is not a writable,
        contiguous float64 array); status SOLVER: the rates are for the solver to finish
        (``follow_layout.SOLVER``)."""
        if not _is_vector(q):
            return None
        results, rates = np.empty(results_layout.OUTPUT_SIZE), np.empty(8)
        status: int = self.kernels.follow_rates(
            q,
            s,
            self.path,
            self.settings,
            self._mode(mode),
            self.parameters[mode.branch],
            results,
            rates,
        )
        return None if status == follow_layout.PYTHON else (status, rates, results)

    def pose_errors(self, qs: np.ndarray, ss: np.ndarray) -> np.ndarray:
        """:func:`srsik.motion.following.pose_error` of the path's pose at each s (N,)
        against the flange at each q (N, 7), (N, 6)."""
        errors = np.empty((len(qs), 6))
        self.kernels.pose_errors(qs, ss, self.path, self.settings, self.parameters[1][0], errors)
        return errors

    def rk4(
        self, x: np.ndarray, h: float, k1: np.ndarray, mode: FollowMode
    ) -> tuple[np.ndarray, np.ndarray] | None:
        """(the RK4 step's end state (8,), its last stage's results), or None (Python)."""
        results, x_next = np.empty(results_layout.OUTPUT_SIZE), np.empty(8)
        status = self.kernels.follow_rk4(
            x,
            h,
            k1,
            self.path,
            self.settings,
            self._mode(mode),
            self.parameters[mode.branch],
            results,
            x_next,
        )
        return None if status else (x_next, results)


def _settings(
    arm: SRSArm,
    path: FlangePath,
    speed: float,
    gain: float,
    pass_tolerance: float,
    threshold: float,
) -> np.ndarray:
    """The follower's settings array (``srsik._kernels.follow_layout``)."""
    st = np.zeros(follow_layout.SETTINGS_SIZE)
    st[follow_layout.PATH_START], st[follow_layout.PATH_END] = path.s_start, path.s_end
    st[follow_layout.SPEED], st[follow_layout.GAIN] = speed, gain
    st[follow_layout.PASS_TOLERANCE] = pass_tolerance
    st[follow_layout.COMPOSITE] = 1.0 if type(path) is CompositePath else 0.0
    tool = None if arm.tool_pose is None else np.array(arm.tool_pose, dtype=float)
    for flag, index, matrix in (
        (follow_layout.HAS_TIP, follow_layout.TIP, arm.tip_rotation),
        (follow_layout.HAS_TOOL, follow_layout.TOOL, tool),
        (follow_layout.HAS_BASE, follow_layout.BASE, arm.base_pose),
    ):
        if matrix is not None:
            values = np.array(matrix, dtype=float).ravel()
            st[flag], st[index : index + values.size] = 1.0, values
    if tool is not None:
        inverse = np.eye(4)
        inverse[:3, :3] = tool[:3, :3].T
        inverse[:3, 3] = -tool[:3, :3].T @ tool[:3, 3]
        st[follow_layout.TOOL_INVERSE : follow_layout.TOOL_INVERSE + 16] = inverse.ravel()
    st[follow_layout.SHOULDER : follow_layout.SHOULDER + 3] = arm.shoulder
    st[follow_layout.PRODUCT] = arm.d_se * arm.d_ew
    st[follow_layout.OUTER_SQUARED] = arm.outer_reach**2
    st[follow_layout.INNER_SQUARED] = arm.inner_reach**2
    st[follow_layout.THRESHOLD] = threshold
    st.flags.writeable = False
    return st
