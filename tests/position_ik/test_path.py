"""ik_path: joint paths back from their poses and arm angles, the passage of the elbow boundary
against the velocity-level path follower, continuity on random smooth pose paths, and the
refusals."""

from __future__ import annotations

import math

import numpy as np
import pytest

import srsik
from conftest import MAPPED
from srsik.exceptions import InvalidInputError, InvalidParameterError, UnreachableError
from srsik.model.rotations import exp_so3
from srsik.position_ik import arm_angle, branch, ik, ik_batch, ik_path
from srsik.reproduce.cases import inner_tangent_line, tangent_circle

TOOL = np.eye(4)
TOOL[:3, :3] = exp_so3(np.array([0.3, -0.5, 0.2]))
TOOL[:3, 3] = [0.03, -0.05, 0.12]

ARMS = {
    "paper": srsik.SRSArm.paper(),
    "kuka_iiwa14": srsik.SRSArm.kuka_iiwa14(),
    "mapped_tool": MAPPED.with_tool(TOOL),
}


def wrapped(a: np.ndarray) -> np.ndarray:
    return np.angle(np.exp(1j * np.asarray(a)))


def smooth_model_path(rng: np.random.Generator, n: int, sign: np.ndarray) -> np.ndarray:
    """(n, 7) model joint angles: sums of two sinusoids per joint; joints 2, 4, 6 stay inside
    (0.25, pi - 0.25) times ``sign`` (one branch), joints 1, 3, 5, 7 sweep up to +-2.5 rad
    around a random centre (so some cross +-pi)."""
    t = np.linspace(0.0, 1.0, n)[:, None]
    freq = rng.uniform(0.5, 2.0, (2, 7))
    phase = rng.uniform(0.0, 2.0 * np.pi, (2, 7))
    wave = 0.5 * (
        np.sin(2 * np.pi * freq[0] * t + phase[0]) + np.sin(np.pi * freq[1] * t + phase[1])
    )
    centre = rng.uniform(-np.pi, np.pi, 7)
    amplitude = rng.uniform(0.5, 2.5, 7)
    q = centre + amplitude * wave
    for j, s in zip((1, 3, 5), sign, strict=True):
        middle = rng.uniform(1.0, np.pi - 1.0)
        q[:, j] = s * (middle + rng.uniform(0.2, 0.6) * wave[:, j])
    return q


def robot_from_model(arm: srsik.SRSArm, model: np.ndarray) -> np.ndarray:
    return np.array(arm.joint_signs) * (model - np.array(arm.joint_offsets))


# ---------------------------------------------------------------------------------------------
# (1) Round trip: a joint path -> poses and arm angles -> ik_path gives the joint path back.


@pytest.mark.parametrize("name", list(ARMS))
def test_round_trip(name):
    arm = ARMS[name]
    rng = np.random.default_rng(5)
    worst = 0.0
    for _ in range(6):
        sign = rng.choice([-1.0, 1.0], 3)
        q = robot_from_model(arm, smooth_model_path(rng, 300, sign))
        signs = branch(arm, q[0])
        assert all(branch(arm, row) == signs for row in q[::7])  # one branch throughout
        poses = arm.fk_batch(q)
        psi = np.array([arm_angle(arm, row) for row in q])
        for convention in ("continued", "srsik"):
            path = ik_path(arm, poses, psi, q[0], convention=convention)
            worst = max(worst, float(np.max(np.abs(path.q - q))))
            assert path.elbow_changes == ()
            assert np.all(path.branches == signs)
            assert np.max(np.abs(wrapped(path.arm_angles - psi))) <= 1e-9
        # From the branch alone: the same path up to one 2 pi shift per joint, the one that
        # puts the most samples inside the limits (brute force over shifts), sample 0 as ik
        # without limits.
        path = ik_path(arm, poses, psi, signs)
        shift = (path.q - q) / (2 * np.pi)
        assert np.max(np.abs(shift - np.round(shift[0]))) <= 1e-9 / (2 * np.pi)
        if arm.position_limits is None:
            assert np.max(np.abs(path.q[0] - ik(arm, poses[0], psi[0], signs))) <= 1e-9
        else:
            lower, upper = np.array(arm.lower_limits), np.array(arm.upper_limits)
            for j in range(7):
                counts = [
                    np.count_nonzero((track >= lower[j]) & (track <= upper[j]))
                    for track in (path.q[:, j] + 2 * np.pi * m for m in range(-3, 4))
                ]
                assert counts[3] == max(counts)
    assert worst <= 1e-9


def test_start_branch_fits_the_limits():
    """On the iiwa 14 a path inside the limits comes back exactly (no 2 pi shift fits another
    way), even where sample 0 alone would be wrapped elsewhere."""
    arm = srsik.SRSArm.kuka_iiwa14()
    lower, upper = np.array(arm.lower_limits), np.array(arm.upper_limits)
    t = np.linspace(0.0, 1.0, 200)[:, None]
    middle = np.array([2.0, 1.0, -2.2, -1.2, 2.1, 1.0, 2.0])
    q = np.clip(middle + 0.9 * np.sin(3.0 * t + np.arange(7)), lower + 0.01, upper - 0.01)
    q[:, [1, 3, 5]] = np.array([1.0, -1.2, 1.0]) + 0.3 * np.sin(2.0 * t + np.arange(3))
    assert np.all((q >= lower) & (q <= upper))
    poses = arm.fk_batch(q)
    psi = np.array([arm_angle(arm, row) for row in q])
    path = ik_path(arm, poses, psi, branch(arm, q[0]))
    assert np.max(np.abs(path.q - q)) <= 1e-9


# ---------------------------------------------------------------------------------------------
# (2) The passage of S4 = 0 at a tangent contact, against srsik.PathFollower.


def follow(arm, path, q0, speed, dt):
    follower = srsik.PathFollower(srsik.SingularityConsistentSolver(arm), path, speed)
    return follower.run(q0, duration=path.s_end / speed, dt=dt)


@pytest.fixture(scope="module")
def outer_run():
    arm = srsik.SRSArm.paper()
    path, q0 = tangent_circle(
        arm, 0.3, [0.6, 0.3, 0.74], [0.3, -1.0, 0.2], tilt=0.6, angle_before=0.3, angle_after=0.3
    )
    return arm, path, follow(arm, path, q0, 0.2, 4e-3)


@pytest.fixture(scope="module")
def inner_run():
    arm = srsik.SRSArm.paper()
    path, q0 = inner_tangent_line(
        arm, [0.8, -0.5, 0.1], [0.4, 0.7, -0.3], before=0.0811, after=0.08
    )  # the contact between two samples (at 0.08 m it would fall on one)
    return arm, path, follow(arm, path, q0, 0.1, 4e-3)


def sign_change(run) -> int:
    changes = np.flatnonzero(np.sign(run.elbow_index[1:]) != np.sign(run.elbow_index[:-1])) + 1
    assert len(changes) == 1
    return int(changes[0])


@pytest.mark.parametrize("which", ["outer_run", "inner_run"])
def test_follower_passage_flips_the_elbow_and_turns_psi_by_pi(which, request):
    """The derivation of docs/position_ik.md section 7 on the follower's run (nothing of ik_path):
    at the S4 sign change the elbow sign flips, the shoulder and wrist signs stay and srsik's
    arm angle steps by pi (to within its step elsewhere)."""
    arm, _, run = request.getfixturevalue(which)
    k = sign_change(run)
    assert 5 < k < len(run.q) - 5
    signs = np.array([branch(arm, q) for q in run.q])
    assert np.all(signs[:, [0, 2]] == signs[0, [0, 2]])
    assert np.all(signs[:k, 1] == signs[0, 1]) and np.all(signs[k:, 1] == -signs[0, 1])
    psi = np.array([arm_angle(arm, q) for q in run.q])
    steps = np.abs(wrapped(np.diff(psi)))
    others = np.delete(steps, k - 1)
    assert others.max() < 0.05
    assert abs(abs(wrapped(psi[k] - psi[k - 1])) - np.pi) <= 2 * others.max()
    # The joints are continuous through it (the follower's own steps).
    assert np.abs(np.diff(run.q, axis=0)).max() < 0.05


@pytest.mark.parametrize("which", ["outer_run", "inner_run"])
def test_passage_reproduces_the_follower(which, request):
    arm, _, run = request.getfixturevalue(which)
    k = sign_change(run)
    poses = arm.fk_batch(run.q)
    psi = np.array([arm_angle(arm, q) for q in run.q])
    signs = np.array([branch(arm, q) for q in run.q])
    continued = psi + np.where(np.arange(len(psi)) >= k, np.pi, 0.0)
    # The poses are the FK of run.q, so only round-off separates ik_path from run.q; near the
    # boundary the closed form's sqrt((1 - C4)(1 + C4)) amplifies it by ~1/|S4| (>= 1e-3 here:
    # ~1e-13 rad), far below the 1e-9 of the round trip.
    assert np.abs(run.elbow_index).min() > 1e-4
    for given, convention, start in (
        (psi, "srsik", run.q[0]),
        (continued, "continued", run.q[0]),
        (continued, "continued", tuple(signs[0])),
    ):
        path = ik_path(arm, poses, given, start, convention=convention)
        assert path.elbow_changes == (k,)
        assert np.all(path.branches == signs)
        assert np.max(np.abs(wrapped(path.arm_angles - psi))) <= 1e-9
        error = path.q - run.q if len(start) == 7 else wrapped(path.q - run.q)
        assert np.max(np.abs(error)) <= 1e-9


def test_passage_from_the_geometric_path(outer_run):
    """The path's own poses at the follower's s (not the FK of its joints): ik_path is as far
    from run.q as the follower is from the path, amplified near S4 = 0 by the elbow triangle
    (a distance error dr of the wrist centre moves q4 by about r dr / (d_se d_ew |S4|))."""
    arm, path, run = outer_run
    k = sign_change(run)
    poses = np.array([path.pose(s) for s in run.s])
    psi = np.array([arm_angle(arm, q) for q in run.q])
    result = ik_path(arm, poses, psi, run.q[0], convention="srsik")
    assert result.elbow_changes == (k,)
    error = np.max(np.abs(result.q - run.q), axis=1)
    pose_error = run.position_error + run.orientation_error * arm.outer_reach
    gain = arm.outer_reach / (arm.d_se * arm.d_ew * np.abs(run.elbow_index))
    assert np.all(error <= 10.0 * pose_error * (gain + 1.0 / arm.d_se) + 1e-12)


def test_constant_arm_angle_through_the_passage(outer_run):
    """A constant (continued) arm angle through the contact: the joints are continuous, the
    elbow changes at the contact, srsik's arm angle is psi0 before and psi0 + pi after, and
    the poses are reached (FK)."""
    arm, _, run = outer_run
    k = sign_change(run)
    poses = arm.fk_batch(run.q)
    psi0 = arm_angle(arm, run.q[0])
    path = ik_path(arm, poses, psi0, branch(arm, run.q[0]))
    assert path.elbow_changes == (k,)
    assert path.max_joint_step < 0.01
    assert np.max(np.abs(arm.fk_batch(path.q) - poses)) <= 1e-10
    expected = np.where(np.arange(len(poses)) >= k, psi0 + np.pi, psi0)
    assert np.max(np.abs(wrapped(path.arm_angles - expected))) <= 1e-12
    # The elbow sign of every sample agrees with the model q4 the FK-checked joints carry.
    assert all(arm.elbow_branch(q) == e for q, e in zip(path.q, path.branches[:, 1], strict=True))


def test_near_miss_keeps_the_elbow(outer_run):
    """The same poses moved 5 mm towards the shoulder: the wrist path comes within 5 mm of the
    boundary and turns back without touching it, so the elbow branch stays."""
    arm, _, run = outer_run
    poses = arm.fk_batch(run.q)
    wrists = np.array([arm.wrist_center(q) for q in run.q])
    contact = wrists[np.argmax(np.linalg.norm(wrists - arm.shoulder, axis=1))]
    inward = (arm.shoulder - contact) / np.linalg.norm(arm.shoulder - contact)
    poses[:, :3, 3] += 0.005 * inward
    path = ik_path(arm, poses, arm_angle(arm, run.q[0]), run.q[0])
    assert path.elbow_changes == ()
    assert path.max_joint_step < 0.05
    assert np.max(np.abs(arm.fk_batch(path.q) - poses)) <= 1e-10


# ---------------------------------------------------------------------------------------------
# (3) Continuity on random smooth pose paths, and independence of the sampling.


def random_pose_path(arm, rng, n):
    """Smooth TCP poses whose wrist centre turns 1.3 times about the joint-1 axis at a varying
    radius and height (so joint 1 runs through +-pi), the tool turning; and a smooth psi."""
    t = np.linspace(0.0, 1.0, n)
    turn = rng.uniform(-np.pi, np.pi) + 1.3 * 2 * np.pi * t
    reach = arm.outer_reach
    radius = reach * (0.55 + 0.1 * np.sin(2 * np.pi * t + rng.uniform(0, 6)))
    height = arm.d_bs + reach * 0.3 * np.sin(2 * np.pi * t * rng.uniform(0.5, 1.5))
    wrists = np.column_stack([radius * np.cos(turn), radius * np.sin(turn), height])
    axis0, axis1 = rng.normal(size=3), rng.normal(size=3)
    poses = np.empty((n, 4, 4))
    for k in range(n):
        rotation = exp_so3(axis0 + 1.5 * t[k] * axis1)
        poses[k] = np.eye(4)
        poses[k, :3, :3] = rotation
        poses[k, :3, 3] = wrists[k] + arm.d_wf * rotation[:, 2]
    psi = rng.uniform(-np.pi, np.pi) + 1.5 * np.sin(2 * np.pi * t * rng.uniform(0.5, 2.0))
    return poses, psi


def regular_paths(arm, count, n):
    """Random pose paths (seeded) whose closed-form joints stay away from the shoulder and
    wrist singularities (|sin q2|, |sin q6| >= 0.2 on the model joints), with their branch."""
    rng = np.random.default_rng(3)
    found = []
    for _ in range(40):
        poses, psi = random_pose_path(arm, rng, n)
        signs = tuple(int(s) for s in rng.choice([-1, 1], 3))
        batch = ik_batch(arm, poses, psi, signs)
        if batch.ok.all():
            model = np.array([arm.to_model(row) for row in batch.q])
            if np.abs(np.sin(model[:, [1, 5]])).min() >= 0.2:
                found.append((poses, psi, signs))
        if len(found) == count:
            return found
    raise AssertionError("too few regular random paths")  # pragma: no cover


def test_continuity_on_random_paths():
    arm = srsik.SRSArm.paper()
    for fine_poses, fine_psi, signs in regular_paths(arm, 3, 801):
        fine = ik_path(arm, fine_poses, fine_psi, signs)
        coarse = ik_path(arm, fine_poses[::4], fine_psi[::4], signs)
        # Every sample is the closed form (mod 2 pi) and reaches its pose.
        for k in range(0, 801, 40):
            closed = ik(arm, fine_poses[k], fine_psi[k], signs)
            assert np.max(np.abs(wrapped(fine.q[k] - closed))) < 1e-9
        assert np.max(np.abs(arm.fk_batch(fine.q) - fine_poses)) <= 1e-10
        # No jumps: small steps that shrink with the sampling (a smooth path), and joint 1
        # runs on beyond (-pi, pi] (the wrist turns 1.3 times about its axis).
        steps = np.abs(np.diff(fine.q, axis=0))
        assert fine.max_joint_step == steps.max() < 0.1
        assert coarse.max_joint_step < 4.5 * fine.max_joint_step
        assert np.ptp(fine.q[:, 0]) > 2 * np.pi
        # The continuous path does not depend on the sampling: the coarse one is every fourth
        # sample of the fine one, the same 2 pi unwrapping and the same branch.
        assert np.max(np.abs(coarse.q - fine.q[::4])) <= 1e-9
        assert fine.elbow_changes == coarse.elbow_changes == ()


# ---------------------------------------------------------------------------------------------
# (4) Refusals.


@pytest.fixture(scope="module")
def simple():
    arm = srsik.SRSArm.paper()
    t = np.linspace(0.0, 1.0, 50)[:, None]
    q = np.radians([30, 40, 20, 70, 30, 50, 10]) + 0.3 * np.sin(t + np.arange(7))
    psi = np.array([arm_angle(arm, row) for row in q])
    return arm, q, arm.fk_batch(q), psi


def test_refusals_shapes(simple):
    arm, q, poses, psi = simple
    cases = [
        ((poses[:, :3], psi, q[0]), "poses"),
        ((poses[0], psi[0], q[0]), "poses"),
        ((poses[:0], psi[:0], q[0]), "poses"),
        ((poses, psi[:-1], q[0]), "arm_angles"),
        ((poses, np.full(len(psi), np.nan), q[0]), "arm_angles[0]"),
        ((poses, psi, q[0][:5]), "start"),
        ((poses, psi, (1, 0, 1)), "start"),
        ((poses, psi, (1.0, 1.0, 1.0)), "start"),
        ((poses, psi, q[0] + 1.0), "start"),
        ((poses, psi, np.where(np.arange(7) == 3, 0.0, q[0])), "start"),  # elbow sign undefined
    ]
    bad = poses.copy()
    bad[7, :3, :3] *= 1.1
    cases.append(((bad, psi, q[0]), "poses[7]"))
    for args, argument in cases:
        with pytest.raises(InvalidInputError) as info:
            ik_path(arm, *args)
        assert info.value.argument.startswith(argument), (argument, info.value)
    for keyword in (
        {"convention": "literal"},
        {"max_position_step": 0.0},
        {"max_joint_step": -1.0},
    ):
        with pytest.raises(InvalidParameterError):
            ik_path(arm, poses, psi, q[0], **keyword)


def test_refusals_unreachable(simple):
    arm, q, poses, psi = simple
    far = poses.copy()
    far[20:23, :3, 3] *= 1.0 + 0.5 * arm.outer_reach / np.linalg.norm(far[21, :3, 3])
    with pytest.raises(UnreachableError) as info:
        ik_path(arm, far, psi, q[0], max_position_step=10.0)
    assert (info.value.argument, info.value.reason) == ("poses", "out_of_reach")
    straight = q[25].copy()
    straight[3] = 0.0  # the elbow stretched exactly: on the boundary, S4 = 0 at the sample
    on_boundary = poses.copy()
    on_boundary[25] = arm.fk(straight)
    with pytest.raises(UnreachableError) as info:
        ik_path(arm, on_boundary, psi, q[0], max_position_step=10.0, max_rotation_step=10.0)
    assert (info.value.argument, info.value.reason) == ("poses", "elbow_straight")


def test_refusals_jumps(simple):
    arm, q, poses, psi = simple
    moved = poses.copy()
    moved[30:, :3, 3] += [0.0, 0.0, 0.06]  # a 6 cm step: beyond 0.05 (d_se + d_ew)
    with pytest.raises(InvalidInputError, match="position step from sample 29 to 30") as info:
        ik_path(arm, moved, psi, q[0])
    assert info.value.argument == "poses"
    assert ik_path(arm, moved, psi, q[0], max_position_step=0.07).q.shape == (50, 7)
    turned = poses.copy()
    turned[30:, :3, :3] = exp_so3(np.array([0.0, 0.15, 0.0])) @ turned[30:, :3, :3]
    with pytest.raises(InvalidInputError, match="rotation step from sample 29 to 30"):
        ik_path(arm, turned, psi, q[0])
    jumped = psi.copy()
    jumped[40:] += 1.0  # beyond pi / 4
    with pytest.raises(InvalidInputError, match="from sample 39 to 40") as info:
        ik_path(arm, poses, jumped, q[0])
    assert info.value.argument == "arm_angles"
    # srsik's convention: a pi step of the arm angle away from the boundary is refused.
    flipped = psi.copy()
    flipped[40:] += np.pi
    with pytest.raises(InvalidInputError, match="from sample 39 to 40") as info:
        ik_path(arm, poses, flipped, q[0], convention="srsik")
    assert info.value.argument == "arm_angles"
    # A joint jump the pose bounds let through: the arm angle tightly bounded cannot, so
    # use a coarse sampling of a fast path with loose bounds.
    with pytest.raises(InvalidInputError, match="max_joint_step") as info:
        ik_path(arm, moved, psi, q[0], max_position_step=1.0, max_joint_step=0.05)
    assert info.value.argument == "poses"


def test_one_pose(simple):
    arm, q, poses, psi = simple
    path = ik_path(arm, poses[:1], psi[0], q[0])
    assert path.q.shape == (1, 7) and path.elbow_changes == () and path.max_joint_step == 0.0
    assert np.max(np.abs(path.q[0] - q[0])) <= 1e-9
    assert math.isfinite(path.arm_angles[0])
