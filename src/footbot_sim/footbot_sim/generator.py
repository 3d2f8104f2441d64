"""Procedural indoor environments: the original training-set generator, step by step (facts §5).

`environment_generator.cpp` (a port of Kim's generator), re-implemented in numpy:

1. two walkers on a torus of 2 m cells, at S = (0, 0) and G = (n-2, n-2), each with a uniform heading;
2. random walk (<= 100 iterations, cells scanned row-major): keep the heading with p 0.7, turn left with
   0.15, right with 0.15; mark the cell as corridor and step with wrap-around; walkers that land on the
   same cell merge; stop once more than 40 % of the cells are corridor;
3. restart (RNG stream continuing) unless S and G are 4-connected through corridor cells (no wrap);
4. mask: corridor upscaled x20, dilated by a 3x3 kernel 4 times (+4 px per side), filled squares over
   pixels [20k-10, 20k+30] around the S and G cells;
5. contour walls: OpenCV `findContours` border points of the mask (mask pixels with a 4-neighbour outside
   the mask; OpenCV >= 3.2 pads the image with background, so edge pixels count), joined by `drawContours`
   with 4-connected lines,
   which adds one pixel at each diagonal step: the pixel in the row of the left point, column of the
   right one (OpenCV's left-to-right LINE_4 iterator moves in x first). This copy is W0;
6. rooms: for every contour of the inverted mask (outer borders of obstacle components, 8-connected, and
   hole borders around enclosed corridor components, 4-connected) take the bounding box (x, y, w, h);
   obstacle pixels in it become walls on columns x + k*floor(w/2) if w >= 0.4*size_px and on rows
   y + k*floor(h/2) if h >= 0.4*size_px;
7. doors: scan W0 column-major; at each pixel draw n uniform in 1..999 and clear the 27x27 square centred
   there when n < 11;
8. the 3 px border.

Deviation: the original seeded OpenCV's RNG from a time-seeded C `rand()`; here one numpy
`default_rng(seed)` stream drives everything, so a seed reproduces an environment exactly.
Pure numpy + a small run-length union-find for the contour bounding boxes (no OpenCV dependency).
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import asdict, dataclass

import numpy as np

from footbot_sim.environment_model import Environment, dilate_3x3, validate_environment

_HEADINGS = ((0, 1), (1, 0), (0, -1), (-1, 0))  # (row, col) steps, the original's list order

# Largest side accepted. The walk attempts grow exponentially with the size (a few at 14 m, ~50 at 60 m,
# thousands at 100 m: the two 100-step walkers rarely meet across a large grid), so 60 m is the bound
# that still finishes in well under a second.
MAX_SIZE_M = 60.0
PROGRESS_EVERY_ATTEMPTS = 100  # `progress` is called after this many failed walk attempts

Progress = Callable[[int], None]  # called with the number of walk attempts so far


@dataclass(frozen=True)
class GeneratorParams:
    """The original constants (facts §5); `size_m` scales the grid of `cell_m` cells."""

    size_m: float = 14.0
    cell_m: float = 2.0
    resolution_m: float = 0.1
    keep_heading_p: float = 0.7
    turn_left_p: float = 0.15  # u <= keep + left turns left, otherwise right
    corridor_fraction: float = 0.4
    max_walk_iterations: int = 100
    dilate_px: int = 4  # 3x3 kernel, 2 iterations, twice
    room_fraction: float = 0.4  # room threshold = 0.4 * image size (56 px for 140)
    door_numerator: int = 10  # door when n in 1..999 is < 11, i.e. p = 10/999
    door_half_px: int = 13
    border_px: int = 3

    @property
    def cells(self) -> int:
        """Walk-grid side in cells (7 for the original 14 m / 2 m)."""
        return int(round(self.size_m / self.cell_m))

    @property
    def cell_px(self) -> int:
        """Side of one walk cell in pixels (20 for 2 m at 0.1 m)."""
        return int(round(self.cell_m / self.resolution_m))

    @property
    def size_px(self) -> int:
        """Side of the image in pixels (140 for the original)."""
        return self.cells * self.cell_px


def _check_params(params: GeneratorParams) -> None:
    if not 0 < params.size_m <= MAX_SIZE_M:
        raise ValueError(f"generator: size_m must lie in (0, {MAX_SIZE_M:g}] m, got {params.size_m!r}")
    cells = params.cells
    if cells < 3 or abs(cells * params.cell_m - params.size_m) > 1e-9:
        raise ValueError(
            f"generator: size_m must be a multiple of {params.cell_m:g} m and at least "
            f"{3 * params.cell_m:g} m, got {params.size_m!r}"
        )


# ----------------------------------------------------------------------------------------------------
# steps 1-3: the corridor cells


def _random_walk(rng: np.random.Generator, params: GeneratorParams) -> np.ndarray:
    """One random-walk attempt: bool [n, n] corridor cells."""
    n = params.cells
    goal_cell = n - 2
    # walker heading index per cell, -1 = no walker
    walkers = np.full((n, n), -1, dtype=np.int64)
    walkers[0, 0] = rng.integers(0, 4)
    walkers[goal_cell, goal_cell] = rng.integers(0, 4)
    corridor = np.zeros((n, n), dtype=bool)
    turn_bound = params.keep_heading_p + params.turn_left_p
    for _ in range(params.max_walk_iterations):
        moved = np.full((n, n), -1, dtype=np.int64)
        for r, c in zip(*np.nonzero(walkers >= 0), strict=True):  # row-major scan
            heading = int(walkers[r, c])
            u = rng.random()
            if u > params.keep_heading_p:
                # Rotating the heading list left by one takes the next entry; right, the previous.
                heading = (heading + 1) % 4 if u <= turn_bound else (heading - 1) % 4
            corridor[r, c] = True
            dr, dc = _HEADINGS[heading]
            moved[(r + dr) % n, (c + dc) % n] = heading  # walkers meeting on a cell merge
        walkers = moved
        if corridor.sum() / (n * n) > params.corridor_fraction:
            break
    return corridor


def _cells_connected(corridor: np.ndarray, a: tuple[int, int], b: tuple[int, int]) -> bool:
    """4-connectivity of two corridor cells, no wrap-around."""
    if not (corridor[a] and corridor[b]):
        return False
    seen = {a}
    stack = [a]
    n_r, n_c = corridor.shape
    while stack:
        r, c = stack.pop()
        if (r, c) == b:
            return True
        for nr, nc in ((r - 1, c), (r + 1, c), (r, c - 1), (r, c + 1)):
            if 0 <= nr < n_r and 0 <= nc < n_c and corridor[nr, nc] and (nr, nc) not in seen:
                seen.add((nr, nc))
                stack.append((nr, nc))
    return False


def corridor_cells(
    rng: np.random.Generator, params: GeneratorParams, progress: Progress | None = None
) -> tuple[np.ndarray, int]:
    """Random walks until S and G connect; returns the cells and the number of attempts.

    `progress(attempts)` is called every `PROGRESS_EVERY_ATTEMPTS` failed attempts.
    """
    goal_cell = params.cells - 2
    attempts = 0
    while True:
        attempts += 1
        corridor = _random_walk(rng, params)
        if _cells_connected(corridor, (0, 0), (goal_cell, goal_cell)):
            return corridor, attempts
        if progress is not None and attempts % PROGRESS_EVERY_ATTEMPTS == 0:
            progress(attempts)


# ----------------------------------------------------------------------------------------------------
# step 4: the mask


def corridor_mask(corridor: np.ndarray, params: GeneratorParams) -> np.ndarray:
    """Step 4: bool [size_px, size_px] corridor mask: cells upscaled, dilated, S and G squares filled."""
    px = params.cell_px
    mask = np.kron(corridor, np.ones((px, px), dtype=bool)).astype(bool)
    mask = dilate_3x3(mask, params.dilate_px)  # same as a replicated border: edges add nothing
    size = params.size_px
    for k in (0, params.cells - 2):
        lo, hi = max(px * k - px // 2, 0), min(px * k + px + px // 2, size - 1)  # [20k-10, 20k+30]
        mask[lo : hi + 1, lo : hi + 1] = True
    return mask


# ----------------------------------------------------------------------------------------------------
# step 5: contour walls


def contour_walls(mask: np.ndarray) -> np.ndarray:
    """The pixels drawContours(all contours, thickness 1, LINE_4) paints for `mask`."""
    # OpenCV >= 3.2 pads the image with one background pixel, so mask pixels on the image edge are
    # border points too (the statistics of the training set confirm this: see the module docstring).
    inner = mask
    padded = np.pad(inner, 1)
    all_4_in = padded[:-2, 1:-1] & padded[2:, 1:-1] & padded[1:-1, :-2] & padded[1:-1, 2:]
    border = inner & ~all_4_in
    walls = border.copy()
    # Diagonal steps of the 8-connected border chains (no 4-connected border pixel between them).
    a, b = border[:-1, :-1], border[1:, 1:]  # (r, c) -> (r+1, c+1)
    gap = a & b & ~border[:-1, 1:] & ~border[1:, :-1]
    walls[:-1, 1:] |= gap  # LINE_4 from the left point (r, c): first x -> (r, c+1)
    a2, b2 = border[:-1, 1:], border[1:, :-1]  # (r, c+1) -> (r+1, c)
    gap2 = a2 & b2 & ~border[:-1, :-1] & ~border[1:, 1:]
    walls[1:, 1:] |= gap2  # from the left point (r+1, c): first x -> (r+1, c+1)
    return walls


# ----------------------------------------------------------------------------------------------------
# step 6: rooms


def _row_runs(fg: np.ndarray) -> list[list[tuple[int, int]]]:
    runs: list[list[tuple[int, int]]] = []
    for row in fg:
        edges = np.flatnonzero(np.diff(np.concatenate(([0], row.astype(np.int8), [0]))))
        runs.append([(int(s), int(e) - 1) for s, e in zip(edges[::2], edges[1::2], strict=True)])
    return runs


def component_boxes(fg: np.ndarray, *, eight: bool) -> list[tuple[int, int, int, int, bool]]:
    """Connected components of `fg` as (row_min, row_max, col_min, col_max, touches_image_edge).

    Union-find over row runs: a few hundred runs per image, so plain Python is fast enough.
    """
    runs = _row_runs(fg)
    parent: list[int] = []
    boxes: list[list[int]] = []
    ids: list[list[int]] = []
    slack = 1 if eight else 0

    def find(i: int) -> int:
        while parent[i] != i:
            parent[i] = parent[parent[i]]
            i = parent[i]
        return i

    for r, row_runs in enumerate(runs):
        row_ids = []
        for s, e in row_runs:
            parent.append(len(parent))
            boxes.append([r, r, s, e])
            row_ids.append(len(parent) - 1)
        ids.append(row_ids)
        if r == 0:
            continue
        above, above_ids = runs[r - 1], ids[r - 1]
        j = 0
        for (s, e), run_id in zip(row_runs, row_ids, strict=True):
            # Advance past runs above that end too far left to touch this one.
            while j < len(above) and above[j][1] < s - slack:
                j += 1
            k = j
            while k < len(above) and above[k][0] <= e + slack:
                ra, rb = find(above_ids[k]), find(run_id)
                if ra != rb:
                    parent[rb] = ra
                k += 1
    merged: dict[int, list[int]] = {}
    for i, (r0, r1, c0, c1) in enumerate(boxes):
        root = find(i)
        box = merged.setdefault(root, [r0, r1, c0, c1])
        box[0], box[1] = min(box[0], r0), max(box[1], r1)
        box[2], box[3] = min(box[2], c0), max(box[3], c1)
    h, w = fg.shape
    return [
        (b[0], b[1], b[2], b[3], b[0] == 0 or b[2] == 0 or b[1] == h - 1 or b[3] == w - 1)
        for b in merged.values()
    ]


def contour_boxes(binary: np.ndarray) -> list[tuple[int, int, int, int]]:
    """boundingRect (x, y, w, h) of every contour findContours (all levels) returns for `binary`."""
    inner = binary  # padded with background, as OpenCV >= 3.2 does: no frame is zeroed
    boxes = []
    for r0, r1, c0, c1, _ in component_boxes(inner, eight=True):  # outer borders
        boxes.append((c0, r0, c1 - c0 + 1, r1 - r0 + 1))
    for r0, r1, c0, c1, at_edge in component_boxes(~inner, eight=False):
        if not at_edge:  # a hole: its border is the ring of 1-pixels around it
            boxes.append((c0 - 1, r0 - 1, c1 - c0 + 3, r1 - r0 + 3))
    return boxes


def room_walls(mask: np.ndarray, params: GeneratorParams) -> np.ndarray:
    """Step 6: bool [size_px, size_px] room walls.

    In the box of every contour of the obstacle (~mask), the obstacle pixels on columns x + k·⌊w/2⌋
    when w >= room_fraction · size_px and on rows y + k·⌊h/2⌋ when h >= room_fraction · size_px.
    """
    obstacle = ~mask
    threshold = int(params.room_fraction * params.size_px)
    walls = np.zeros_like(mask)
    for x, y, w, h in contour_boxes(obstacle):
        line = np.zeros((h, w), dtype=bool)
        if w >= threshold:
            line[:, :: w // 2] = True  # columns x, x + w//2 (and x + 2*(w//2) when w is odd)
        if h >= threshold:
            line[:: h // 2, :] = True
        walls[y : y + h, x : x + w] |= line & obstacle[y : y + h, x : x + w]
    return walls


# ----------------------------------------------------------------------------------------------------
# steps 7-8 and the whole


def add_doors(walls: np.ndarray, w0: np.ndarray, rng: np.random.Generator, params: GeneratorParams) -> int:
    """Clears door squares in place; returns the number of doors."""
    cols, rows = np.nonzero(w0.T)  # column-major scan order
    keep = cols != 0
    rows, cols = rows[keep], cols[keep]
    draws = rng.integers(1, 1000, size=rows.size)  # one draw per W0 pixel, in scan order
    half = params.door_half_px
    h, w = walls.shape
    doors = np.flatnonzero(draws < params.door_numerator + 1)
    for i in doors:
        r, c = int(rows[i]), int(cols[i])
        r0, r1, c0, c1 = max(r - half, 0), min(r + half, h - 1), max(c - half, 0), min(c + half, w - 1)
        walls[r0 : r1 + 1, c0 : c1 + 1] = False
    return int(doors.size)


def generate_pixels(
    seed: int, params: GeneratorParams, progress: Progress | None = None
) -> tuple[np.ndarray, dict[str, int]]:
    """The wall grid (uint8, 1 = wall) and counters (walk attempts, doors)."""
    _check_params(params)
    rng = np.random.default_rng(seed)
    corridor, attempts = corridor_cells(rng, params, progress)
    mask = corridor_mask(corridor, params)
    w0 = contour_walls(mask)
    walls = w0 | room_walls(mask, params)
    doors = add_doors(walls, w0, rng, params)
    b = params.border_px
    walls[:b, :] = walls[-b:, :] = walls[:, :b] = walls[:, -b:] = True
    return walls.astype(np.uint8), {"walk_attempts": attempts, "doors": doors}


def generate_environment(
    seed: int,
    size_m: float = 14.0,
    params: GeneratorParams | None = None,
    progress: Progress | None = None,
) -> Environment:
    """A generated environment with the original poses: robot at cell S, target at the centre of G.

    `size_m` is at most `MAX_SIZE_M`; `progress(attempts)` reports long searches for connected walks.
    """
    if isinstance(seed, bool) or not isinstance(seed, int | np.integer) or seed < 0:
        raise ValueError(f"generator: seed must be a non-negative integer, got {seed!r}")
    params = params or GeneratorParams(size_m=float(size_m))
    pixels, counters = generate_pixels(int(seed), params, progress)
    res = params.resolution_m
    origin = -params.size_m / 2.0
    goal_px = params.cell_px * (params.cells - 2) + params.cell_px // 2  # 110 for 14 m
    start_px = 15  # the original robot pixel (-5.5 m for 14 m)
    astar_start = params.cell_px  # the original A* start pixel (20, 20)
    env = Environment(
        pixels=pixels,
        resolution_m=res,
        origin_m=(origin, origin),
        wall_box_px=2,
        start=(origin + start_px * res, origin + start_px * res, 0.0),
        goal=(origin + goal_px * res, origin + goal_px * res),
        name=f"gen_{params.size_m:g}m_s{int(seed)}",
        meta={"generator": {"seed": int(seed), **asdict(params), **counters}},
        astar_start_px=(astar_start, astar_start),
        astar_goal_px=(goal_px, goal_px),
    )
    return validate_environment(env, env.name)
