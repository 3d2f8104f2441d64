"""Historical markings: the node-id and innovation counters and the list of this generation's innovations.

Within one generation, the same structural change in two genomes gets the same numbers (facts §8): a split
of the same gene between the same nodes reuses the new node id and both innovations (neuron and GRU
splits share the list), and the same new link (in, out, recurrent flag) reuses its innovation and weight.
The list is cleared at the end of every generation, as in NEAT 1.2.1.
"""

from __future__ import annotations

from dataclasses import asdict, dataclass, field
from typing import Any


@dataclass(frozen=True)
class NodeSplit:
    """A gene split by a new node this generation."""

    in_id: int
    out_id: int
    old_innovation: int
    node_id: int
    innovation_in: int  # in -> new
    innovation_out: int  # new -> out


@dataclass(frozen=True)
class NewLink:
    """A link added this generation."""

    in_id: int
    out_id: int
    recurrent: bool
    innovation: int
    weight: float
    trait_index: int  # index into the genome's trait list


@dataclass
class InnovationTracker:
    """The counters (`next_*` = the next number to hand out: NEAT's cur_node_id / cur_innov_num)."""

    next_node_id: int
    next_innovation: int
    splits: dict[tuple[int, int, int], NodeSplit] = field(default_factory=dict)
    links: dict[tuple[int, int, bool], NewLink] = field(default_factory=dict)

    def split(self, in_id: int, out_id: int, old_innovation: int) -> NodeSplit:
        """The numbers for splitting gene `old_innovation` (in -> out): reused or freshly allocated."""
        key = (in_id, out_id, old_innovation)
        found = self.splits.get(key)
        if found is None:
            found = NodeSplit(
                in_id,
                out_id,
                old_innovation,
                self.next_node_id,
                self.next_innovation,
                self.next_innovation + 1,
            )
            self.next_node_id += 1
            self.next_innovation += 2
            self.splits[key] = found
        return found

    def find_link(self, in_id: int, out_id: int, recurrent: bool) -> NewLink | None:
        """The link (in, out, recurrent) already added this generation, or None."""
        return self.links.get((in_id, out_id, recurrent))

    def new_link(self, in_id: int, out_id: int, recurrent: bool, weight: float, trait_index: int) -> NewLink:
        """Record a new link this generation with the next innovation number and return it."""
        link = NewLink(in_id, out_id, recurrent, self.next_innovation, weight, trait_index)
        self.next_innovation += 1
        self.links[(in_id, out_id, recurrent)] = link
        return link

    def end_generation(self) -> None:
        """Forget this generation's innovations (the counters keep counting)."""
        self.splits.clear()
        self.links.clear()

    def state_dict(self) -> dict[str, Any]:
        """The counters and this generation's innovations as a JSON-ready dict (for checkpoints)."""
        return {
            "next_node_id": self.next_node_id,
            "next_innovation": self.next_innovation,
            "splits": [asdict(s) for s in self.splits.values()],
            "links": [asdict(link) for link in self.links.values()],
        }

    @classmethod
    def from_state(cls, state: dict[str, Any]) -> InnovationTracker:
        """A tracker restored from what `state_dict` returned."""
        tracker = cls(int(state["next_node_id"]), int(state["next_innovation"]))
        for entry in state.get("splits", []):
            s = NodeSplit(**entry)
            tracker.splits[(s.in_id, s.out_id, s.old_innovation)] = s
        for entry in state.get("links", []):
            link = NewLink(**entry)
            tracker.links[(link.in_id, link.out_id, link.recurrent)] = link
        return tracker
