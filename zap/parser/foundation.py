"""Which part is the foundation: a base score from the measured geometry and features alone.

"The largest part" picks the wrong base where carving overstates a hollow part
(a lamp hood resting on its rim reads solid, since no camera sees inside it) or
where a big flat member (a backrest) is bolted onto a smaller hub. The score
adds explainable terms, each a ratio so scale does not matter:

* ``size``: carved volume / the kit's largest, and footprint (d0 * d1) / the largest;
* ``container``: a wide *floored* recess (socket) that other parts go into:
  housings, trays, boxes, seats and table tops; weighted by the footprint share, since
  a container much smaller than the kit's largest part (a drawer beside its chest's
  carcass, a cup on a tray) goes into something rather than carrying it;
* ``receives``: how many other parts (a group of identical ones counts once) have a
  plug whose size fits one of its receivers (plug, receiver and fit as
  :mod:`zap.mating` defines them: a tapped bore receives, a bolt's thread plugs);
* ``sleeve``: a wide opening that runs right through, or wide recesses from both
  ends that meet (a ring, collar, shade or hood): such a part slides over
  something else, so it is not the foundation;
* ``copies``: a part with identical twins (legs, pins, nuts) is rarely the one
  everything is built on.

Both the semantic stream (the ``base_rank`` each part sees) and the implicit
manual's ``base_ranking`` use this one score, so they cannot disagree; the planner
only reads that ranking.
"""

from __future__ import annotations

from zap.ids import id_hash, tie_key
from zap.mating import fits, is_plug, is_receiver
from zap.parser.schema import Interface, PhysProp

W_VOLUME, W_FOOTPRINT, W_CONTAINER, W_RECEIVES, W_SLEEVE, W_COPIES = 1.0, 1.0, 2.0, 0.5, -1.5, -0.5
MAX_RECEIVES = 3
WIDE = 0.45  # a through opening at least this share of the face's shorter side is wide
CONTAINER_WIDE = 0.6  # a floored recess this wide holds parts (a narrower one is a bore)
THROUGH = 0.95  # an opening this deep (share of the extent along its axis) runs through
FLOORED = 0.2  # a container's recess is at least this deep, share of the extent along its axis
MIN_DEPTH = 0.003  # m: shallower recesses are chamfers or carving noise, not containers

#: What the score reads of a part: its measurements, its interfaces and its role (the role
#: decides whether a thread plugs or receives; None before roles are known).
Part = tuple[PhysProp, list[Interface], str | None]


def _face_size(dims: tuple[float, float, float], direction: str) -> tuple[float, float]:
    """(extent along the face normal, shorter side of the face) for one axial direction."""
    axis = "xyz".index(direction[1])
    others = [d for k, d in enumerate(dims) if k != axis]
    return dims[axis], min(others)


def _openings(phys: PhysProp, faces: list[Interface]) -> tuple[bool, bool]:
    """(container, sleeve): a wide floored recess, a wide opening right through.

    A bore seen from both ends whose depths meet runs through as well (the carving
    often leaves its middle filled). A sleeve's far end often reads as a floored
    socket, so a sleeve is never also a container.
    """
    container = sleeve = False
    depth_from = {}
    for f in faces:
        if f.feature not in ("hole", "blind_hole", "socket") or f.size <= 0:
            continue
        along, short = _face_size(phys.obb_dims, f.direction)
        if along <= 0 or f.size < WIDE * short:
            continue
        depth_from[f.direction] = f.depth / along
        if (f.feature == "socket" and f.size >= CONTAINER_WIDE * short
                and depth_from[f.direction] >= FLOORED and f.depth >= MIN_DEPTH):
            container = True
    for axis in "xyz":
        if depth_from.get(f"+{axis}", 0.0) + depth_from.get(f"-{axis}", 0.0) >= THROUGH:
            sleeve = True
    return container and not sleeve, sleeve


def _received(pid: str, parts: dict[str, Part]) -> int:
    """Other parts with a plug that fits a receiver of ``pid``; identical parts count once.

    Its own twins are left out, and a group of twins counts as one partner, so a
    misread feature on a set of identical nuts cannot outvote a real hub.
    """
    phys, faces, role = parts[pid]
    sizes = [f.size for f in faces if is_receiver(role, f.feature) and f.size > 0]
    group = phys.duplicate_group
    partners = set()
    for other, (p, fs, other_role) in parts.items():
        if other == pid or (group is not None and p.duplicate_group == group):
            continue
        if any(fits(f.size, s) for f in fs if is_plug(other_role, f.feature) and f.size > 0
               for s in sizes):
            partners.add(other if p.duplicate_group is None else f"group {p.duplicate_group}")
    return len(partners)


def base_terms(parts: dict[str, Part]) -> dict[str, dict[str, float]]:
    """Part id -> the weighted terms of its base score (their sum is the score)."""
    if not parts:
        return {}
    max_volume = max(p.volume for p, _, _ in parts.values()) or 1.0
    max_foot = max(p.obb_dims[0] * p.obb_dims[1] for p, _, _ in parts.values()) or 1.0
    terms = {}
    for pid, (phys, faces, _) in parts.items():
        if phys.obb_dims[0] <= 0:
            terms[pid] = {"unobserved": -10.0}  # barely observed: nothing to build on
            continue
        container, sleeve = _openings(phys, faces)
        foot = phys.obb_dims[0] * phys.obb_dims[1] / max_foot
        terms[pid] = {
            "volume": W_VOLUME * phys.volume / max_volume,
            "footprint": W_FOOTPRINT * foot,
            "container": W_CONTAINER * container * foot, "sleeve": W_SLEEVE * sleeve,
            "receives": W_RECEIVES * min(_received(pid, parts), MAX_RECEIVES),
            "copies": W_COPIES * (phys.duplicate_group is not None)}
    return terms


def base_scores(parts: dict[str, Part]) -> dict[str, float]:
    """Part id -> base score (higher: more likely the foundation); see the module docstring."""
    return {pid: round(sum(t.values()), 4) for pid, t in base_terms(parts).items()}


def base_ranks(parts: dict[str, Part]) -> dict[str, int]:
    """Part id -> rank by base score, 1 = the likely base (ties: larger volume, then a hash of
    the measured box and faces, then a seeded id hash: never the kit's numbering)."""
    scores = base_scores(parts)

    def measured(pid: str) -> str:
        phys, faces = parts[pid][0], parts[pid][1]
        return tie_key((phys.obb_dims, phys.elongation,
                        tuple(sorted((f.direction, f.feature, f.size) for f in faces))))

    order = sorted(parts, key=lambda pid: (-scores[pid], -parts[pid][0].volume, measured(pid),
                                           id_hash(pid)))
    return {pid: k + 1 for k, pid in enumerate(order)}
