"""neatnav, the application: the `neatnav` command-line tool, the demo and the benchmarks.

A thin layer over the library packages (footbot_sim, ibug_controller, neatgru_controller,
evolution_manager): its modules parse arguments and call library functions; nothing below imports it.

`import neatnav` also registers the Gymnasium environments (`neatnav/FootbotMaze-v0`,
`neatnav/FootbotArena-v0`, see evolution_manager.gym), in either order of imports: at once when
gymnasium is already imported, else right after gymnasium's own import, so that the command line,
which never needs gymnasium, does not pay for importing it.
"""

from __future__ import annotations

import importlib.abc
import importlib.util
import sys
from collections.abc import Sequence
from importlib.machinery import ModuleSpec
from types import ModuleType


def _register_gym_envs() -> None:
    import evolution_manager.gym  # noqa: F401  (registers on import)


class _RegisterAfterGymnasium(importlib.abc.MetaPathFinder):
    """A one-shot import hook: when `gymnasium` is first imported, register the environments after it."""

    def find_spec(
        self, fullname: str, path: Sequence[str] | None, target: ModuleType | None = None
    ) -> ModuleSpec | None:
        """The real spec of `gymnasium`, whose loader registers the environments once it has run."""
        if fullname != "gymnasium":
            return None
        if self in sys.meta_path:
            sys.meta_path.remove(self)  # one shot: the other finders find gymnasium
        spec = importlib.util.find_spec(fullname)
        loader = spec.loader if spec is not None else None
        if loader is None or not hasattr(loader, "exec_module"):
            return spec
        run_module = loader.exec_module

        def exec_then_register(module: ModuleType) -> None:
            run_module(module)
            _register_gym_envs()

        loader.exec_module = exec_then_register  # type: ignore[method-assign]
        return spec


if "gymnasium" in sys.modules:
    _register_gym_envs()
elif importlib.util.find_spec("gymnasium") is not None and not any(
    isinstance(finder, _RegisterAfterGymnasium) for finder in sys.meta_path
):
    sys.meta_path.insert(0, _RegisterAfterGymnasium())
