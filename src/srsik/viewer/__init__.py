"""Looking at arms and runs: figures of runs (matplotlib), loaded on first use.

``import srsik`` loads neither this package nor matplotlib; ``from srsik.viewer import
following_figure`` does.
"""

from srsik.viewer.figures import following_figure

__all__ = ["following_figure"]
