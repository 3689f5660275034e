"""A scripted spacemouse through full extension: srsik.Servo at 1 kHz on the KUKA iiwa 14.

The signal, in the world frame (the velocity of the TCP): 2 s pushing the wrist straight out
from the shoulder (through where the arm would stretch), 1 s turning tangentially (a rotation
about the shoulder), 1 s pulling in, then 6 s of slow random motion with noise, with a 0.3 s
gap where the device sends nothing (the servo times out and brakes). Each boundary rule runs
the same script, the twist through a 30 ms first-order filter (``command_filter``); the table
gives, from the commanded qdot sequence itself, the largest angle between J(q) qdot and the
twist followed (``ServoStep.twist``) where the command is followed, the peak velocity and
acceleration as fractions of the limits, the joint-4 rate's sign changes (during the push,
and in all), the smallest |S4| and the cycles each status held.

    python examples/servo_teleoperation.py
"""

from __future__ import annotations

import sys
from pathlib import Path

import numpy as np

try:
    import srsik
except ImportError:  # run from a checkout without installing: use its src/
    sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "src"))
    import srsik

ARM = srsik.SRSArm.kuka_iiwa14()
DT = 0.001
Q0 = np.radians([10.0, 40.0, 0.0, -60.0, 0.0, 40.0, 0.0])


def radial(q: np.ndarray) -> np.ndarray:
    d = ARM.wrist_center(q) - ARM.shoulder
    return d / np.linalg.norm(d)


def spacemouse(t: float, q: np.ndarray, rng: np.random.Generator) -> np.ndarray | None:
    """The device's twist at time t (s), or None while it sends nothing."""
    if t < 2.0:
        return np.concatenate([0.25 * radial(q), np.zeros(3)])
    if t < 3.0:  # about a horizontal axis through the shoulder: keeps r
        axis = np.cross(radial(q), [0.0, 0.0, 1.0])
        omega = 0.4 * axis / np.linalg.norm(axis)
        return np.concatenate([np.cross(omega, ARM.fk(q)[:3, 3] - ARM.shoulder), omega])
    if t < 4.0:
        return np.concatenate([-0.2 * radial(q), np.zeros(3)])
    if 6.0 <= t < 6.3:
        return None
    slow = np.array([0.15, 0.12, 0.1, 0.3, 0.25, 0.3]) * np.sin(
        2 * np.pi * np.array([0.21, 0.33, 0.17, 0.4, 0.27, 0.5]) * t + np.arange(6)
    )
    return slow + rng.normal(0.0, 0.005, 6)


def run(boundary: str, duration: float, command_filter: float) -> dict[str, object]:
    solver = srsik.SingularityConsistentSolver(ARM)
    servo = srsik.Servo(solver, DT, boundary=boundary, command_filter=command_filter)
    rng = np.random.default_rng(0)
    q = Q0.copy()
    qs, qdots, wanted, statuses, s4 = [], [], [], [], []
    for k in range(int(round(duration / DT))):
        step = servo.step(q, spacemouse(k * DT, q, rng))
        qs.append(q)
        qdots.append(step.qdot.copy())
        wanted.append(step.scale * step.twist)
        statuses.append(step.status)
        s4.append(step.abs_s4)
        q = step.q_next.copy()
    qs, qdots, wanted = np.array(qs), np.array(qdots), np.array(wanted)
    achieved = np.einsum("nij,nj->ni", ARM.jacobian_batch(qs), qdots)
    rows = np.linalg.norm(wanted, axis=1) > 0.0
    unit = wanted[rows] / np.linalg.norm(wanted[rows], axis=1)[:, None]
    along = np.einsum("ni,ni->n", achieved[rows], unit)
    across = np.linalg.norm(achieved[rows] - along[:, None] * unit, axis=1)
    change = np.diff(np.vstack([np.zeros(7), qdots]), axis=0) / DT
    push = int(round(2.0 / DT))  # the outward push: 0 to 2 s
    counts = {f.name: sum(f in s for s in statuses) for f in srsik.ServoStatus if f.value}
    return {
        "boundary": boundary,
        "direction error (rad)": float(np.arctan2(across, along).max()),
        "peak |qdot| / limit": float(np.max(np.abs(qdots) / servo.velocity_limits)),
        "peak |qddot| / limit": float(np.max(np.abs(change) / servo.acceleration_limits)),
        "joint-4 sign changes, push": _sign_changes(qdots[:push, 3]),
        "joint-4 sign changes, all": _sign_changes(qdots[:, 3]),
        "smallest |S4|": float(min(s4)),
        "inside position limits": bool(
            np.all(qs >= ARM.lower_limits) and np.all(qs <= ARM.upper_limits)
        ),
        "statuses": counts,
    }


def _sign_changes(rate: np.ndarray) -> int:
    signs = np.sign(rate[np.abs(rate) > 1e-12])
    return int(np.sum(signs[1:] != signs[:-1]))


def main(duration: float = 10.0, command_filter: float = 0.03) -> list[dict[str, object]]:
    results = [run(b, duration, command_filter) for b in ("hold", "reflect", "pass")]
    print(
        f"KUKA iiwa 14, 1 kHz, {duration:g} s of a scripted spacemouse through full extension"
        f" (command filter {command_filter * 1e3:g} ms)"
    )
    keys = [k for k in results[0] if k not in ("boundary", "statuses")]
    print("| boundary | " + " | ".join(keys) + " |")
    print("| --- |" + " ---: |" * len(keys))
    for r in results:
        values = [f"{r[k]:.3g}" if isinstance(r[k], float) else str(r[k]) for k in keys]
        print(f"| {r['boundary']} | " + " | ".join(values) + " |")
    print()
    print(
        "cycles per status: "
        + "; ".join(
            f"{r['boundary']}: " + ", ".join(f"{n} {c}" for n, c in r["statuses"].items() if c)
            for r in results
        )
    )
    return results


if __name__ == "__main__":
    main()
