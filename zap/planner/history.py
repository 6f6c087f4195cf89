"""The history log H of Algorithm 1: the whole search tree, as events.

Every node, every proposal (with scores and rationales), every verdict (with
its blockers), every skip, dead end and backjump is recorded, in order, so a
person can replay why the planner chose what it chose. ``search_log.json`` is
this log.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any


@dataclass
class HistoryLog:
    events: list[dict[str, Any]] = field(default_factory=list)
    nodes: int = 0

    def record(self, event: str, **fields: Any) -> None:
        self.events.append({"i": len(self.events), "event": event, **fields})

    def new_node(self, parent: int | None, placed: frozenset[str], sequence: tuple[str, ...],
                 base: str) -> int:
        node = self.nodes
        self.nodes += 1
        self.record("node", node=node, parent=parent, base=base, depth=len(sequence),
                    placed=sorted(placed), sequence=list(sequence))
        return node

    def count(self, event: str) -> int:
        return sum(1 for e in self.events if e["event"] == event)

    def to_json(self) -> dict[str, Any]:
        return {"nodes": self.nodes, "events": self.events}
