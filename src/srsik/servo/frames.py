"""The servo's command frames: a twist of a reference point, in the world or the tool frame,
as the solver's TCP twist in the world frame."""

from __future__ import annotations

import numpy as np

#: ``"world"``: [v; omega] in the world (base) frame; ``"tool"``: in the TCP frame.
FRAMES = ("world", "tool")


def tcp_twist(
    twist: np.ndarray, frame: str, tcp_pose: np.ndarray | None, point: np.ndarray | None
) -> np.ndarray:
    """The TCP twist [v_tcp; omega] (6,), world frame, m/s and rad/s, of a command.

    Args:
        twist: [v; omega] (6,): v the velocity of the reference point, both in ``frame``.
        frame: one of :data:`FRAMES`.
        tcp_pose: the TCP pose (4, 4), world frame (needed for ``"tool"`` or a point).
        point: the reference point in the TCP frame (3,), metres; None for the TCP itself.

    The rigid-body relation v_tcp = v_ref + omega x (p_tcp - p_ref), with
    p_ref = p_tcp + R_tcp point, so v_tcp = v_ref - omega x (R_tcp point).
    """
    if frame == "world" and point is None:
        return twist
    assert tcp_pose is not None
    r = tcp_pose[:3, :3].tolist()  # plain floats: a 3-vector product is cheaper than numpy's
    v, omega = twist[:3].tolist(), twist[3:].tolist()
    if frame == "tool":
        v, omega = _rotate(r, v), _rotate(r, omega)
    if point is not None:
        x, y, z = _rotate(r, point.tolist())
        a, b, c = omega
        v = [v[0] - (b * z - c * y), v[1] - (c * x - a * z), v[2] - (a * y - b * x)]
    return np.array(v + omega)


def _rotate(r: list[list[float]], x: list[float]) -> list[float]:
    """r @ x for a 3x3 matrix and a 3-vector as lists."""
    return [row[0] * x[0] + row[1] * x[1] + row[2] * x[2] for row in r]
