"""A registry of named plugins: built-in modules, modules named in an environment variable, entry points.

`PluginRegistry(what, attribute, builtin_modules, env, group)` holds values by name. On the first lookup
of an unknown name (and on `names()`) it imports, once each: the built-in modules, the modules named in
`$env` (comma-separated `module` or `module:attribute`) and the values of the installed entry points of
`group`. A module offers its plugin as a module-level `attribute` (e.g. `EXPERIMENT`), or several as the
plural (`EXPERIMENTS`). Worker processes inherit the environment, so they find the same plugins. Used by
`experiment.registry` (experiments), `experiment.controller` (controllers) and `evaluation.objective`
(objectives).
"""

from __future__ import annotations

import importlib
import os
from collections.abc import Callable
from importlib import metadata
from typing import Any, Generic, TypeVar

T = TypeVar("T")


class PluginRegistry(Generic[T]):
    """Named values of one kind (see the module docstring)."""

    def __init__(
        self,
        what: str,
        attribute: str,
        builtin_modules: tuple[str, ...],
        env: str,
        group: str,
        *,
        accepts: Callable[[Any], bool],
        name_of: Callable[[T], str],
        on_register: Callable[[T], object] | None = None,
    ) -> None:
        self.what, self.attribute, self.env, self.group = what, attribute, env, group
        self.builtin_modules = builtin_modules
        self._accepts, self._name_of, self._on_register = accepts, name_of, on_register
        self._values: dict[str, T] = {}
        self._loaded: list[str] = []  # specs already imported
        self._entry_points: list[str] | None = None  # the installed entry points' values, read once

    def register(self, value: T) -> T:
        """Add `value` under its name (again with the same object is a no-op; another value under a
        taken name is a ValueError). Returns it."""
        if not self._accepts(value):
            raise TypeError(f"register: expected {self.what}, got {type(value).__name__}")
        name = self._name_of(value)
        known = self._values.get(name)
        if known is not None and known is not value:
            raise ValueError(f"{self.what} {name!r} is already registered")
        self._values[name] = value
        if self._on_register is not None:
            self._on_register(value)
        return value

    def get(self, name: str) -> T:
        """The value registered as `name`; ValueError naming the known names otherwise."""
        found = self._values.get(name)
        if found is None:
            self._load_all()
            found = self._values.get(name)
        if found is None:
            expected = ", ".join(self.names())
            raise ValueError(f"{self.what}: unknown value {name!r:.100} (expected one of {expected})")
        return found

    def names(self) -> tuple[str, ...]:
        """Every known name (the built-ins first, then plugins in load order)."""
        self._load_all()
        return tuple(self._values)

    def values(self) -> tuple[T, ...]:
        """Every known value."""
        self._load_all()
        return tuple(self._values.values())

    def _specs(self) -> list[str]:
        specs = [s.strip() for s in os.environ.get(self.env, "").split(",") if s.strip()]
        if self._entry_points is None:
            self._entry_points = [ep.value for ep in metadata.entry_points(group=self.group)]
        return [*self.builtin_modules, *specs, *self._entry_points]

    def _load_all(self) -> None:
        for spec in self._specs():
            if spec not in self._loaded:
                for value in self._values_of(spec):
                    self.register(value)
                self._loaded.append(spec)

    def _values_of(self, spec: str) -> list[T]:
        module_name, _, attribute = spec.partition(":")
        try:
            found: Any = importlib.import_module(module_name)
            if attribute:
                found = getattr(found, attribute)
        except (ImportError, AttributeError) as exc:
            raise ValueError(f"{self.what} module {spec!r} (${self.env}): cannot be loaded ({exc})") from None
        if not attribute:
            found = getattr(found, f"{self.attribute}S", None) or [getattr(found, self.attribute, None)]
        values = [v for v in (found if isinstance(found, list | tuple) else [found]) if self._accepts(v)]
        if not values:
            raise ValueError(f"{self.what} module {spec!r}: defines no {self.attribute} ({self.what})")
        return values
