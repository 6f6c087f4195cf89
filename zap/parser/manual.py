"""The implicit manual: likely mates, duplicate groups, candidate base, and a summary in words.

Relations are deterministic and read only the dossiers. A plug (peg, stud, an
external thread) and a receiver (hole, blind hole, socket, slot, an internal
thread) are a likely mate when their measured sizes agree within
``max(SIZE_REL * size, SIZE_ABS)``; the score falls linearly to 0 at that
limit. Broad flat faces of equal footprint are ``face-face`` candidates. Each
plug keeps its ``TOP_K`` best receivers so the list stays readable for a planner.
"""

from __future__ import annotations

from collections import Counter

from zap.parser.foundation import base_ranks
from zap.parser.schema import Dossier, Interface, LikelyMate, Relations

SIZE_REL = 0.2
SIZE_ABS = 0.0015
TOP_K = 3
PLUGS = ("peg", "stud")
RECEIVERS = ("hole", "blind_hole", "socket", "slot")
#: Roles whose threads are external (a plug); anywhere else a thread is a tapped bore.
EXTERNAL_THREAD_ROLES = ("fastener", "shaft", "pin")


def _is_plug(d: Dossier, face: Interface) -> bool:
    if face.feature == "thread":
        return d.sem_sum.role in EXTERNAL_THREAD_ROLES
    return face.feature in PLUGS


def _is_receiver(d: Dossier, face: Interface) -> bool:
    if face.feature == "thread":
        return d.sem_sum.role not in EXTERNAL_THREAD_ROLES
    return face.feature in RECEIVERS


def _fit(plug: float, receiver: float) -> float:
    limit = max(SIZE_REL * max(plug, receiver), SIZE_ABS)
    return max(0.0, 1.0 - abs(plug - receiver) / limit)


def likely_mates(dossiers: list[Dossier]) -> list[LikelyMate]:
    """Plug/receiver pairs by size, best first (see the module docstring)."""
    mates: list[LikelyMate] = []
    for a in dossiers:
        for fa in a.interfaces:
            if not _is_plug(a, fa) or fa.size <= 0:
                continue
            found = []
            for b in dossiers:
                if b.part_id == a.part_id:
                    continue
                for fb in b.interfaces:
                    if not _is_receiver(b, fb) or fb.size <= 0:
                        continue
                    score = _fit(fa.size, fb.size) * min(fa.confidence, fb.confidence) ** 0.5
                    if score > 0.05:
                        kind = f"{'thread' if fa.feature == 'thread' else fa.feature}-" \
                               f"{'hole' if fb.feature == 'thread' else fb.feature}"
                        found.append(LikelyMate(a=a.part_id, a_direction=fa.direction,
                                                b=b.part_id, b_direction=fb.direction,
                                                kind=kind, score=round(score, 3)))
            found.sort(key=lambda m: -m.score)
            mates.extend(found[:TOP_K])
    mates.extend(_face_pairs(dossiers))
    mates.sort(key=lambda m: (-m.score, m.a, m.b))
    return mates


def _face_pairs(dossiers: list[Dossier]) -> list[LikelyMate]:
    """Broad flat faces (+-z of plates and blocks) whose footprints agree within 10 %."""
    out = []
    for i, a in enumerate(dossiers):
        for b in dossiers[i + 1:]:
            da, db = a.phys_prop.obb_dims, b.phys_prop.obb_dims
            if min(da[1], db[1]) <= 0:
                continue
            if abs(da[0] - db[0]) > 0.1 * max(da[0], db[0]) or \
               abs(da[1] - db[1]) > 0.1 * max(da[1], db[1]):
                continue
            fa = next((f for f in a.interfaces if f.direction in ("+z", "-z")
                       and f.feature == "flat"), None)
            fb = next((f for f in b.interfaces if f.direction in ("+z", "-z")
                       and f.feature == "flat"), None)
            if fa and fb:
                out.append(LikelyMate(a=a.part_id, a_direction=fa.direction, b=b.part_id,
                                      b_direction=fb.direction, kind="face-face",
                                      score=round(0.5 * min(fa.confidence, fb.confidence), 3)))
    return out


def candidate_base(dossiers: list[Dossier]) -> str | None:
    """The part the semantic stream named base, else the best by base score.

    Among several named bases (a VLM may name more than one) the base score decides,
    see :mod:`zap.parser.foundation`.
    """
    if not dossiers:
        return None
    ranks = base_ranks({d.part_id: (d.phys_prop, d.interfaces) for d in dossiers})
    named = [d.part_id for d in dossiers if d.sem_sum.role == "base"]
    return min(named or ranks, key=lambda pid: ranks[pid])


def relations(dossiers: list[Dossier]) -> Relations:
    groups: dict[int, list[str]] = {}
    for d in dossiers:
        if d.phys_prop.duplicate_group is not None:
            groups.setdefault(d.phys_prop.duplicate_group, []).append(d.part_id)
    return Relations(likely_mates=likely_mates(dossiers),
                     duplicate_groups=[groups[k] for k in sorted(groups)],
                     candidate_base=candidate_base(dossiers))


def summary(goal: str | None, dossiers: list[Dossier], rel: Relations) -> str:
    """A few sentences a planner (or a person) reads before proposing a first step."""
    if not dossiers:
        return "No parts were observed."
    roles = Counter(d.sem_sum.role for d in dossiers)
    listing = ", ".join(f"{n} {role}{'s' if n > 1 else ''}" for role, n in sorted(
        roles.items(), key=lambda kv: (-kv[1], kv[0])))
    lines = [f"Goal: {goal or 'not given'}.", f"The kit has {len(dossiers)} parts: {listing}."]
    by_id = {d.part_id: d for d in dossiers}
    if rel.candidate_base is not None:
        b = by_id[rel.candidate_base]
        dims = " x ".join(f"{v * 1000:.0f}" for v in b.phys_prop.obb_dims)
        lines.append(f"Start from part {b.part_id} ({b.sem_sum.name}, {dims} mm), the likely base.")
    for group in rel.duplicate_groups:
        lines.append(f"Parts {', '.join(group)} are identical "
                     f"({by_id[group[0]].sem_sum.name}).")
    shown = [m for m in rel.likely_mates if m.kind != "face-face"][:8]
    for m in shown:
        fa = by_id[m.a].interface(m.a_direction)
        size = f" ({fa.size * 1000:.1f} mm)" if fa is not None else ""
        lines.append(f"Part {m.a} {m.a_direction}{size} likely fits part {m.b} {m.b_direction} "
                     f"({m.kind}, score {m.score:.2f}).")
    return " ".join(lines)
