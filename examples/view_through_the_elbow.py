"""Watch an iiwa 14 pass full extension in the browser: a run file and one offline HTML page.

The wrist is pushed straight away from the shoulder at 0.25 m/s (turning 0.2 rad/s about the
base z axis) from a bent elbow. The singularity-consistent solver slows the arm near S4 = 0,
passes the stretched elbow at about 1.03 s and then runs back along the line (the paper's
reflection). The run is written as RUN.npz (``srsik.viewer.save_run``) and as one
self-contained HTML file (``srsik.viewer.export_html``) that plays in any browser with no
Python and no network: open it, press play, drag the timeline.

Run:  python examples/view_through_the_elbow.py [OUT_DIR]      (needs: pip install 'srsik[view]')
Then: srsik view OUT_DIR/through_the_elbow.npz                 (the live viewer, 127.0.0.1:8080)
"""

from __future__ import annotations

import sys
from pathlib import Path

import numpy as np

import srsik
from srsik.viewer import export_html, save_run


def main(out: str | Path = ".", duration: float = 3.0, dt: float = 5e-3) -> dict[str, Path]:
    arm = srsik.SRSArm.kuka_iiwa14()
    q0 = np.radians([10.0, 40.0, -20.0, 70.0, 10.0, -50.0, 30.0])
    outwards = arm.wrist_center(q0) - arm.shoulder
    twist = np.concatenate([0.25 * outwards / np.linalg.norm(outwards), [0.0, 0.0, 0.2]])
    solver = srsik.SingularityConsistentSolver(arm)
    run = srsik.simulate(solver, q0, srsik.ConstantTwist(twist), duration, dt, progress=False)
    crossings = srsik.motion.metrics.crossing_times(run)
    print("S4 = 0 crossings (s):", ", ".join(f"{t:.3f}" for t in crossings) or "none")
    print(f"scale b from {run.scale.min():+.2f} to {run.scale.max():+.2f}")

    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    run_file = save_run(out / "through_the_elbow.npz", run, arm)
    page = export_html(run, out / "through_the_elbow.html", arm)
    print(f"run file: {run_file} ({run_file.stat().st_size / 1e3:.0f} kB)")
    print(f"page: {page} ({page.stat().st_size / 1e6:.2f} MB, plays offline)")
    return {"run": run_file, "html": page}


if __name__ == "__main__":
    main(sys.argv[1] if len(sys.argv) > 1 else ".")
