"""neatgru_controller library of neatnav."""

import os as _os

# numba's OpenMP threads otherwise spin-wait between kernel calls, which starves the other core.
_os.environ.setdefault("OMP_WAIT_POLICY", "PASSIVE")
