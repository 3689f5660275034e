"""Every named stage of the compiled kernels against its numpy twin, on the same inputs.

``srsik._kernels.kernels`` builds its steps from stages, each documented as the twin of a
reference function (``srsik.model.state``, ``srsik.method.decomposition``, ``scaling``,
``linalg``, ``limits``). The whole steps are compared in ``test_compiled.py``; here each stage is
called on its own (an njit function is callable from Python, an inlined one too) and compared
with its twin, so a drift shows where it is. The stages take scalars and tuples where the twins
take arrays and an :class:`~srsik.model.state.ArmState`; each test says how the two calls
correspond. The agreement asked for is 1e-12 relative to the size of the values compared (the
largest entry of the vector or group); :data:`WORST` keeps the largest relative difference seen
per stage.
"""

from __future__ import annotations

import ast
import importlib
import inspect
import math
import re
from functools import cache
from pathlib import Path

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

import srsik
from conftest import MAPPED, _rigid
from srsik import _kernels as compiled
from srsik._kernels import layout
from srsik.exceptions import JointLimitError, UnsupportedConfigurationError
from srsik.method import decomposition, limits, linalg, scaling
from srsik.method.decomposition import DEFAULT_REGULARIZATION
from srsik.method.singularity import singularity_measures
from srsik.model.state import arm_state

kernels = compiled.load()

#: The largest relative difference seen per stage in this run (for reports; see _check).
WORST: dict[str, float] = {}

TOLERANCE = 1e-12
POLICY = limits.LimitPolicy()

ARMS = {
    "paper": srsik.SRSArm.paper(),
    "iiwa14": srsik.SRSArm.kuka_iiwa14(),
    # A base pose and a tool centre point off axis 7 (the kernel's lever to the TCP).
    "iiwa14_base_tool": srsik.SRSArm.kuka_iiwa14(
        base_pose=_rigid(0.7, [1.0, 2.0, 3.0], [0.5, -0.2, 0.1])
    ).with_tool(_rigid(0.9, [1.0, -2.0, 0.5], [0.1, 0.0, 0.15])),
    # Mixed joint signs, offsets, a tip rotation, a base pose and a tool.
    "mapped_tool": MAPPED.with_tool(_rigid(-0.4, [0.3, 1.0, -1.0], [-0.05, 0.08, 0.2])),
    # d3 == d5: near the folded arm r_s -> 0 and the planar filter acts.
    "iiwa7": srsik.SRSArm.kuka_iiwa7(),
}
#: Arms with joint limits, some joints without one (inf), for the limit stages.
LIMITED_ARMS = {
    "iiwa14": ARMS["iiwa14"],
    "iiwa14_base_tool": ARMS["iiwa14_base_tool"],
    "positions_only": srsik.SRSArm(
        d_bs=0.3,
        d_se=0.4,
        d_ew=0.35,
        d_wf=0.1,
        joint_signs=(1, -1, 1, -1, 1, 1, -1),
        position_limits=((-2.5, 2.0), (-math.inf, math.inf), (-1.5, 2.9), (-2.0, 2.0))
        + ((-math.inf, math.inf), (-2.0, 2.0), (-3.0, 3.0)),
    ),
    "rates_only": srsik.SRSArm(
        d_bs=0.3,
        d_se=0.4,
        d_ew=0.35,
        d_wf=0.1,
        velocity_limits=(1.0, 1.5, math.inf, 2.0, 2.5, 3.0, math.inf),
    ),
}


# ------------------------------------------------------------------------------ helpers
def _check(stage: str, fast: object, reference: object, tolerance: float = TOLERANCE) -> None:
    """fast == reference to ``tolerance`` relative to the largest entry (NaN where NaN)."""
    fast_values = np.asarray(fast, dtype=float).ravel()
    reference_values = np.asarray(reference, dtype=float).ravel()
    assert fast_values.shape == reference_values.shape, stage
    assert np.array_equal(np.isnan(fast_values), np.isnan(reference_values)), stage
    finite = ~np.isnan(reference_values)
    fast_values, reference_values = fast_values[finite], reference_values[finite]
    infinite = np.isinf(reference_values)
    assert np.array_equal(fast_values[infinite], reference_values[infinite]), stage
    fast_values, reference_values = fast_values[~infinite], reference_values[~infinite]
    size = float(np.abs(reference_values).max(initial=0.0))
    difference = float(np.abs(fast_values - reference_values).max(initial=0.0))
    relative = difference / size if size > 0.0 else difference
    WORST[stage] = max(WORST.get(stage, 0.0), relative)
    assert relative <= tolerance, (stage, relative, fast_values, reference_values)


def _model_configurations(count: int, seed: int) -> np.ndarray:
    """Random model angles; a share of them on or near every singular set."""
    rng = np.random.default_rng(seed)
    model = rng.uniform(-3.0, 3.0, (count, 7))
    small = (0.0, 1e-12, -1e-8, 1e-4)
    for row, m in enumerate(model):
        case = row % 10
        if case == 1:  # stretched, S4 = 0 and around it
            m[3] = rng.choice(small)
        elif case == 2:  # folded, S4 = 0 at q4 = +-pi (d3 == d5: r_s -> 0, planar filter)
            m[3] = rng.choice([math.pi, -math.pi]) + rng.choice(small + (-1e-3, 5e-3))
        elif case == 3:  # the wrist singularity S6 = 0
            m[5] = rng.choice(small)
        elif case == 4:  # S2 = 0 (the swivel column of J-bar_omega vanishes)
            m[1] = rng.choice([0.0, math.pi]) + rng.choice(small)
        elif case == 5:  # near the internal shoulder singularity S2 = C3 = 0 (shoulder filter)
            m[1], m[2] = 1e-3 * rng.normal(), math.pi / 2 + 1e-3 * rng.normal()
        elif case == 6:  # near the north pole S2 = S4 = 0
            m[1], m[3] = 1e-3 * rng.normal(), 1e-3 * rng.normal()
        elif case == 7:  # near S6 = C5 = 0 (wrist filter)
            m[5], m[4] = 1e-3 * rng.normal(), math.pi / 2 + 1e-3 * rng.normal()
        elif case == 8:  # S6 = 0 next to S2 = 0: J-bar_omega's kernel nearly a plane
            m[1], m[5] = rng.choice([1e-10, -1e-7, 1e-4]), 0.0
        elif case == 9:  # S6 = S2 = 0: J-bar_omega's kernel a plane
            m[1], m[5] = 0.0, 0.0
    return model


def _robot(arm: srsik.SRSArm, model: np.ndarray) -> np.ndarray:
    """Robot angles of model angles (the inverse of SRSArm.to_model; signs are +-1)."""
    return (model - np.array(arm.joint_offsets)) * np.array(arm.joint_signs)


@cache
def _parameters(name: str, rule: str = "singularity_consistent", n: int = 2) -> np.ndarray:
    """The parameter vector p a SingularityConsistentSolver(arm, rule, n) hands its step."""
    arm = ARMS.get(name) or LIMITED_ARMS[name]
    return compiled.step_parameters(
        arm,
        rule=rule,
        n=n,
        elbow_sign=1,
        regularization=DEFAULT_REGULARIZATION,
        limits=POLICY,
    )


@cache
def _states(name: str) -> tuple[tuple[np.ndarray, object, object], ...]:
    """(robot q, reference ArmState, KernelState) where both accept q (the refusals are
    compared in the arm_state test)."""
    arm, p = ARMS[name], _parameters(name)
    states = []
    for q in _robot(arm, _model_configurations(100, seed=len(name))):
        status, state = kernels.arm_state(q, p)
        try:
            reference = arm_state(arm, q)
            decomposition.check_self_motion_defined(reference)
        except UnsupportedConfigurationError:
            continue
        assert status == layout.OK
        states.append((q, reference, state))
    assert len(states) > 80
    return tuple(states)


def _all_states():
    for name in ARMS:
        for q, reference, state in _states(name):
            yield name, q, reference, state


def _flags(planar: bool, shoulder: bool, wrist: bool = False) -> tuple[str, ...]:
    """The reference's ``regularized`` names of the kernel's flags."""
    names = (("planar", planar), ("shoulder", shoulder), ("wrist", wrist))
    return tuple(name for name, acted in names if acted)


def _flange_twist(arm, reference, twist: np.ndarray) -> np.ndarray:
    """The reference's input for a model-frame twist given at the TCP: the flange twist
    v_f = v - omega x tool_lever (the kernel takes the TCP twist with the lever to the TCP)."""
    lever = arm.tool_lever(reference.flange_rotation)
    if lever is None:
        return twist
    return np.concatenate([twist[:3] - np.cross(twist[3:], lever), twist[3:]])


# --------------------------------------------------------------------------- the arm's state
STATUS_OF_KIND = {
    "wrist_at_shoulder": layout.WRIST_AT_SHOULDER,
    "north_pole": layout.SELF_MOTION_UNDEFINED,
    "internal": layout.SELF_MOTION_UNDEFINED,
}


def _assert_state_is_the_reference(stage, state, reference, arm) -> None:
    # KernelState's scalars against ArmState's arrays, group by group (each in one unit).
    width = reference.q.shape[0]
    trig = [state.s2, state.c2, state.s3, state.c3, state.s4, state.c4]
    trig += [state.s5, state.c5, state.s6, state.c6]
    expected = [reference.sin[1], reference.cos[1], reference.sin[2], reference.cos[2]]
    expected += [reference.sin[3], reference.cos[3]]
    if width == 7:
        expected += [reference.sin[4], reference.cos[4], reference.sin[5], reference.cos[5]]
    else:
        expected += [math.nan] * 4
    _check(stage, trig, expected)
    _check(stage, state.r_s, reference.r_s)
    angles = (state.sin_alpha, state.cos_alpha, state.sin_beta, state.cos_beta)
    _check(stage, angles[:2], (reference.sin_alpha, reference.cos_alpha))
    _check(stage, angles[2:], (reference.sin_beta, reference.cos_beta))
    self_motion = (state.n0, state.n1, state.n2, 0.0, state.self_motion_norm)
    _check(stage, self_motion, (*reference.self_motion, reference.self_motion_norm))
    # D = |n_sm|^2, relative to the size of n_sm's entries squared.
    size = max(float(np.abs(reference.self_motion).max()) ** 2, 1e-300)
    _check(stage, state.self_motion_gram / size, reference.self_motion_gram / size)
    rotation = (state.r00, state.r01, state.r02, state.r10, state.r11, state.r12)
    rotation += (state.r20, state.r21, state.r22)
    _check(stage, rotation, reference.shoulder_rotation.ravel())
    # The columns x_w, y_w, z_w = e_z of {W} (eq. 6).
    frame = (state.xw0, state.xw1, state.xw2, state.yw0, state.yw1, state.yw2)
    frame += (state.ez0, state.ez1, state.ez2)
    _check(stage, frame, reference.wrist_frame.T.ravel())


def test_arm_state_is_the_reference_one_and_refuses_where_it_refuses():
    # kernels.arm_state(q, p) -> (status, KernelState); srsik.model.state.arm_state(arm, q)
    # -> ArmState, raising where the kernel's status is WRIST_AT_SHOULDER, and
    # check_self_motion_defined raising where it is SELF_MOTION_UNDEFINED. The iiwa 7
    # (d3 == d5) puts the wrist at the shoulder when folded exactly.
    refused = compared = 0
    for name, arm in ARMS.items():
        p = compiled.step_parameters(
            arm,
            rule="singularity_consistent",
            n=2,
            elbow_sign=1,
            regularization=DEFAULT_REGULARIZATION,
            limits=None,
        )
        model = _model_configurations(100, seed=3 + len(name))
        model[::17, 3] = math.pi  # folded exactly
        model[::19, 1:4] = 0.0  # the north pole exactly
        model[::23, 1], model[::23, 2] = 0.0, math.pi / 2  # the internal singularity exactly
        for q in _robot(arm, model):
            for width in (7, 4):
                status, state = kernels.arm_state(np.ascontiguousarray(q[:width]), p)
                try:
                    reference = arm_state(arm, q[:width])
                    decomposition.check_self_motion_defined(reference)
                except UnsupportedConfigurationError as error:
                    assert status == STATUS_OF_KIND[error.kind], (name, q)
                    refused += 1
                    continue
                assert status == layout.OK, (name, q)
                _assert_state_is_the_reference("arm_state", state, reference, arm)
                compared += 1
    assert refused >= 10 and compared > 600


@settings(max_examples=200, deadline=None)
@given(st.lists(st.floats(-7.0, 7.0), min_size=7, max_size=7))
def test_arm_state_is_the_reference_one_property(q):
    arm, p = ARMS["mapped_tool"], _parameters("mapped_tool")
    q = np.array(q)
    status, state = kernels.arm_state(q, p)
    try:
        reference = arm_state(arm, q)
        decomposition.check_self_motion_defined(reference)
    except UnsupportedConfigurationError as error:
        assert status == STATUS_OF_KIND[error.kind]
        return
    assert status == layout.OK
    _assert_state_is_the_reference("arm_state", state, reference, arm)


def test_model_angle_is_the_arms_to_model():
    # kernels._model_angle(q, p, i, mapped) is entry i of SRSArm.to_model(q).
    for name, arm in ARMS.items():
        p = _parameters(name)
        mapped = p[layout.HAS_JOINT_MAP] != 0.0
        for q, _, _ in _states(name)[:20]:
            fast = [kernels._model_angle(q, p, i, mapped) for i in range(7)]
            _check("_model_angle", fast, arm.to_model(q))


def test_flange_lever_is_the_references_lever_to_the_tcp():
    # kernels.flange_lever: p_f - p_w of the ArmState, plus SRSArm.tool_lever with a tool.
    for name, q, reference, state in _all_states():
        arm, p = ARMS[name], _parameters(name)
        expected = reference.flange_position - reference.wrist_center
        tool = arm.tool_lever(reference.flange_rotation)
        if tool is not None:
            expected = expected + tool
        _check("flange_lever", kernels.flange_lever(state, q, p), expected)


def test_vector_maps_are_the_arms_own():
    rng = np.random.default_rng(1)
    for name, arm in ARMS.items():
        p = _parameters(name)
        for vector in rng.normal(size=(20, 3)):
            _check(
                "vector_to_model", kernels.vector_to_model(p, *vector), arm.vector_to_model(vector)
            )
            fast = kernels.vector_from_model(p, *vector)
            _check("vector_from_model", fast, arm.vector_from_model(vector))


# ----------------------------------------------------------------- scalar stages (linalg, 17)
@settings(max_examples=300, deadline=None)
@given(
    q4=st.one_of(
        st.floats(-10.0, 10.0),
        st.sampled_from([0.0, -0.0, math.pi, -math.pi, 2 * math.pi]).flatmap(
            lambda k: st.floats(-1e-6, 1e-6).map(lambda d: k + d)
        ),
    ),
    n=st.integers(1, scaling.MAX_REGION_ORDER),
)
def test_sc_factors_are_the_reference_ones(q4, n):
    # kernels.sc_factors(s4, c4, n, threshold) takes the region's eps = region_threshold(n)
    # precomputed (p[REGION_THRESHOLD]); scaling.sc_factors(s4, c4, n) derives it.
    s4, c4 = math.sin(q4), math.cos(q4)
    fast = kernels.sc_factors(s4, c4, n, scaling.region_threshold(n))
    reference = scaling.sc_factors(s4, c4, n)
    _check("sc_factors", fast[0], reference[0])
    _check("sc_factors", fast[1], reference[1])


def test_sc_factors_are_the_reference_ones_at_the_regions_edge():
    # At |S4| = eps the kernel switches to sgn(S4), 1/|S4| on S4 alone and the reference on
    # the angle delta from atan2: on either side of the edge, a few ulps away, both agree.
    for n in range(1, scaling.MAX_REGION_ORDER + 1):
        edge = math.pi / 2 ** (n + 1)
        for k in (0.0, math.pi, -math.pi):
            for sign in (1.0, -1.0):
                q4 = k + sign * edge
                for offset in range(-4, 5):
                    angle = q4 + offset * math.ulp(q4)
                    s4, c4 = math.sin(angle), math.cos(angle)
                    fast = kernels.sc_factors(s4, c4, n, scaling.region_threshold(n))
                    reference = scaling.sc_factors(s4, c4, n)
                    _check("sc_factors", fast[0], reference[0])
                    _check("sc_factors", fast[1], reference[1])


@settings(max_examples=300, deadline=None)
@given(
    x=st.one_of(st.floats(-1e3, 1e3), st.floats(-1e-6, 1e-6)),
    threshold=st.floats(1e-12, 1.0),
)
def test_filtered_reciprocal_is_the_reference_one(x, threshold):
    fast = kernels.filtered_reciprocal(x, threshold)
    reference = linalg.filtered_reciprocal(x, threshold)
    assert fast[1] == reference[1]
    _check("filtered_reciprocal", fast[0], reference[0])


def _assert_same_singular_vectors(stage, fast_vt, reference_vt, sigma, scale):
    """Right singular vectors equal up to the SVD's freedom: the sign of a row of a distinct
    singular value, and any basis of the kernel (the rows of sigma ~ 0 and beyond the rank)."""
    rank = sigma.shape[0]
    null = [r for r in range(rank) if sigma[r] <= 1e-9 * scale] + list(range(rank, 4))
    for r in range(rank):
        if r in null:
            continue
        gaps = [abs(sigma[r] - sigma[s]) for s in range(rank) if s != r]
        if min(gaps, default=scale) <= 1e-6 * scale:  # a repeated value: any basis of its plane
            continue
        sign = 1.0 if fast_vt[r] @ reference_vt[r] >= 0.0 else -1.0
        _check(stage, sign * fast_vt[r], reference_vt[r])
    fast_kernel, reference_kernel = fast_vt[null], reference_vt[null]
    _check(stage, fast_kernel.T @ fast_kernel, reference_kernel.T @ reference_kernel)


def test_filtered_pinv_is_the_reference_one():
    # kernels.filtered_pinv(matrix, threshold, rhs) -> (pinv @ rhs, sigma_min, active, V^T);
    # linalg.filtered_pinv(matrix, threshold) -> FilteredPinv(pinv, sigma_min, active, V^T).
    # Both call LAPACK's SVD (numba's and numpy's builds), whose V^T is unique up to a sign
    # per row and the basis of the kernel: compared as such.
    rng = np.random.default_rng(2)
    matrices = []
    for _, _, reference, _ in _all_states():
        if rng.random() < 0.3:
            matrices.append(decomposition.planar_jacobian(reference))
            matrices.append(
                decomposition.wrist_jacobian_with_self_motion(reference, normalized=True)
            )
    for _ in range(40):
        shape = (2, 4) if rng.random() < 0.5 else (3, 4)
        matrix = rng.normal(size=shape)
        if rng.random() < 0.5:  # nearly rank deficient: the filter acts
            u, sigma, vt = np.linalg.svd(matrix, full_matrices=False)
            sigma[-1] *= rng.choice([0.0, 1e-9, 1e-3])
            matrix = (u * sigma) @ vt
        matrices.append(matrix)
    active = 0
    for matrix in matrices:
        for threshold in (0.01, 0.3):
            rhs = rng.normal(size=matrix.shape[0])
            x, sigma_min, acted, vt = kernels.filtered_pinv(matrix, threshold, rhs)
            reference = linalg.filtered_pinv(matrix, threshold)
            assert acted == reference.active
            active += acted
            sigma = np.linalg.svd(matrix, compute_uv=False)
            _check("filtered_pinv", x, reference.pinv @ rhs)
            _check("filtered_pinv", [sigma_min, sigma[0]], [reference.sigma_min, sigma[0]])
            _assert_same_singular_vectors(
                "filtered_pinv", vt, reference.right_singular_vectors, sigma, sigma[0]
            )
    assert active > 40


# ------------------------------------------------------------------- the decomposition
def test_wrist_velocities_are_the_reference_ones():
    # kernels.wrist_velocities(state, lever, v, omega) -> (p_x, p_y, p_z, W omega) for the
    # twist at ``lever`` from the wrist centre (the TCP's, kernels.flange_lever);
    # decomposition.wrist_velocities(state, flange twist) -> (W p-dot, W omega).
    rng = np.random.default_rng(4)
    for name, q, reference, state in _all_states():
        arm, p = ARMS[name], _parameters(name)
        twist = rng.normal(size=6)
        fast = kernels.wrist_velocities(state, kernels.flange_lever(state, q, p), *twist)
        velocity, angular = decomposition.wrist_velocities(
            reference, _flange_twist(arm, reference, twist)
        )
        _check("wrist_velocities", fast[:3], velocity)
        _check("wrist_velocities", fast[3:], angular)


def test_planar_jacobian_is_the_reference_one():
    # 8 floats, row-major, against the (2, 4) array.
    for name, _, reference, state in _all_states():
        fast = kernels.planar_jacobian(state, _parameters(name))
        _check("planar_jacobian", fast, decomposition.planar_jacobian(reference))


def test_singular_kernel_numerator_is_the_reference_one():
    for name, _, reference, state in _all_states():
        fast = kernels.singular_kernel_numerator(state, _parameters(name))
        _check(
            "singular_kernel_numerator", fast, decomposition.singular_kernel_numerator(reference)
        )


def test_inverse_self_motion_gram_is_the_reference_one():
    # p[SHOULDER_THRESHOLD] is Regularization.shoulder.
    acted = 0
    for name, _, reference, state in _all_states():
        fast = kernels.inverse_self_motion_gram(state, _parameters(name))
        expected = decomposition.inverse_self_motion_gram(reference, DEFAULT_REGULARIZATION)
        assert fast[1] == expected[1]
        acted += fast[1]
        _check("inverse_self_motion_gram", fast[0], expected[0])
    assert acted > 5


def test_nonsingular_component_is_the_reference_one():
    # kernels.nonsingular_component(state, p, p_x, p_y) -> (q_xy as 4 floats, planar acted,
    # shoulder acted): the closed-form pinv where the planar filter clearly does not act, the
    # SVD otherwise; the reference always the SVD.
    rng = np.random.default_rng(5)
    planar = 0
    for name, _, reference, state in _all_states():
        px, py = rng.normal(size=2)
        fast = kernels.nonsingular_component(state, _parameters(name), px, py)
        expected = decomposition.nonsingular_component(reference, [px, py])
        assert fast[4:] == (expected.planar_active, expected.shoulder_active)
        planar += fast[4]
        _check("nonsingular_component", fast[:4], expected.qdot)
    assert planar > 5


def test_singular_component_is_the_reference_one():
    rng = np.random.default_rng(6)
    for name, _, reference, state in _all_states():
        rate = float(rng.normal())
        fast = kernels.singular_component(state, _parameters(name), rate)
        _check("singular_component", fast, decomposition.singular_component(reference, rate))


def test_positioning_solution_is_the_reference_one():
    # kernels.positioning_solution(state, p, p_x, p_y, radial rate / S4, scale, b_sm) ->
    # (q_p-dot as 4 floats, planar acted, shoulder acted); the reference takes [p_x, p_y, p_z]
    # (p_z unused) and names the filters that acted.
    rng = np.random.default_rng(7)
    for name, _, reference, state in _all_states():
        velocity = rng.normal(size=3)
        rate, scale, b_sm = rng.normal(size=3)
        fast = kernels.positioning_solution(
            state, _parameters(name), velocity[0], velocity[1], rate, scale, b_sm
        )
        expected = decomposition.positioning_solution(
            reference,
            velocity,
            radial_rate_over_s4=rate,
            scale=scale,
            self_motion_coefficient=b_sm,
        )
        assert _flags(fast[4], fast[5]) == expected.regularized
        _check("positioning_solution", fast[:4], expected.qdot)


def test_relative_wrist_angular_velocity_is_the_reference_one():
    rng = np.random.default_rng(8)
    for _, _, reference, state in _all_states():
        angular, rates, scale = rng.normal(size=3), rng.normal(size=4), float(rng.normal())
        fast = kernels.relative_wrist_angular_velocity(state, *angular, tuple(rates), scale)
        expected = decomposition.relative_wrist_angular_velocity(reference, angular, rates, scale)
        _check("relative_wrist_angular_velocity", fast, expected)


def test_wrist_jacobian_with_self_motion_is_the_reference_normalised_one():
    # 12 floats, row-major: the reference with normalized=True.
    for _, _, reference, state in _all_states():
        fast = kernels.wrist_jacobian_with_self_motion(state)
        expected = decomposition.wrist_jacobian_with_self_motion(reference, normalized=True)
        _check("wrist_jacobian_with_self_motion", fast, expected)


def _orthogonal(rng: np.random.Generator) -> np.ndarray:
    matrix, _ = np.linalg.qr(rng.normal(size=(4, 4)))
    return matrix


def test_wrist_kernel_is_the_reference_one():
    # The same V^T into both (numpy's SVD of J-bar_omega; on S6 = S2 = 0 its kernel is a
    # plane and sigma_min round-off), and constructed ones for the plane's branches.
    vts = []
    for _, _, reference, _ in _all_states():
        matrix = decomposition.wrist_jacobian_with_self_motion(reference, normalized=True)
        _, sigma, vt = np.linalg.svd(matrix, full_matrices=True)
        vts.append((vt, float(sigma[-1])))
    rng = np.random.default_rng(9)
    for sigma_min in (0.0, 1e-13, 1e-12, 2e-12, 0.5):
        vts += [(_orthogonal(rng), sigma_min) for _ in range(10)]
    # A kernel plane without a swivel (e_3 orthogonal to it), and one without joint 5 either.
    plane = np.array(
        [[0, 1, 0, 0], [0, 0, 0, 1], [1, 0, 1, 0] / np.sqrt(2), [1, 0, -1, 0] / np.sqrt(2)]
    )
    vts.append((plane, 0.0))
    vts.append((np.eye(4)[[0, 3, 1, 2]], 0.0))
    planes = 0
    for vt, sigma_min in vts:
        planes += sigma_min <= decomposition.WRIST_KERNEL_ROUND_OFF
        fast = kernels.wrist_kernel(np.ascontiguousarray(vt), sigma_min)
        _check("wrist_kernel", fast, decomposition.wrist_kernel(vt, sigma_min))
    assert planes > 30


@settings(max_examples=300, deadline=None)
@given(
    sigma_min=st.one_of(
        st.floats(0.0, 2.0), st.sampled_from([0.0, 1e-12, 1e-12 + 1e-28, 0.01, math.nan])
    ),
    threshold=st.floats(1e-12, 1.0),
)
def test_swivel_round_off_is_the_reference_one(sigma_min, threshold):
    # A NaN sigma_min (the kernel's closed form solved the wrist: sigma_min^2 above
    # threshold^2 (1 + 1e-6)) is the reference's value for any sigma_min above the threshold.
    fast = kernels.swivel_round_off(sigma_min, threshold)
    above = threshold * (1.0 + 1e-6)
    expected = decomposition.swivel_round_off(
        above if math.isnan(sigma_min) else sigma_min, threshold
    )
    _check("swivel_round_off", fast, expected)


special = st.sampled_from([0.0, -0.0, 1e-12, -1e-12, 1e-13, -1e-13, 2e-12, -0.5, 0.7])


@settings(max_examples=300, deadline=None)
@given(
    k0=st.one_of(st.floats(-1.0, 1.0), special),
    k3=st.one_of(st.floats(-1.0, 1.0), special),
    s2=st.one_of(st.floats(-1.0, 1.0), special),
    round_off=st.sampled_from([decomposition.SWIVEL_ROUND_OFF, 1e-10, 5e-13]),
)
def test_null_vector_flipped_is_the_reference_one(k0, k3, s2, round_off):
    # (k0, k3) of the null vector against the vector (k0, ., ., k3) itself.
    kernel = np.array([k0, 0.3, -0.2, k3])
    fast = kernels.null_vector_flipped(k0, k3, s2, round_off)
    assert fast == decomposition.null_vector_flipped(kernel, s2, round_off)


#: Where a bounded inverse acts: the round-off of the filtered singular value (eps |M|, the
#: two SVDs' own) enters through the filter's slope 2 / t^2 = 2e4 at t = 0.01 (measured up to
#: 2e-11 relative); test_compiled.py allows the same.
FILTERED_TOLERANCE = 1e-10


def _null_tolerance(sigma_min: float) -> float:
    """Round-off turns the unit null vector of J-bar_omega by ~eps / sigma_min where its
    kernel is nearly a plane (S6 = 0 next to S2 = 0); where it is a plane (sigma_min <=
    WRIST_KERNEL_ROUND_OFF) wrist_kernel's choice does not depend on round-off."""
    if sigma_min <= decomposition.WRIST_KERNEL_ROUND_OFF:
        return TOLERANCE
    return TOLERANCE + 1e-15 / sigma_min


def _label(stage: str, filtered: bool, sigma_min: float) -> str:
    """The stage's name in WORST, with the conditions that widen its tolerance."""
    if sigma_min > decomposition.WRIST_KERNEL_ROUND_OFF and _null_tolerance(sigma_min) > 1e-10:
        return f"{stage} [null vector, sigma_min < 1e-5]"
    return f"{stage} [a filter acts]" if filtered else stage


def _sigma_max(reference) -> float:
    """The largest singular value of the normalised J-bar_omega."""
    matrix = decomposition.wrist_jacobian_with_self_motion(reference, normalized=True)
    return float(np.linalg.svd(matrix, compute_uv=False)[0])


def test_wrist_and_self_motion_rates_are_the_reference_ones():
    # kernels.wrist_and_self_motion_rates(state, p, relative omega) -> (q5..q7, q_sm, the
    # signed null vector (4), sigma_min or NaN (closed form, above the threshold), acted);
    # the reference returns WristRates(rates, null_vector, sigma_min, active).
    rng = np.random.default_rng(10)
    closed = svd = 0
    for name, _, reference, state in _all_states():
        relative = rng.normal(size=3)
        fast = kernels.wrist_and_self_motion_rates(state, _parameters(name), *relative)
        expected = decomposition.wrist_and_self_motion_rates(reference, relative)
        sigma_min, active = fast[8], fast[9]
        assert active == expected.active
        if math.isnan(sigma_min):
            closed += 1
            assert expected.sigma_min >= DEFAULT_REGULARIZATION.wrist
        else:  # relative to the size of the singular values, sigma_max
            svd += 1
            sigma_max = _sigma_max(reference)
            _check(
                "wrist_and_self_motion_rates",
                [sigma_min, sigma_max],
                [expected.sigma_min, sigma_max],
            )
        # The rates are pinv(J-bar_omega) times the input: the null vector does not enter.
        stage = "wrist_and_self_motion_rates"
        tolerance = FILTERED_TOLERANCE if active else TOLERANCE
        _check(_label(stage, active, 1.0), fast[:4], expected.rates, tolerance)
        null_tolerance = _null_tolerance(expected.sigma_min)
        label = _label(stage, active, expected.sigma_min)
        _check(label, fast[4:8], expected.null_vector, null_tolerance)
    assert closed > 100 and svd > 30


@pytest.mark.parametrize("rule", ["singularity_consistent", "path_factor"])
def test_complete_solution_is_the_reference_one(rule):
    # kernels.complete_solution(state, p, lever, twist, scale, scale/S4, self-motion rate,
    # path_factor, ratio) -> (model rates (7), null vector (7), sigma_min or NaN, the three
    # flags), for the TCP twist at kernels.flange_lever; the reference takes the flange twist
    # and radial_velocity_over_s4=None for the SC rule.
    rng = np.random.default_rng(11)
    path_factor = rule == "path_factor"
    for name, q, reference, state in _all_states():
        arm, p = ARMS[name], _parameters(name, rule)
        twist = rng.normal(size=6)
        self_motion_rate = float(rng.normal()) if rng.random() < 0.5 else 0.0
        ratio = float(rng.normal())
        if path_factor:
            scale, scale_over_s4 = 1.0, 0.0
        else:
            scale, scale_over_s4 = scaling.sc_factors(state.s4, state.c4, 2)
        fast = kernels.complete_solution(
            state,
            p,
            kernels.flange_lever(state, q, p),
            tuple(twist),
            scale,
            scale_over_s4,
            self_motion_rate,
            path_factor,
            ratio,
        )
        expected = decomposition.complete_solution(
            reference,
            _flange_twist(arm, reference, twist),
            scale=scale,
            scale_over_s4=scale_over_s4,
            self_motion_rate=self_motion_rate,
            radial_velocity_over_s4=ratio if path_factor else None,
        )
        rates, null, sigma_min, planar, shoulder, wrist = fast
        assert _flags(planar, shoulder, wrist) == expected.regularized
        if math.isnan(sigma_min):
            assert expected.wrist_sigma_min >= DEFAULT_REGULARIZATION.wrist
        else:  # relative to the size of the singular values, sigma_max
            sigma_max = _sigma_max(reference)
            _check(
                "complete_solution", [sigma_min, sigma_max], [expected.wrist_sigma_min, sigma_max]
            )
        # The self-motion rate carries the null vector's round-off into the rates.
        filtered = bool(expected.regularized)
        null_tolerance = _null_tolerance(expected.wrist_sigma_min)
        tolerance = (FILTERED_TOLERANCE if filtered else TOLERANCE) + null_tolerance
        label = _label("complete_solution", filtered, expected.wrist_sigma_min)
        _check(label, rates, expected.qdot, tolerance)
        _check(label, null, expected.null_vector, null_tolerance)


# ------------------------------------------------------------------------ joint limits
def _limit_inputs(arm: srsik.SRSArm, count: int, seed: int):
    """(q, task, null): robot angles within the limits (a share of them on a limit or past
    it), task rates large enough for the bounds to bind, a unit null vector with a share of
    round-off entries."""
    rng = np.random.default_rng(seed)
    low = (
        np.where(np.isfinite(arm.lower_limits), arm.lower_limits, -3.0)
        if arm.position_limits
        else np.full(7, -3.0)
    )
    high = (
        np.where(np.isfinite(arm.upper_limits), arm.upper_limits, 3.0)
        if arm.position_limits
        else np.full(7, 3.0)
    )
    for row in range(count):
        q = rng.uniform(low, high)
        if row % 4 == 1:  # on a limit
            j = rng.integers(7)
            q[j] = (low if rng.random() < 0.5 else high)[j]
        elif row % 4 == 2:  # past a limit, within or beyond the tolerance
            j = rng.integers(7)
            past = rng.choice([1e-9, 1e-3])
            q[j] = high[j] + past if rng.random() < 0.5 else low[j] - past
        task = rng.normal(size=7) * rng.choice([0.1, 1.0, 5.0])
        null = rng.normal(size=7)
        null[3] = 0.0  # joint 4 does not take part in the self-motion
        if row % 3 == 0:
            null[rng.integers(7)] = 1e-15
        yield q, task, null / np.linalg.norm(null)


def test_rate_bounds_are_the_reference_ones():
    # kernels._rate_bounds(q, p, lower, upper) fills (7,) arrays.
    for name, arm in {**LIMITED_ARMS, "paper": ARMS["paper"]}.items():
        p = _parameters(name)
        for q, _, _ in _limit_inputs(arm, 60, seed=12):
            lower, upper = np.empty(7), np.empty(7)
            kernels._rate_bounds(q, p, lower, upper)
            expected = limits.rate_bounds(arm, q, POLICY)
            if expected is None:  # no limits: +-inf in the kernel
                expected = np.full(7, -np.inf), np.full(7, np.inf)
            _check("_rate_bounds", lower, expected[0])
            _check("_rate_bounds", upper, expected[1])


def test_constraints_and_feasibility_are_the_reference_ones():
    # kernels._constraints fills rows (3, 16) = (a, b, c) and their row numbers and returns
    # their count; limits._constraints returns (row numbers, a, b, c). kernels._feasible
    # checks one (kappa, mu), limits._feasible arrays of them.
    rng = np.random.default_rng(13)
    for name, arm in LIMITED_ARMS.items():
        p = _parameters(name)
        for q, task, null in _limit_inputs(arm, 60, seed=14):
            lower, upper = np.empty(7), np.empty(7)
            kernels._rate_bounds(q, p, lower, upper)
            rows, numbers = np.empty((3, 16)), np.empty(16, dtype=np.int64)
            count = kernels._constraints(task, null, lower, upper, rows, numbers)
            expected_rows, a, b, c = limits._constraints(task, null, lower, upper)
            assert list(numbers[:count]) == list(expected_rows)
            _check("_constraints", rows[:, :count], np.stack([a, b, c]))
            candidates = [(1.0, 0.0), (0.0, 0.0)] + [tuple(rng.normal(size=2)) for _ in range(8)]
            if count >= 2:  # a vertex of two rows: on the round-off margin of both
                det = a[0] * b[1] - a[1] * b[0]
                if det != 0.0:
                    candidates.append(
                        ((c[0] * b[1] - c[1] * b[0]) / det, (a[0] * c[1] - a[1] * c[0]) / det)
                    )
            for kappa, mu in candidates:
                fast = kernels._feasible(rows, count, kappa, mu)
                assert fast == limits._feasible(a, b, c, np.array([kappa]), np.array([mu]))[0]


def _joints(first: int, second: int) -> tuple[int, ...]:
    """The kernel's two binding joints (-1: none) as the reference's sorted tuple."""
    return tuple(j for j in (first, second) if j >= 0)


def test_best_motion_is_the_reference_one():
    # kernels._best_motion -> (kappa, mu, joint, second joint); limits._best_motion -> (kappa,
    # mu, joints): the same candidates in the same order.
    rng = np.random.default_rng(15)
    binding = 0
    for name, arm in LIMITED_ARMS.items():
        p = _parameters(name)
        for q, task, null in _limit_inputs(arm, 80, seed=16):
            lower, upper = np.empty(7), np.empty(7)
            kernels._rate_bounds(q, p, lower, upper)
            desired, weight = float(rng.normal()), float(rng.choice([0.02, 1.0]))
            kappa, mu, first, second = kernels._best_motion(
                task, null, lower, upper, desired, weight
            )
            expected = limits._best_motion(task, null, lower, upper, desired, weight)
            assert _joints(first, second) == expected[2]
            binding += bool(expected[2])
            _check("_best_motion", kappa, expected[0])
            _check("_best_motion", mu, expected[1])
    assert binding > 50


def _limit_output(task: np.ndarray, null: np.ndarray) -> np.ndarray:
    """out as kernels.limited_rates prepares it for kernels._apply_limits."""
    out = np.zeros(layout.OUTPUT_SIZE)
    out[layout.QDOT : layout.QDOT + 7] = task
    out[layout.LIMIT_NULL : layout.LIMIT_NULL + 7] = null
    out[layout.VELOCITY_SCALE], out[layout.AVOIDANCE_RATE] = 1.0, 0.0
    out[layout.LIMITING_JOINTS : layout.LIMITING_JOINTS + 2] = -1.0
    return out


def _assert_limited_is_the_reference(stage, status, out, call, width=7) -> None:
    """out and status of a kernel against ``call()`` = apply_limits' (rates, LimitStatus),
    OUTSIDE_LIMITS where it raises."""
    try:
        rates, status_expected = call()
    except JointLimitError:
        assert status == layout.OUTSIDE_LIMITS
        return
    assert status == layout.OK
    _check(stage, out[layout.QDOT : layout.QDOT + width], rates)
    assert np.all(out[layout.QDOT + width : layout.QDOT + 7] == 0.0)
    _check(stage, out[layout.VELOCITY_SCALE], status_expected.velocity_scale)
    _check(stage, out[layout.AVOIDANCE_RATE], status_expected.self_motion_rate)
    joints = out[layout.LIMITING_JOINTS : layout.LIMITING_JOINTS + 2].astype(int)
    assert _joints(*joints) == status_expected.limiting_joints


def test_apply_limits_is_the_reference_one():
    # kernels._apply_limits(q, p, out) on task rates in out[QDOT] and the null vector in
    # out[LIMIT_NULL] -> OK or OUTSIDE_LIMITS (where limits.apply_limits raises).
    for name, arm in LIMITED_ARMS.items():
        p = _parameters(name)
        for q, task, null in _limit_inputs(arm, 80, seed=17):
            out = _limit_output(task, null)
            status = kernels._apply_limits(q, p, out)
            _assert_limited_is_the_reference(
                "_apply_limits",
                status,
                out,
                lambda a=arm, q=q, t=task, n=null: limits.apply_limits(a, q, t, n, POLICY),
            )


def test_limited_rates_are_the_solvers_limited_model_rates():
    # kernels.limited_rates(q, p, out, model rates, model null) is the reference solvers'
    # _limited: apply_limits on SRSArm.rates_from_model of both; a 4-joint q (the positioning
    # subchain) pads rates and null with zeros, the reference works on 4-vectors. Without a
    # LimitPolicy (limits=None) the robot rates pass unchanged.
    for name, arm in LIMITED_ARMS.items():
        p = _parameters(name)
        free = compiled.step_parameters(
            arm,
            rule="singularity_consistent",
            n=2,
            elbow_sign=1,
            regularization=DEFAULT_REGULARIZATION,
            limits=None,
        )
        for q, task, null in _limit_inputs(arm, 60, seed=18):
            for width in (7, 4):
                rates, kernel = np.zeros(7), np.zeros(7)
                rates[:width], kernel[:width] = task[:width], null[:width]
                head = np.ascontiguousarray(q[:width])
                out = np.zeros(layout.OUTPUT_SIZE)
                status = kernels.limited_rates(head, p, out, tuple(rates), tuple(kernel))
                assert np.array_equal(out[layout.Q_COPY : layout.Q_COPY + width], head)
                robot_rates = arm.rates_from_model(rates[:width])
                robot_null = arm.rates_from_model(kernel[:width])
                _assert_limited_is_the_reference(
                    "limited_rates",
                    status,
                    out,
                    lambda a=arm, h=head, r=robot_rates, n=robot_null: limits.apply_limits(
                        a, h, r, n, POLICY
                    ),
                    width,
                )
            out = np.zeros(layout.OUTPUT_SIZE)
            assert kernels.limited_rates(q, free, out, tuple(task), tuple(null)) == layout.OK
            _check("limited_rates", out[layout.QDOT : layout.QDOT + 7], arm.rates_from_model(task))


def test_clipped_rates_are_the_rates_clipped_to_the_reference_bounds():
    # kernels.clipped_rates(q, p, rates) clips in place to limits.rate_bounds and returns
    # (status, mask of the clipped joints); OUTSIDE_LIMITS where limits.outside_joints finds one.
    for arm in LIMITED_ARMS.values():
        p = compiled.arm_parameters(arm, limits=POLICY)
        for q, task, _ in _limit_inputs(arm, 60, seed=19):
            for width in (7, 4):
                head, rates = np.ascontiguousarray(q[:width]), task[:width].copy()
                status, mask = kernels.clipped_rates(head, p, rates)
                if limits.outside_joints(arm, head, POLICY.outside_tolerance):
                    assert status == layout.OUTSIDE_LIMITS
                    continue
                assert status == layout.OK
                bounds = limits.rate_bounds(arm, head, POLICY)
                assert bounds is not None
                expected = np.clip(task[:width], *bounds)
                _check("clipped_rates", rates, expected)
                changed = tuple(j for j in range(width) if expected[j] != task[j])
                assert tuple(j for j in range(7) if mask >> j & 1) == changed


def test_flange_jacobians_are_the_arms_jacobians_and_singularity_measures():
    # kernels.flange_jacobians(q, p, J (6, 7), J_v (3, 4)) -> measures (s4, r_s, s2, c3,
    # shoulder_index, s6, c5): SRSArm.jacobian, SRSArm.position_jacobian and
    # srsik.singularity_measures (s6, c5 None for a 4-joint q: NaN in the kernel).
    for name, arm in ARMS.items():
        p = compiled.arm_parameters(arm)
        for q, _, _ in _states(name)[:40]:
            for width in (7, 4):
                head = np.ascontiguousarray(q[:width])
                jacobian, wrist = np.full((6, 7), np.nan), np.empty((3, 4))
                measures = kernels.flange_jacobians(head, p, jacobian, wrist)
                expected = singularity_measures(arm, head)
                names = ("s4", "r_s", "s2", "c3", "shoulder_index", "s6", "c5")
                values = [getattr(expected, field) for field in names]
                values = [math.nan if value is None else value for value in values]
                _check(
                    "flange_jacobians",
                    measures[[0, 2, 3, 5, 6]],
                    [values[i] for i in (0, 2, 3, 5, 6)],
                )
                _check("flange_jacobians", measures[1], values[1])
                _check("flange_jacobians", measures[4], values[4])
                _check("flange_jacobians", wrist, arm.position_jacobian(head))
                if width == 7:
                    _check("flange_jacobians", jacobian[:3], arm.jacobian(head)[:3])
                    _check("flange_jacobians", jacobian[3:], arm.jacobian(head)[3:])


# ---------------------------------------------------------------------------- coverage
KERNELS_FILE = Path(inspect.getfile(kernels))
TWIN = re.compile(r"\bsrsik(?:\.[A-Za-z_]\w*)+")


def _resolve(dotted: str) -> object | None:
    """The object a dotted srsik.* name denotes, or None."""
    parts = dotted.split(".")
    for split in range(len(parts), 0, -1):
        try:
            target: object = importlib.import_module(".".join(parts[:split]))
        except ImportError:
            continue
        try:
            for part in parts[split:]:
                target = getattr(target, part)
        except AttributeError:
            return None
        return target
    return None


def _is_njit(function: ast.FunctionDef) -> bool:
    for decorator in function.decorator_list:
        node = decorator.func if isinstance(decorator, ast.Call) else decorator
        if isinstance(node, ast.Name) and node.id == "njit":
            return True
    return False


def stages_with_twins() -> dict[str, str]:
    """{njit function of kernels.py: the srsik.* function its docstring names}: names that
    resolve to a function or method outside srsik._kernels (not a module, constant or class)."""
    stages = {}
    for node in ast.parse(KERNELS_FILE.read_text()).body:
        if not isinstance(node, ast.FunctionDef) or not _is_njit(node):
            continue
        for dotted in TWIN.findall(ast.get_docstring(node) or ""):
            target = _resolve(dotted.rstrip("."))
            if inspect.isfunction(target) and not target.__module__.startswith("srsik._kernels"):
                stages[node.name] = dotted
                break
    return stages


def _calls_in_tests() -> dict[str, set[str]]:
    """{test function of this file: the attribute and function names it uses}."""
    names: dict[str, set[str]] = {}
    for node in ast.parse(Path(__file__).read_text()).body:
        if isinstance(node, ast.FunctionDef) and node.name.startswith("test_"):
            used = set()
            for inner in ast.walk(node):
                if isinstance(inner, ast.Attribute) and isinstance(inner.value, ast.Name):
                    used.add(f"{inner.value.id}.{inner.attr}")
                    used.add(inner.attr)
                elif isinstance(inner, ast.Name):
                    used.add(inner.id)
            names[node.name] = used
    return names


def test_every_stage_with_a_twin_is_compared_with_it_here():
    # A stage is covered when one test of this file calls both kernels.<stage> and its twin
    # (by its last name), so a new stage without a drift test fails here.
    stages = stages_with_twins()
    assert {"arm_state", "planar_jacobian", "complete_solution", "_best_motion"} <= set(stages)
    tests = _calls_in_tests()
    missing = {
        stage: twin
        for stage, twin in stages.items()
        if not any(
            f"kernels.{stage}" in used and twin.rstrip(".").rsplit(".", 1)[-1] in used
            for used in tests.values()
        )
    }
    assert missing == {}
