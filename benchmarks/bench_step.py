"""Median time per velocity-IK step: srsik against Pinocchio, mink, Drake and pink.

Runs ``srsik bench`` (the harness is ``srsik.bench``); the arguments are the command's, e.g.

    python benchmarks/bench_step.py --samples 100 --repeats 10 --skip-batch
    python benchmarks/bench_step.py --peers srsik-compiled --busy 0 3   # the batch under load

``--busy K ...`` starts K busy-loop processes for each entry of the batch-under-load table
(killed when its measurement ends); ``--busy`` alone skips that table.

The peers come with ``pip install 'srsik[bench]'``; a missing one is skipped with a message.
"""

from __future__ import annotations

import sys
from pathlib import Path

try:
    import srsik  # noqa: F401
except ImportError:  # run from a checkout without installing: use its src/
    sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "src"))

from srsik.cli import main

if __name__ == "__main__":
    sys.exit(main(["bench", *sys.argv[1:]]))
