"""How the hot numba kernels are compiled: one set of flags, one way to compile a body under two names.

Every kernel on the evaluation path (physics, sensors, network, the whole-episode driver) compiles
without numba's NRT (its reference counting). A kernel compiled so may not allocate, so the drivers pass
every scratch array in; in exchange no array argument, tuple unpacking or row view pays an atomic
increment and decrement, which took two thirds of a tick's time before (perf, issue 19). The flags change
no arithmetic: results are bit-identical with or without them.
"""

from __future__ import annotations

import types
from collections.abc import Callable
from typing import Any, TypeVar, cast

import numba

F = TypeVar("F", bound=Callable[..., Any])

# cache: compiled code is kept on disk (NUMBA_CACHE_DIR), so a new process does not compile again.
HOT_FLAGS: dict[str, Any] = {"cache": True, "_nrt": False}


def hot(**flags: Any) -> Callable[[F], F]:
    """Decorator: `numba.njit` with HOT_FLAGS and `flags` (e.g. inline="always", error_model="numpy")."""

    def compile_hot(func: F) -> F:
        # HOT_FLAGS is a plain dict: numba's stubs do not know the private _nrt flag.
        return cast(F, numba.njit(**HOT_FLAGS, **flags)(func))

    return compile_hot


def compiled_as(body: Callable[..., Any], name: str, *, parallel: bool, **flags: Any) -> Any:
    """`body` compiled under its own name: prange threads over robots with parallel=True and runs as
    range without. A renamed copy of the function, because numba keys its disk cache by the function's
    name and bytecode, not by the compile flags: two dispatchers of one function would load each other's
    code. One body compiled twice gives bit-identical results on either.
    """
    func = types.FunctionType(body.__code__, body.__globals__, name)
    func.__qualname__ = name
    where = "threads over robots" if parallel else "on the calling thread: no thread start-up cost"
    func.__doc__ = f"{(body.__doc__ or '').rstrip('.')} ({where})."
    return hot(parallel=parallel, **flags)(func)
