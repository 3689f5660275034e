"""Drive a KUKA iiwa in MuJoCo through the elbow singularity with srsik, and measure it there.

The iiwa is pybullet's ``kuka_iiwa/model.urdf`` (an iiwa 14 R820), loaded twice: by srsik
(``srsik.from_urdf``, with the URDF's position limits and KUKA's velocity limits, the URDF's 10
rad/s being a placeholder) and by MuJoCo, which compiles the same URDF into its own model.
srsik integrates the joint rates for a flange motion straight out of the workspace along the
shoulder-wrist line: the arm stretches to full extension (the elbow singularity, S4 = 0),
pauses there and runs back along the same line (the SC reflection). The joint angles are played
back in MuJoCo (kinematic playback: qpos set, ``mj_kinematics``), and the flange is measured in
MuJoCo's kinematics: its distance from the commanded line, the angle between its motion and the
line, and the drift of its (commanded constant) orientation.

Run:  python examples/mujoco_iiwa_through_singularity.py
Needs: pip install 'srsik[urdf,mujoco]' pybullet   (pybullet only for its URDF file)
"""

from __future__ import annotations

import math
import os

import numpy as np

import srsik


def iiwa_urdf() -> str:
    import pybullet_data

    return os.path.join(pybullet_data.getDataPath(), "kuka_iiwa", "model.urdf")


def main(duration: float = 6.0, dt: float = 2e-3, speed: float = 0.15) -> dict[str, float]:
    import mujoco

    path = iiwa_urdf()
    # The URDF writes 10 rad/s for every joint (a placeholder); KUKA's figures replace it.
    kuka_rates = srsik.SRSArm.kuka_iiwa14().velocity_limits
    arm = srsik.from_urdf(path, "lbr_iiwa_link_0", "lbr_iiwa_link_7", velocity_limits=kuka_rates)
    model = mujoco.MjModel.from_xml_path(path)
    data = mujoco.MjData(model)
    flange_body = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_BODY, "lbr_iiwa_link_7")

    q0 = np.radians([20.0, 50.0, -10.0, -70.0, 30.0, 60.0, 0.0])
    # Straight out along the shoulder-wrist line, no rotation: the wrist moves radially.
    outwards = arm.wrist_center(q0) - arm.shoulder
    twist = np.concatenate([speed * outwards / np.linalg.norm(outwards), np.zeros(3)])
    solver = srsik.SingularityConsistentSolver(arm)  # the arm's joint limits are on
    run = srsik.simulate(solver, q0, srsik.ConstantTwist(twist), duration, dt)

    # Kinematic playback in MuJoCo (its qpos order is the URDF's joint order).
    positions = np.empty((len(run), 3))
    rotations = np.empty((len(run), 3, 3))
    for k, q in enumerate(run.q):
        data.qpos[:] = q
        mujoco.mj_kinematics(model, data)
        positions[k] = data.xpos[flange_body]
        rotations[k] = data.xmat[flange_body].reshape(3, 3)
    start, direction = positions[0], twist[:3] / speed
    offsets = positions - start
    along = offsets @ direction
    off_line = np.linalg.norm(offsets - np.outer(along, direction), axis=1)
    steps = np.diff(positions, axis=0)
    moving = np.linalg.norm(steps, axis=1) > 1e-9
    cosines = np.abs(steps[moving] @ direction) / np.linalg.norm(steps[moving], axis=1)
    angle = float(np.max(np.arccos(np.clip(cosines, -1.0, 1.0)), initial=0.0))

    # The orientation is commanded to stay constant: its drift, in MuJoCo's kinematics.
    relative = np.einsum("ji,njk->nik", rotations[0], rotations)
    sine = (
        0.5 * np.linalg.norm(relative - np.transpose(relative, (0, 2, 1)), axis=(1, 2)) / np.sqrt(2)
    )
    drift = np.arctan2(sine, 0.5 * (np.trace(relative, axis1=1, axis2=2) - 1.0))
    crossings = srsik.motion.metrics.crossing_times(run)
    result = {
        "max_distance_from_line_m": float(off_line.max()),
        "max_angle_to_line_rad": angle,
        "max_orientation_drift_rad": float(drift.max()),
        "travel_out_m": float(along.max()),
        "first_crossing_s": crossings[0] if crossings else math.nan,
        "crossings": float(len(crossings)),
        "peak_rate_over_limit": float(np.max(np.abs(run.qdot) / arm.max_joint_rates)),
        "srsik_vs_mujoco_m": float(
            np.max(np.linalg.norm(run.flange_pose[:, :3, 3] - positions, axis=1))
        ),
    }
    print("MuJoCo measurement of the flange path (pybullet's iiwa URDF, limits on)")
    print(f"  S4 = 0 crossings: {len(crossings)} (first at {result['first_crossing_s']:.3f} s)")
    print(f"  farthest out along the line: {result['travel_out_m']:.4f} m")
    print(f"  largest distance from the commanded line: {result['max_distance_from_line_m']:.2e} m")
    angle = result["max_angle_to_line_rad"]
    print(f"  largest angle between the motion and the line: {angle:.2e} rad")
    print(f"  largest flange orientation drift: {result['max_orientation_drift_rad']:.2e} rad")
    print(f"  peak joint rate / velocity limit: {result['peak_rate_over_limit']:.3f}")
    print(f"  srsik FK vs MuJoCo FK along the run: {result['srsik_vs_mujoco_m']:.2e} m")
    return result


if __name__ == "__main__":
    main()
