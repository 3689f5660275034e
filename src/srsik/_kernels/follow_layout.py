"""Where the compiled path follower reads a flange path and its own settings (flat arrays).

A path is a table of segment rows (K, ROW_SIZE), a data array the spline rows point into, and
the segments' offsets in the path's s (K + 1,). Each row copies what one shipped segment
(``StraightPath``, ``ArcPath``, ``SplinePath``; ``compiled_form()``) evaluates. Numba-free:
filled here, read by :mod:`srsik._kernels.follow_kernels`.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence

import numpy as np

# ------------------------------------------------------------------ a segment's row
KIND = 0  # STRAIGHT, ARC or SPLINE
S_START = 1  # the segment's own s_start
ROTATION = 2  # 9 entries, row-major: the start (first) rotation
# StraightPath
POSITION, DIRECTION, RATE, TURN_SINE, TURN_COSINE, TANGENT = 11, 14, 17, 18, 27, 36
# ArcPath
ALONG, RADIAL, BINORMAL, RADIUS, ROTATE, SKEW, SKEW2, AXIS = 11, 14, 17, 20, 21, 22, 31, 40
# SplinePath: where its knots, position and rotation-vector pieces start in the data array
HELD, KNOTS, PIECES, POSITIONS, TURNS = 11, 12, 13, 14, 15
ROW_SIZE = 43

STRAIGHT, ARC, SPLINE = 0.0, 1.0, 2.0

# ------------------------------------------------------------------ the follower's settings
PATH_START, PATH_END, SPEED, GAIN, PASS_TOLERANCE, COMPOSITE = 0, 1, 2, 3, 4, 5
HAS_TIP, TIP = 6, 7  # 9 entries, row-major SRSArm.tip_rotation
HAS_TOOL, TOOL = 16, 17  # 16 entries, row-major SRSArm.tool_pose
HAS_BASE, BASE = 33, 34  # 16 entries, row-major SRSArm.base_pose
TOOL_INVERSE = 50  # 16 entries, row-major T_tool^-1
SHOULDER = 66  # 3 entries: SRSArm.shoulder, world frame
PRODUCT, OUTER_SQUARED, INNER_SQUARED = 69, 70, 71  # d3 d5, (d3 + d5)^2, (d3 - d5)^2
THRESHOLD = 72  # the SC region's eps (PathFollower.threshold)
SETTINGS_SIZE = 73

# ------------------------------------------------------------------ a tangent window's row
CONTACT, OUTER, BAND, NODE_COUNT, NODES, SLOPES, S4_SIGN = 0, 1, 2, 3, 4, 8, 12
WINDOW_SIZE = 13

# ------------------------------------------------------------------ status codes
OK = 0
PYTHON = 1  # the step must be taken by the Python follower (it reports or raises there)
# The arm is on the other side of the boundary from the followed branch: the solver itself
# solves the command (its reversal report reads every such solve). The results hold the
# command (COMMAND) and q (Q_COPY); the rates hold the speed at S_SPEED and whether s waits at
# a corner at S_WAITS (1.0 / 0.0).
SOLVER = 2
S_SPEED, S_WAITS = 7, 0

_ENTRIES: dict[str, tuple[tuple[str, int], ...]] = {
    "straight": (
        ("position", POSITION),
        ("direction", DIRECTION),
        ("rate", RATE),
        ("turn_sine", TURN_SINE),
        ("turn_cosine", TURN_COSINE),
        ("tangent", TANGENT),
    ),
    "arc": (
        ("along", ALONG),
        ("radial", RADIAL),
        ("binormal", BINORMAL),
        ("radius", RADIUS),
        ("rotate", ROTATE),
        ("skew", SKEW),
        ("skew2", SKEW2),
        ("axis", AXIS),
    ),
}
_KINDS = {"straight": STRAIGHT, "arc": ARC, "spline": SPLINE}


def window_table(forms: Sequence[Mapping[str, object]]) -> np.ndarray:
    """The rows (W, WINDOW_SIZE) of tangent windows' factors (``TangentFactor.compiled_form()``,
    at most four nodes each), read-only (one unused row when there are none)."""
    rows = np.zeros((max(1, len(forms)), WINDOW_SIZE))
    for row, form in zip(rows, forms, strict=False):
        nodes = np.asarray(form["nodes"], dtype=float)
        row[CONTACT], row[BAND] = float(form["contact"]), float(form["band"])  # type: ignore[arg-type]
        row[OUTER] = 1.0 if form["outer"] else 0.0
        row[NODE_COUNT] = nodes.size
        row[NODES : NODES + nodes.size] = nodes
        row[SLOPES : SLOPES + nodes.size] = np.asarray(form["slopes"], dtype=float)
        row[S4_SIGN] = float(form["s4_sign"])  # type: ignore[arg-type]
    rows.flags.writeable = False
    return rows


def path_table(
    forms: Sequence[Mapping[str, object]], offsets: np.ndarray
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(rows (K, ROW_SIZE), data, offsets (K + 1,)) of segments' ``compiled_form()``s, each
    read-only; ``offsets``: where each segment starts in the path's s, and the path's end."""
    rows = np.zeros((len(forms), ROW_SIZE))
    data: list[np.ndarray] = []
    used = 0
    for row, form in zip(rows, forms, strict=True):
        kind = str(form["kind"])
        row[KIND] = _KINDS[kind]
        row[S_START] = float(form["s_start"])  # type: ignore[arg-type]
        row[ROTATION : ROTATION + 9] = np.asarray(form["rotation"], dtype=float).ravel()
        if kind == "spline":
            knots = np.asarray(form["knots"], dtype=float)
            pieces = [
                np.asarray(form[name], dtype=float).ravel() for name in ("positions", "turns")
            ]
            row[HELD] = 1.0 if form["held"] else 0.0
            row[PIECES] = len(knots) - 1
            row[KNOTS], row[POSITIONS] = used, used + len(knots)
            row[TURNS] = row[POSITIONS] + len(pieces[0])
            data += [knots, *pieces]
            used = int(row[TURNS]) + len(pieces[1])
            continue
        for name, index in _ENTRIES[kind]:
            value = np.asarray(form[name], dtype=float).ravel()
            row[index : index + len(value)] = value
    flat = np.concatenate(data) if data else np.zeros(1)
    table = (rows, flat, np.array(offsets, dtype=float))
    for array in table:
        array.flags.writeable = False
    return table
