"""A* path lengths on the wall-pixel grid (facts §6).

Two lengths, on the same grid, cells and 8 moves (cost 1 straight, sqrt(2) diagonal, walls not inflated).
One rule beyond the original: a diagonal move between two wall pixels that touch at their corners is
refused, since it would pass through a solid diagonal wall. Grazing one wall corner stays allowed (the
original allows it, and the kim lengths depend on it); the original never crossed a diagonal wall on the
209 kim mazes, so their lengths are unchanged:

- `astar_original_m`: the original C++ A* reproduced step by step, *including its flaws*: a Manhattan
  heuristic (inadmissible on an 8-connected grid), open-list ties to the larger g then to the earlier
  insertion, the original neighbour order, reopening on a strictly lower g, and a stop as soon as the goal
  is *generated*. It is the L* every trajectory ratio of the paper divides by.
- `astar_m`: the true shortest path (A* with the admissible, consistent octile heuristic, stopping when the
  goal is expanded). Always <= `astar_original_m`.

The kernel is a numba function cached on disk, so a CLI call does not recompile it.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

from footbot_sim.environment import Environment

# Original neighbour order (row, column offsets), facts §6.
_NEIGHBOUR_DR = np.array([-1, -1, -1, 0, 1, 1, 1, 0], dtype=np.int64)
_NEIGHBOUR_DC = np.array([-1, 0, 1, -1, -1, 0, 1, 1], dtype=np.int64)

HEURISTIC_MANHATTAN = 0  # the original's (stop on generation)
HEURISTIC_OCTILE = 1  # admissible (stop on expansion): optimal


@njit(cache=True)
def _heap_less(f: np.ndarray, g: np.ndarray, stamp: np.ndarray, i: int, j: int) -> bool:
    # Lowest f first; ties to the larger g, then to the earlier insertion.
    if f[i] != f[j]:
        return f[i] < f[j]
    if g[i] != g[j]:
        return g[i] > g[j]
    return stamp[i] < stamp[j]


@njit(cache=True)
def _heap_swap(f: np.ndarray, g: np.ndarray, stamp: np.ndarray, node: np.ndarray, i: int, j: int) -> None:
    f[i], f[j] = f[j], f[i]
    g[i], g[j] = g[j], g[i]
    stamp[i], stamp[j] = stamp[j], stamp[i]
    node[i], node[j] = node[j], node[i]


@njit(cache=True)
def _astar_kernel(
    blocked: np.ndarray,
    start_r: int,
    start_c: int,
    goal_r: int,
    goal_c: int,
    heuristic: int,
    dr: np.ndarray,
    dc: np.ndarray,
) -> tuple[float, np.ndarray]:
    """g(goal) in cells (inf when unreachable) and the parent index of every cell (-1 = none)."""
    h_rows, w_cols = blocked.shape
    n = h_rows * w_cols
    inf = np.inf
    g_best = np.full(n, inf)
    closed = np.zeros(n, dtype=np.bool_)
    parent = np.full(n, -1, dtype=np.int64)
    cap = 8 * n + 16
    hf = np.empty(cap)
    hg = np.empty(cap)
    hstamp = np.empty(cap, dtype=np.int64)
    hnode = np.empty(cap, dtype=np.int64)
    size = 0
    counter = 0
    sqrt2 = math.sqrt(2.0)
    goal = goal_r * w_cols + goal_c
    start = start_r * w_cols + start_c
    if start == goal:
        return 0.0, parent

    g_best[start] = 0.0
    hf[0] = float(abs(goal_r - start_r) + abs(goal_c - start_c)) if heuristic == 0 else 0.0
    hg[0] = 0.0
    hstamp[0] = 0
    hnode[0] = start
    size = 1
    counter = 1
    while size > 0:
        # Pop the best entry; entries whose g was since improved are stale and skipped.
        cur = hnode[0]
        cur_g = hg[0]
        size -= 1
        if size > 0:
            _heap_swap(hf, hg, hstamp, hnode, 0, size)
            i = 0
            while True:
                left = 2 * i + 1
                if left >= size:
                    break
                best = left
                if left + 1 < size and _heap_less(hf, hg, hstamp, left + 1, left):
                    best = left + 1
                if _heap_less(hf, hg, hstamp, best, i):
                    _heap_swap(hf, hg, hstamp, hnode, best, i)
                    i = best
                else:
                    break
        if closed[cur] or cur_g != g_best[cur]:
            continue
        if heuristic == 1 and cur == goal:
            return cur_g, parent  # consistent heuristic: optimal when expanded
        closed[cur] = True
        r = cur // w_cols
        c = cur - r * w_cols
        for k in range(8):
            nr = r + dr[k]
            nc = c + dc[k]
            if nr < 0 or nr >= h_rows or nc < 0 or nc >= w_cols or blocked[nr, nc]:
                continue
            if dr[k] != 0 and dc[k] != 0 and blocked[nr, c] and blocked[r, nc]:
                continue  # between two wall pixels touching at their corners: through a solid wall
            nxt = nr * w_cols + nc
            new_g = cur_g + (sqrt2 if dr[k] != 0 and dc[k] != 0 else 1.0)
            if new_g >= g_best[nxt]:
                continue  # reopen (closed or open) only on a strictly lower g
            g_best[nxt] = new_g
            parent[nxt] = cur
            if heuristic == 0 and nxt == goal:
                return new_g, parent  # the original stops when the goal is generated
            closed[nxt] = False
            ar = abs(goal_r - nr)
            ac = abs(goal_c - nc)
            if heuristic == 0:
                hval = float(ar + ac)
            else:
                hval = (sqrt2 - 1.0) * min(ar, ac) + max(ar, ac)
            if size == cap:
                cap *= 2
                hf2 = np.empty(cap)
                hg2 = np.empty(cap)
                hs2 = np.empty(cap, dtype=np.int64)
                hn2 = np.empty(cap, dtype=np.int64)
                hf2[:size] = hf[:size]
                hg2[:size] = hg[:size]
                hs2[:size] = hstamp[:size]
                hn2[:size] = hnode[:size]
                hf, hg, hstamp, hnode = hf2, hg2, hs2, hn2
            hf[size] = new_g + hval
            hg[size] = new_g
            hstamp[size] = counter
            hnode[size] = nxt
            counter += 1
            i = size
            size += 1
            while i > 0:
                up = (i - 1) // 2
                if _heap_less(hf, hg, hstamp, i, up):
                    _heap_swap(hf, hg, hstamp, hnode, i, up)
                    i = up
                else:
                    break
    return inf, parent


def _search(env: Environment, heuristic: int) -> tuple[float, np.ndarray]:
    blocked = np.ascontiguousarray(env.pixels != 0)
    (sr, sc), (gr, gc) = env.astar_start_px, env.astar_goal_px
    g_cells, parent = _astar_kernel(blocked, sr, sc, gr, gc, heuristic, _NEIGHBOUR_DR, _NEIGHBOUR_DC)
    if not math.isfinite(g_cells):
        raise ValueError(
            f"{env.name or '<environment>'}: goal unreachable: no 8-connected free path (no diagonal-wall "
            f"crossing) from A* cell "
            f"{list(env.astar_start_px)} to {list(env.astar_goal_px)}"
        )
    return g_cells, parent


def astar_original_m(env: Environment) -> float:
    """The original C++ A* length L* in metres (Manhattan heuristic, stop when the goal is generated)."""
    return _search(env, HEURISTIC_MANHATTAN)[0] * env.resolution_m


def astar_m(env: Environment) -> float:
    """The true 8-connected shortest path length in metres between the same cells."""
    return _search(env, HEURISTIC_OCTILE)[0] * env.resolution_m


def astar_lengths(env: Environment) -> dict[str, float]:
    """Both A* lengths in metres: `astar_m` (true shortest) and `astar_original_m` (the paper's L*)."""
    return {"astar_m": astar_m(env), "astar_original_m": astar_original_m(env)}


def astar_path_px(env: Environment, *, original: bool = True) -> np.ndarray:
    """The cells of the found path, start to goal, int64 [K, 2] (row, column); for drawing."""
    _, parent = _search(env, HEURISTIC_MANHATTAN if original else HEURISTIC_OCTILE)
    width = env.shape[1]
    start = env.astar_start_px[0] * width + env.astar_start_px[1]
    node = env.astar_goal_px[0] * width + env.astar_goal_px[1]
    cells = [node]
    while node != start:
        node = int(parent[node])
        cells.append(node)
    flat = np.array(cells[::-1], dtype=np.int64)
    return np.stack([flat // width, flat % width], axis=1)
