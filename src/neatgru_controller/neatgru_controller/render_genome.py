"""Draw a genome as a layered network diagram (PNG). matplotlib is imported only when drawing.

Layers: sensors on the left, outputs on the right, every other node at its longest feed-forward distance
from the sensors (links that close a cycle are drawn as arcs). GRU nodes are orange squares, neurons
circles; link colour is the weight sign, width its magnitude; disabled genes are dotted grey.
"""

from __future__ import annotations

from pathlib import Path

from neatgru_controller.genome import Genome, NodeKind

BEARING_INPUT_NAMES = ["bias", "range", "right", "left"] + [f"prox{i}" for i in range(12)]
NO_BEARING_INPUT_NAMES = ["bias", "range"]
OUTPUT_NAMES = ["left wheel", "right wheel"]  # outputs in node order (facts §3)
NODE_STYLE = {  # face colour, marker
    NodeKind.BIAS: ("#9e9e9e", "o"),
    NodeKind.INPUT: ("#8fd18f", "o"),
    NodeKind.OUTPUT: ("#7fa7e0", "o"),
    NodeKind.HIDDEN: ("#ffffff", "o"),
    NodeKind.GRU: ("#f5a142", "s"),
}


def back_edges(genome: Genome) -> set[tuple[int, int]]:
    """Links (in, out) that close a cycle, found by a depth-first search from the sensors in node order."""
    successors: dict[int, list[int]] = {n.id: [] for n in genome.nodes}
    for c in genome.connections:
        if c.enabled:
            successors[c.in_id].append(c.out_id)
    colour: dict[int, int] = {}  # 1 = on the stack, 2 = finished
    back: set[tuple[int, int]] = set()
    sensors = genome.input_ids
    roots = sensors + [n.id for n in genome.nodes if n.id not in sensors]
    for root in roots:
        if root in colour:
            continue
        stack = [(root, iter(successors[root]))]
        colour[root] = 1
        while stack:
            node, children = stack[-1]
            child = next(children, None)
            if child is None:
                colour[node] = 2
                stack.pop()
            elif colour.get(child) == 1:
                back.add((node, child))
            elif child not in colour:
                colour[child] = 1
                stack.append((child, iter(successors[child])))
    return back


def layers(genome: Genome) -> dict[int, int]:
    """Layer index per node id: sensors 0, outputs last, hidden nodes by longest feed-forward path."""
    back = back_edges(genome)
    links = [(c.in_id, c.out_id) for c in genome.connections if c.enabled]
    forward = [link for link in links if link not in back]
    depth = {n.id: 0 for n in genome.nodes}
    for _ in range(len(genome.nodes)):  # Bellman-Ford style relaxation on the acyclic part
        changed = False
        for a, b in forward:
            if depth[b] < depth[a] + 1:
                depth[b] = depth[a] + 1
                changed = True
        if not changed:
            break
    outputs = set(genome.output_ids)
    hidden_depth = [depth[n.id] for n in genome.nodes if n.id not in outputs and not n.is_sensor]
    last = max(hidden_depth, default=0) + 1
    for n in genome.nodes:
        if n.is_sensor:
            depth[n.id] = 0
        elif n.id in outputs:
            depth[n.id] = last
        else:
            depth[n.id] = max(depth[n.id], 1)
    return depth


def input_names(genome: Genome) -> dict[int, str]:
    """Label "<id> <input name>" per sensor node id; empty unless the genome has 16 or 2 inputs."""
    ids = genome.input_ids
    names = BEARING_INPUT_NAMES if len(ids) == 16 else NO_BEARING_INPUT_NAMES if len(ids) == 2 else []
    return {node_id: f"{node_id} {name}" for node_id, name in zip(ids, names, strict=False)}


def render_genome(
    genome: Genome, out_path: str | Path, *, title: str = "", show_disabled: bool = True
) -> None:
    """Draw `genome` as a layered diagram into the PNG `out_path` (see the module docstring)."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    from matplotlib.lines import Line2D
    from matplotlib.patches import FancyArrowPatch

    layer = layers(genome)
    columns: dict[int, list[int]] = {}
    for n in genome.nodes:
        columns.setdefault(layer[n.id], []).append(n.id)
    tallest = max(len(ids) for ids in columns.values())
    pos: dict[int, tuple[float, float]] = {}
    for col, ids in columns.items():
        # Sparse columns are spread out (up to 3 rows apart) so that links do not run on top of each other.
        gap = min(3.0, (tallest - 1) / (len(ids) - 1)) if len(ids) > 1 else 0.0
        for row, node_id in enumerate(ids):
            stagger = 0.25 * (col % 2) if len(ids) < tallest else 0.0
            pos[node_id] = (float(col), gap * ((len(ids) - 1) / 2 - row) + stagger)
    n_cols = max(columns) + 1
    fig, ax = plt.subplots(figsize=(1.2 * n_cols + 4, 0.5 * tallest + 2))
    back = back_edges(genome)
    max_w = max((abs(c.weight) for c in genome.connections), default=1.0) or 1.0
    kinds = {n.id: n.kind for n in genome.nodes}
    for c in genome.connections:
        if not c.enabled and not show_disabled:
            continue
        start, end = pos[c.in_id], pos[c.out_id]
        into_gru = kinds[c.out_id] is NodeKind.GRU  # weights into GRUs are unused: draw them thin, neutral
        if not c.enabled:
            colour, width, style = "#bbbbbb", 0.6, ":"
        elif into_gru:
            colour, width, style = "#f5a142", 1.0, "-"
        else:
            colour = "#c0392b" if c.weight > 0 else "#2e6fc0" if c.weight < 0 else "#888888"
            width, style = 0.4 + 2.6 * abs(c.weight) / max_w, "-"
        if c.in_id == c.out_id:
            rad, start, end = 0.0, (start[0] - 0.12, start[1] + 0.1), (start[0] + 0.12, start[1] + 0.1)
            arrow = FancyArrowPatch(
                start,
                end,
                connectionstyle="arc3,rad=-2.5",
                arrowstyle="-|>",
                mutation_scale=8,
                color=colour,
                lw=width,
                linestyle=style,
            )
        else:
            rad = 0.35 if (c.in_id, c.out_id) in back or start[0] >= end[0] else 0.0
            if rad == 0.0 and end[0] - start[0] > 1 and abs(end[1] - start[1]) < 0.5:
                rad = 0.12  # a long level link would run through the nodes between its ends
            arrow = FancyArrowPatch(
                start,
                end,
                connectionstyle=f"arc3,rad={rad}",
                arrowstyle="-|>",
                mutation_scale=8,
                color=colour,
                lw=width,
                linestyle=style,
                shrinkA=9,
                shrinkB=9,
                alpha=0.8,
            )
        ax.add_patch(arrow)
    labels = input_names(genome)
    outputs = dict(zip(genome.output_ids, OUTPUT_NAMES, strict=False))
    for n in genome.nodes:
        face, marker = NODE_STYLE[n.kind]
        x, y = pos[n.id]
        ax.scatter(
            [x],
            [y],
            s=420 if n.kind is NodeKind.GRU else 300,
            c=face,
            marker=marker,
            edgecolors="black",
            linewidths=1.5 if n.kind is NodeKind.GRU else 0.8,
            zorder=3,
        )
        text = labels.get(n.id, str(n.id))
        if n.is_sensor:
            ax.text(x - 0.15, y, text, ha="right", va="center", fontsize=7)
        else:
            ax.text(x, y, str(n.id), ha="center", va="center", fontsize=6, zorder=4)
        if n.id in outputs:
            ax.text(x + 0.15, y, outputs[n.id], ha="left", va="center", fontsize=7)
    legend = [
        Line2D(
            [],
            [],
            marker=NODE_STYLE[k][1],
            ls="",
            markerfacecolor=NODE_STYLE[k][0],
            markeredgecolor="black",
            markersize=9,
            label=k.value,
        )
        for k in NodeKind
    ] + [
        Line2D([], [], color="#c0392b", label="weight > 0"),
        Line2D([], [], color="#2e6fc0", label="weight < 0"),
        Line2D([], [], color="#f5a142", label="into GRU (U slots)"),
        Line2D([], [], color="#bbbbbb", ls=":", label="disabled"),
    ]
    ax.legend(handles=legend, loc="upper left", bbox_to_anchor=(1.0, 1.0), fontsize=7, frameon=False)
    n_gru = len(genome.gru_nodes)
    n_enabled = sum(c.enabled for c in genome.connections)
    ax.set_title(
        title
        or f"genome {genome.id}: {len(genome.nodes)} nodes ({n_gru} GRU), "
        f"{n_enabled}/{len(genome.connections)} genes enabled",
        fontsize=10,
    )
    ax.set_xlim(-1.2, n_cols + 0.1)  # room for the wheel labels right of the outputs
    ax.set_ylim(-tallest / 2 - 0.5, tallest / 2 + 0.5)
    ax.axis("off")
    fig.tight_layout()
    fig.savefig(out_path, dpi=110)
    plt.close(fig)
