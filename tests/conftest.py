import os

import matplotlib
from hypothesis import settings

matplotlib.use("Agg")

# CI runs the same examples every time (a failure is reproducible, never a fluke of the draw)
settings.register_profile("ci", derandomize=True, deadline=None)
settings.register_profile("dev", deadline=None)
settings.load_profile("ci" if os.environ.get("CI") else "dev")
