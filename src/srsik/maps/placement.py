"""Base placement for a task: the base pose from which the arm runs a whole task on one branch
with the widest margins (``docs/placement.md``).

A base B (4, 4) is the pose, in the task frame, of the frame the arm's poses are given in (its
world frame; the base itself for an arm without ``base_pose``): the arm reaches the task pose T
when ``arm.fk(q) == inv(B) @ T``. At each base and on each of the eight branches the exact
feasible arm-angle arcs of every task sample (the intervals of
:func:`srsik.maps.records.pose_records`) are chained from sample to sample: consecutive arcs
must overlap, so the arm angle can move continuously along the task without a branch change.
The chain with the widest narrowest arc is kept; the arm angle held at a sample is, of
HELD_CANDIDATES points spread over its arc, the one of the largest joint-limit margin. Three
margins follow per sample:

* ``width``: the arc's length, rad (2 pi: any arm angle);
* ``elbow``: |S4| = |sin q4|, 0 on the elbow boundary, 1 at a right-angled elbow;
* ``limits``: min over joints of 1 - |theta - centre| / half-range at the held arm angle, 1 at
  every joint's centre, 0 at a limit (1 for a joint without limits).

The criterion ``"combined"`` is the task's worst min(width / 2 pi, elbow, limits); ``"width"``,
``"elbow"`` and ``"limits"`` are that margin's worst alone. A base where no branch runs the whole
task scores (samples reached) / N - 1 < 0: how far along the task the best chain gets.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike
from scipy.optimize import minimize

from srsik._validation import as_array, as_scalar, check_finite_rows, check_integer, check_real
from srsik.exceptions import InvalidParameterError, ShapeError
from srsik.maps.records import pose_records
from srsik.maps.task import DEFAULT_SAMPLES, task_poses
from srsik.model.arm import SRSArm, check_arm
from srsik.model.rotations import wrap_angle
from srsik.paths.flange import FlangePath
from srsik.position_ik.batch import FeasibleBatch, as_poses, ik_batch
from srsik.position_ik.closed_form import BRANCHES, Branch, inside_limits
from srsik.position_ik.policy import arcs

#: The placement criteria (see the module docstring).
CRITERIA = ("combined", "width", "elbow", "limits")
#: Arm angles per pose and branch of the sampled baseline (5 degrees apart).
BASELINE_SAMPLES = 73
#: Arm angles tried in each arc for the largest joint-limit margin.
HELD_CANDIDATES = 15
#: Task poses (bases times samples) scored at once.
CHUNK_ROWS = 100_000
#: Most candidate bases of one call.
MAX_BASES = 1_000_000
_TWO_PI = 2.0 * math.pi
#: An arc's start and length, rad (as :func:`srsik.position_ik.policy.arcs`).
Arc = tuple[float, float]


@dataclass(frozen=True)
class Margins:
    """The margins along a task at one base on one branch, per task sample (N,).

    Attributes:
        arm_angle: the arm angle held, rad: of HELD_CANDIDATES points spread over the chain's
            arc (for the sampled baseline, checked samples), the one of the largest joint-limit
            margin; unwrapped along the task.
        width: the length of the chain's arc, rad.
        arc_start: where the chain's arc starts, rad: it is arc_start .. arc_start + width,
            and holds ``arm_angle`` (same 2 pi turn).
        elbow: |S4| of the configuration.
        limits: the joint-limit margin of the configuration, in [0, 1].
        q: (N, 7) the robot joint angles at ``arm_angle``, rad.
    """

    arm_angle: np.ndarray
    width: np.ndarray
    arc_start: np.ndarray
    elbow: np.ndarray
    limits: np.ndarray
    q: np.ndarray

    def per_sample(self, criterion: str) -> np.ndarray:
        """The criterion's value at every sample (N,); its minimum is the score."""
        if criterion == "width":
            return self.width
        if criterion == "elbow":
            return self.elbow
        if criterion == "limits":
            return self.limits
        check_criterion(criterion)
        return np.minimum(np.minimum(self.width / _TWO_PI, self.elbow), self.limits)


@dataclass(frozen=True)
class Candidates:
    """Every candidate base of a placement and what it scored, per base (M,).

    Attributes:
        bases: (M, 4, 4) the base poses, task frame, m.
        scores: the criterion's score (< 0: the task is not executable from there).
        executable: whether one branch runs the whole task.
        branches: (M, 3) the branch scored ((0, 0, 0) where no sample is reachable).
        width, elbow, limits: the worst of each margin along the task on that branch (NaN
            where not executable).
    """

    bases: np.ndarray
    scores: np.ndarray
    executable: np.ndarray
    branches: np.ndarray
    width: np.ndarray
    elbow: np.ndarray
    limits: np.ndarray

    @property
    def best(self) -> int:
        """The index of the highest score (the first of equals)."""
        return int(np.argmax(self.scores))


@dataclass(frozen=True)
class Placement:
    """The base chosen for a task.

    Attributes:
        base: (4, 4) the base pose, task frame, m.
        branch: the (shoulder, elbow, wrist) signs held along the whole task.
        score: the criterion's worst value along the task (< 0: not executable).
        criterion: one of :data:`CRITERIA`.
        margins: the margins along the task at ``base`` (None where not executable).
        table: the candidates of the grid (before refinement).
        refined: whether the optimiser improved on the grid's best.
        poses: (N, 4, 4) the task, task frame.
    """

    base: np.ndarray
    branch: Branch
    score: float
    criterion: str
    margins: Margins | None
    table: Candidates
    refined: bool
    poses: np.ndarray

    @property
    def executable(self) -> bool:
        """Whether the chosen base runs the whole task on one branch."""
        return self.margins is not None


def check_criterion(criterion: object) -> str:
    """``criterion`` if it is one of :data:`CRITERIA`, else InvalidParameterError."""
    if not isinstance(criterion, str) or criterion not in CRITERIA:
        raise InvalidParameterError("criterion", criterion, f"must be one of {CRITERIA}")
    return criterion


def base_pose(x: float, y: float, yaw: float, z: float = 0.0) -> np.ndarray:
    """The base pose (4, 4) at (x, y, z), m, turned by ``yaw``, rad, about the task's z axis."""
    c, s = math.cos(yaw), math.sin(yaw)
    return np.array([[c, -s, 0.0, x], [s, c, 0.0, y], [0.0, 0.0, 1.0, z], [0.0, 0.0, 0.0, 1.0]])


def base_grid(x: ArrayLike, y: ArrayLike, yaw: ArrayLike, *, z: float = 0.0) -> np.ndarray:
    """Candidate bases (len(x) * len(y) * len(yaw), 4, 4) at every (x, y, yaw), m and rad, at
    height ``z``, m; the order is x-major (``reshape(len(x), len(y), len(yaw), 4, 4)``).

    Raises:
        InvalidInputError: an axis not a non-empty finite 1-D array (or a scalar).
        InvalidParameterError: ``z`` not finite, or more than MAX_BASES bases.
    """
    axes = []
    for name, value in (("x", x), ("y", y), ("yaw", yaw)):
        array = np.atleast_1d(as_array(value, name, "(n,)")).astype(np.float64)
        if array.ndim != 1 or len(array) == 0:
            raise ShapeError(name, "(n,) with n >= 1", array.shape)
        check_finite_rows(array[:, None], name)
        axes.append(array)
    height = check_real(z, "z", minimum=-math.inf)
    count = len(axes[0]) * len(axes[1]) * len(axes[2])
    if count > MAX_BASES:
        raise InvalidParameterError("x, y, yaw", count, f"make more than {MAX_BASES} bases")
    gx, gy, gyaw = (a.ravel() for a in np.meshgrid(*axes, indexing="ij"))
    bases = np.zeros((count, 4, 4))
    bases[:, 0, 0] = bases[:, 1, 1] = np.cos(gyaw)
    bases[:, 1, 0] = np.sin(gyaw)
    bases[:, 0, 1] = -bases[:, 1, 0]
    bases[:, 2, 2] = bases[:, 3, 3] = 1.0
    bases[:, 0, 3], bases[:, 1, 3], bases[:, 2, 3] = gx, gy, height
    return bases


def _local_poses(bases: np.ndarray, poses: np.ndarray) -> np.ndarray:
    """inv(B) @ T for every base and task pose: (M * N, 4, 4), base-major."""
    inverse = np.zeros_like(bases)
    rotation_t = bases[:, :3, :3].transpose(0, 2, 1)
    inverse[:, :3, :3] = rotation_t
    inverse[:, :3, 3] = -np.einsum("mij,mj->mi", rotation_t, bases[:, :3, 3])
    inverse[:, 3, 3] = 1.0
    return np.einsum("mij,njk->mnik", inverse, poses).reshape(-1, 4, 4)


# ------------------------------------------------------------------ the arcs of every sample
def _flat_arcs(sets: FeasibleBatch) -> list[list[Arc]]:
    """The feasible arcs of every row of one branch's :class:`FeasibleBatch`."""
    starts, ends, offsets = sets.starts.tolist(), sets.ends.tolist(), sets.offsets.tolist()
    rows = []
    for row in range(len(offsets) - 1):
        span = range(offsets[row], offsets[row + 1])
        rows.append(arcs([(starts[j], ends[j]) for j in span]) if len(span) else [])
    return rows


def sample_arm_angles(samples: int) -> np.ndarray:
    """The baseline's arm angles (samples,): -pi + 2 pi k / samples, rad."""
    return -math.pi + _TWO_PI * np.arange(samples) / samples


def _sampled_arcs(arm: SRSArm, local: np.ndarray, branch: Branch, samples: int) -> list[list[Arc]]:
    """The arcs of every row that the closed form at ``samples`` arm angles finds feasible: a
    run of consecutive feasible samples is the arc from its first to its last sample (one
    feasible sample: an arc of length 0; all: the circle)."""
    psi = sample_arm_angles(samples)
    rows = len(local)
    batch = ik_batch(arm, np.repeat(local, samples, axis=0), np.tile(psi, rows), branch)
    feasible = batch.ok.copy()
    feasible[feasible] = inside_limits(arm, batch.q[feasible])
    mask = feasible.reshape(rows, samples)
    step = _TWO_PI / samples
    found: list[list[Arc]] = []
    for line in mask:
        if line.all():
            found.append([(-math.pi, _TWO_PI)])
            continue
        if not line.any():
            found.append([])
            continue
        shift = int(np.flatnonzero(~line)[0])  # start the scan at an infeasible sample
        rolled = np.roll(line, -shift)
        edges = np.diff(np.concatenate([[0], rolled.astype(np.int8), [0]]))
        begin, end = np.flatnonzero(edges == 1), np.flatnonzero(edges == -1) - 1
        pairs = zip(begin, end, strict=True)
        found.append([(psi[(b + shift) % samples], (e - b) * step) for b, e in pairs])
    return found


# ------------------------------------------------------------------ chaining the arcs
def _overlap(a: Arc, b: Arc) -> bool:
    """Whether arcs a and b share an arm angle."""
    if a[1] >= _TWO_PI or b[1] >= _TWO_PI:
        return True
    return (b[0] - a[0]) % _TWO_PI <= a[1] or (a[0] - b[0]) % _TWO_PI <= b[1]


def widest_chain(rows: Sequence[list[Arc]]) -> tuple[float, list[int] | None, int]:
    """The chain of one arc per sample, each overlapping the one before, whose shortest arc is
    longest: (that length, rad, the arc index of every sample, N), or (-1, None, k) when no
    chain gets past sample k - 1 (k samples reached)."""
    value = [length for _, length in rows[0]]  # the best chain's width ending at each arc
    if not value:
        return -1.0, None, 0
    links: list[list[int]] = []
    for k in range(1, len(rows)):
        previous = rows[k - 1]
        alive = [j for j in range(len(previous)) if value[j] >= 0.0]
        order = sorted(alive, key=lambda j: -value[j])
        new, link = [], []
        for arc in rows[k]:
            chosen = next((j for j in order if _overlap(previous[j], arc)), -1)
            link.append(chosen)
            new.append(min(arc[1], value[chosen]) if chosen >= 0 else -1.0)
        if not any(v >= 0.0 for v in new):
            return -1.0, None, k
        value = new
        links.append(link)
    end = int(np.argmax(value))
    chain = [end]
    for link in reversed(links):
        chain.append(link[chain[-1]])
    chain.reverse()
    return float(value[end]), chain, len(rows)


# ------------------------------------------------------------------ the margins of a chain
def limit_margin(arm: SRSArm, q: np.ndarray) -> np.ndarray:
    """Per row of robot joint angles (n, 7), rad: min over the joints with finite limits of
    1 - |theta - centre| / half-range (1 at every centre, 0 at a limit, < 0 outside; 1 for an
    arm without limits)."""
    if arm.position_limits is None:
        return np.ones(len(q))
    lower, upper = np.asarray(arm.lower_limits), np.asarray(arm.upper_limits)
    finite = np.isfinite(lower) & np.isfinite(upper)
    if not finite.any():
        return np.ones(len(q))
    centre, half = 0.5 * (lower + upper)[finite], 0.5 * (upper - lower)[finite]
    return np.min(1.0 - np.abs(q[:, finite] - centre) / half, axis=1)


def elbow_margin(arm: SRSArm, q: np.ndarray) -> np.ndarray:
    """|S4| = |sin q4| (model angle) of every row of robot joint angles (n, 7)."""
    model = arm.joint_signs[3] * q[:, 3] + arm.joint_offsets[3]
    return np.abs(np.sin(model))


def _candidate_angles(chain_arcs: list[Arc], samples: int | None) -> np.ndarray:
    """The arm angles tried at every sample of a chain (N, HELD_CANDIDATES), rad: points at
    fractions (i + 1/2) / HELD_CANDIDATES of each arc (the middle one its midpoint), for the
    sampled baseline each moved to the nearest of its checked samples."""
    starts = np.array([start for start, _ in chain_arcs])[:, None]
    lengths = np.array([length for _, length in chain_arcs])[:, None]
    fractions = (np.arange(HELD_CANDIDATES) + 0.5) / HELD_CANDIDATES
    if samples is None:
        return starts + fractions * lengths
    step = _TWO_PI / samples
    return starts + step * np.round(fractions * lengths / step)


def _chain_margins(
    arm: SRSArm,
    local: np.ndarray,
    rows: list[list[Arc]],
    chains: dict[int, list[int]],
    branch: Branch,
    samples: int | None,
) -> dict[int, Margins]:
    """The margins of the chain of every base m in ``chains`` (sample count N = len(chain)):
    per sample the candidate arm angle of the largest joint-limit margin is held. A base whose
    held angles the closed form does not answer everywhere is left out."""
    if not chains:
        return {}
    bases = list(chains)
    count, tries = len(chains[bases[0]]), HELD_CANDIDATES
    tried, widths, begins = [], [], []
    for m in bases:
        chain_arcs = [rows[m * count + k][i] for k, i in enumerate(chains[m])]
        tried.append(_candidate_angles(chain_arcs, samples))
        widths.append(np.minimum([length for _, length in chain_arcs], _TWO_PI))
        begins.append(np.array([start for start, _ in chain_arcs]))
    index = np.concatenate([np.arange(m * count, (m + 1) * count) for m in bases])
    psi = np.concatenate(tried).ravel()
    batch = ik_batch(arm, np.repeat(local[index], tries, axis=0), wrap_angle(psi), branch)
    margin = np.where(batch.ok, limit_margin(arm, batch.q), -np.inf).reshape(-1, tries)
    pick = np.argmax(margin, axis=1)
    rows_q = batch.q.reshape(-1, tries, 7)[np.arange(len(pick)), pick]
    held = psi.reshape(-1, tries)[np.arange(len(pick)), pick]
    limits = margin[np.arange(len(pick)), pick]
    found: dict[int, Margins] = {}
    for k, m in enumerate(bases):
        piece = slice(k * count, (k + 1) * count)
        if not np.all(np.isfinite(limits[piece])):
            continue
        q = rows_q[piece]
        angle = np.unwrap(held[piece])
        start = begins[k] + _TWO_PI * np.floor((angle - begins[k]) / _TWO_PI)
        found[m] = Margins(angle, widths[k], start, elbow_margin(arm, q), limits[piece], q)
    return found


# ------------------------------------------------------------------ scoring the bases
def _all_rows(arm: SRSArm, local: np.ndarray, samples: int | None) -> list[list[list[Arc]]]:
    """The arcs of every row on each branch of BRANCHES: exact (the intervals of
    :func:`srsik.maps.records.pose_records`), or the baseline's at ``samples`` angles."""
    if samples is None:
        return [_flat_arcs(sets) for sets in pose_records(arm, local).intervals]
    return [_sampled_arcs(arm, local, branch, samples) for branch in BRANCHES]


def score_bases(
    arm: SRSArm,
    poses: ArrayLike,
    bases: ArrayLike,
    criterion: str = "combined",
    sampled: int | None = None,
) -> tuple[Candidates, list[Margins | None]]:
    """Every base (M, 4, 4) (or one (4, 4)) scored for the task ``poses`` (N, 4, 4) on its
    best branch, as :func:`place` scores its grid (``sampled`` as there): the table and the
    margins of each base (None where not executable). The bases go in chunks of about
    CHUNK_ROWS task poses.

    Raises:
        InvalidInputError: a bad pose in ``poses`` or ``bases`` (the row named).
        InvalidParameterError: a bad ``criterion`` or ``sampled``.
    """
    check_arm(arm)
    name = check_criterion(criterion)
    if sampled is not None:
        sampled = check_integer(sampled, "sampled", 3, 100_000)
    task, candidates = as_poses(poses, "poses"), _checked_bases(bases)
    step = max(1, CHUNK_ROWS // len(task))
    parts = [
        _score_chunk(arm, task, candidates[k : k + step], name, sampled)
        for k in range(0, len(candidates), step)
    ]
    tables = [table for table, _ in parts]
    fields = ("scores", "executable", "branches", "width", "elbow", "limits")
    joined = {field: np.concatenate([getattr(t, field) for t in tables]) for field in fields}
    margins = [found for _, chunk in parts for found in chunk]
    return Candidates(bases=candidates, **joined), margins


def _score_chunk(
    arm: SRSArm,
    poses: np.ndarray,
    bases: np.ndarray,
    criterion: str,
    samples: int | None,
) -> tuple[Candidates, list[Margins | None]]:
    """:func:`score_bases` on checked arguments, in one piece."""
    count, total = len(poses), len(bases)
    local = _local_poses(bases, poses)
    scores = np.full(total, -math.inf)
    branches = np.zeros((total, 3), dtype=np.int64)
    worst = np.full((3, total), np.nan)
    margins: list[Margins | None] = [None] * total
    for branch, rows in zip(BRANCHES, _all_rows(arm, local, samples), strict=True):
        chains: dict[int, list[int]] = {}
        for m in range(total):
            _, chain, reached = widest_chain(rows[m * count : (m + 1) * count])
            if chain is not None:
                chains[m] = chain
            elif margins[m] is None and reached / count - 1.0 > scores[m]:
                scores[m], branches[m] = reached / count - 1.0, branch
        for m, found in _chain_margins(arm, local, rows, chains, branch, samples).items():
            score = float(np.min(found.per_sample(criterion)))
            if margins[m] is None or score > scores[m]:
                scores[m], branches[m], margins[m] = score, branch, found
                worst[:, m] = found.width.min(), found.elbow.min(), found.limits.min()
    executable = np.array([found is not None for found in margins], dtype=bool)
    table = Candidates(bases, scores, executable, branches, worst[0], worst[1], worst[2])
    return table, margins


def _checked_bases(bases: ArrayLike) -> np.ndarray:
    """Candidate bases as (M, 4, 4) rigid transforms (one (4, 4) base is M = 1)."""
    array = as_array(bases, "bases", "(M, 4, 4) or (4, 4)")
    if array.ndim == 2:
        array = array[None]
    checked = as_poses(array, "bases")
    if len(checked) > MAX_BASES:
        raise InvalidParameterError("bases", f"{len(checked)} bases", f"at most {MAX_BASES}")
    return checked


def _checked_step(refine_step: object) -> tuple[float, float]:
    """The refinement's first step (metres, radians), both > 0."""
    values = as_array(refine_step, "refine_step", "(2,)")
    if values.shape != (2,):
        raise ShapeError("refine_step", "(2,)", values.shape)
    step = tuple(as_scalar(value, "refine_step") for value in values)
    if not (0.0 < step[0] <= 10.0 and 0.0 < step[1] <= math.pi):
        raise InvalidParameterError("refine_step", refine_step, "must be in (0, 10] m, (0, pi] rad")
    return step[0], step[1]


def _refine(
    arm: SRSArm,
    poses: np.ndarray,
    start: np.ndarray,
    criterion: str,
    samples: int | None,
    step: tuple[float, float],
    evaluations: int,
) -> tuple[np.ndarray, float, Branch, Margins | None]:
    """Nelder-Mead over (dx, dy, dyaw) of the base start @ base_pose(dx, dy, dyaw) (a move in
    the start base's own x-y plane and a turn about its z axis) from the start itself."""
    seen: dict[tuple[float, ...], tuple[float, Branch, Margins | None]] = {}

    def moved(p: np.ndarray) -> np.ndarray:
        return start @ base_pose(float(p[0]), float(p[1]), float(p[2]))

    def cost(p: np.ndarray) -> float:
        table, margins = _score_chunk(arm, poses, moved(p)[None], criterion, samples)
        seen[tuple(p)] = (float(table.scores[0]), _branch(table.branches[0]), margins[0])
        return -float(table.scores[0])

    dx, dyaw = step
    simplex = np.array([[0.0, 0.0, 0.0], [dx, 0.0, 0.0], [0.0, dx, 0.0], [0.0, 0.0, dyaw]])
    result = minimize(
        cost,
        np.zeros(3),
        method="Nelder-Mead",
        options={"initial_simplex": simplex, "maxfev": evaluations, "xatol": 1e-5, "fatol": 1e-9},
    )
    best = max(seen, key=lambda key: seen[key][0]) if seen else tuple(result.x)
    score, branch, margins = seen[best]
    return moved(np.array(best)), score, branch, margins


def _branch(row: np.ndarray) -> Branch:
    """A (3,) row of signs as a branch tuple."""
    return (int(row[0]), int(row[1]), int(row[2]))


def place(
    arm: SRSArm,
    task: FlangePath | ArrayLike,
    bases: ArrayLike,
    *,
    criterion: str = "combined",
    refine: bool = True,
    samples: int = DEFAULT_SAMPLES,
    sampled: int | None = None,
    refine_step: ArrayLike = (0.05, 0.1),
    evaluations: int = 200,
) -> Placement:
    """The base, among ``bases`` and then refined, from which ``arm`` runs ``task`` on one
    branch with the best worst margin (module docstring; ``docs/placement.md``).

    Args:
        task: a flange path (sampled at ``samples`` points) or TCP poses (N, 4, 4), task frame.
        bases: candidate bases (M, 4, 4) or one (4, 4), task frame (e.g. :func:`base_grid`).
        criterion: one of :data:`CRITERIA`.
        refine: run Nelder-Mead (scipy) over a move of the grid's best base in its own x-y
            plane and a turn about its z axis, first step ``refine_step`` (m, rad), at most
            ``evaluations`` scores; kept only if it scores higher.
        sampled: None for the exact arm-angle intervals; n for the baseline that tries the
            closed form at n arm angles per pose and branch (:data:`BASELINE_SAMPLES`).

    Raises:
        InvalidParameterError: a bad ``criterion``, ``samples``, ``sampled``, ``refine``,
            ``refine_step`` or ``evaluations``, or ``task`` not a path or poses.
        InvalidInputError: a bad pose in ``task`` or ``bases`` (the row named).
    """
    check_arm(arm)
    name = check_criterion(criterion)
    if not isinstance(refine, bool):
        raise InvalidParameterError("refine", refine, "must be True or False")
    if sampled is not None:
        sampled = check_integer(sampled, "sampled", 3, 100_000)
    budget = check_integer(evaluations, "evaluations", 1, 100_000)
    step = _checked_step(refine_step)
    poses = task_poses(task, samples)
    table, margins = score_bases(arm, poses, bases, name, sampled)
    candidates = table.bases
    best = table.best
    base, score = candidates[best], float(table.scores[best])
    branch, found = _branch(table.branches[best]), margins[best]
    improved = False
    if refine:
        moved, new_score, new_branch, new_found = _refine(
            arm, poses, base, name, sampled, step, budget
        )
        if new_score > score:
            base, score, branch, found, improved = moved, new_score, new_branch, new_found, True
    return Placement(base, branch, score, name, found, table, improved, poses)
