"""footbot_sim: the Foot-bot simulator of neatnav (environments, A*, batched and pymunk engines)."""

import os as _os

# numba's OpenMP threads otherwise spin-wait between kernel calls, which starves the other core.
_os.environ.setdefault("OMP_WAIT_POLICY", "PASSIVE")
