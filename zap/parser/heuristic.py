"""The offline semantic stream: names and roles from the geometric stream, by explainable rules.

Registered with :func:`zap.vlm.register_heuristic` for the ``parse_part`` task,
so ``--vlm heuristic`` runs the same pipeline as a real model. The handler sees
only ``request.payload`` (the part's measurements, a one-line summary of every
part, the goal text): no images, meshes or labels. Each rule is one line of
:func:`classify` and is listed in ``docs/parser.md``; the first that fires wins.

Words: d0 >= d1 >= d2 are the box dimensions; *rod*: d0 >= 2.2 d1; *disc*:
d0 ~ d1 (within 12 %) and d2 <= 0.6 d0; *plate*: d2 <= 0.35 d1; *round*: the
silhouette across the axis fills ~pi/4 of its rectangle (a circle) rather than
all of it; *bore*: a through hole along the thin axis; *base*: rank 1 by the
base score (:mod:`zap.parser.foundation`).
"""

from __future__ import annotations

from typing import Any

from zap.parser.semantic import TASK_PART
from zap.vlm import VLMRequest, register_heuristic

ROUND_MAX = 0.86  # section fill below this reads as round (circle 0.785, square 1.0)
MATERIAL_BY_COLOUR = {"grey": "metal", "black": "metal", "white": "plastic", "brown": "wood"}


def _features(part: dict[str, Any]) -> dict[str, dict[str, Any]]:
    return {i["direction"]: i for i in part["interfaces"]}


def _has(faces: dict[str, dict[str, Any]], dirs: tuple[str, ...], *kinds: str) -> bool:
    return any(faces[d]["feature"] in kinds for d in dirs if d in faces)


#: Words in the goal text that name a role: the goal says which of the shapes that fit is meant.
GOAL_WORDS = {
    "fastener": ("screw", "bolt", "cap"), "pin": ("pin", "dowel", "peg"), "nut": ("nut",),
    "gear": ("gear",), "ring": ("ring", "bearing", "spacer", "washer", "gasket"),
    "wheel": ("wheel",), "shaft": ("shaft", "axle", "pole", "rod"), "leg": ("leg", "foot", "feet"),
    "panel": ("shelf", "shelves", "panel", "plate", "board", "flange"), "cover": ("cover", "lid",
                                                                             "top", "cabin"),
    "brick": ("brick",), "rail": ("rail", "beam"), "connector": ("knob", "coupler", "connector",
                                                                  "bracket"),
    "body": ("drawer", "cartridge", "body", "chassis"),
}


def _pick(candidates: list[tuple[str, str]], goal: str) -> tuple[str, str]:
    """The first candidate role the goal names, else the first (most likely by shape)."""
    for role, reason in candidates:
        if any(word in goal for word in GOAL_WORDS.get(role, ())):
            return role, f"{reason}; the goal names {role}s"
    return candidates[0]


def classify(part: dict[str, Any], assembly: list[dict[str, Any]], goal: str) -> tuple[str, str]:
    """(role, reason) for one part: shape rules list candidates, the goal text picks among them."""
    d0, d1, d2 = (float(v) for v in part["obb_dims_m"])
    if d0 <= 0:
        return "other", "barely observed"
    faces = _features(part)
    shape = part.get("shape", {})
    rank = {p["part_id"]: p["base_rank"] for p in assembly}.get(part["part_id"], len(assembly))
    largest = max(float(p["obb_dims_m"][0]) for p in assembly)
    dup = part.get("duplicate_group")
    copies = sum(1 for p in assembly if dup is not None and p["duplicate_group"] == dup)
    long_ = d0 >= 1.5 * d1
    disc = d1 >= 0.84 * d0 and d2 <= 0.6 * d0
    plate = d2 <= 0.35 * d1
    round_x = shape.get("section_x", 1.0) < ROUND_MAX
    uniform = shape.get("uniform_x", 1.0) >= 0.65
    small = d0 <= 0.35 * largest
    ends, thin = ("+x", "-x"), ("+z", "-z")
    bore = _has(faces, thin, "hole", "socket", "thread")
    bore_size = max((faces[d]["size_m"] for d in thin if faces[d]["feature"] in
                     ("hole", "socket", "thread")), default=0.0)
    holes = max((faces[d]["count"] for d in thin if faces[d]["feature"] == "hole"), default=0)
    text = (goal or "").lower()

    if rank == 1:
        return "base", "best base score (size, footprint, receives others), built onto first"
    if long_ and not uniform and small:
        return _pick([("fastener", "slender with a head: a screw or bolt"),
                      ("connector", "small part with a collar")], text)
    if long_ and round_x:
        rod = [("shaft", "long plain round rod"), ("pin", "short plain round rod")]
        if d0 < 2.0 * d1 and small:
            rod.reverse()
        return _pick(rod + [("leg", "round post"), ("fastener", "threaded rod")], text)
    if d0 >= 2.2 * d1 and not plate:
        bars = [("rail", "long square bar"), ("leg", "square post")]
        if copies >= 3 or (_has(faces, ends, "peg") and d0 >= 0.3 * largest):
            bars.reverse()
        return _pick(bars + [("shaft", "bar")], text)
    if disc and bore:
        if d2 >= 0.33 * d0 and small:
            return _pick([("nut", "small thick disc with a bore"),
                          ("ring", "thick ring")], text)
        if _has(faces, ("+x", "-x", "+y", "-y"), "slot") or shape.get("section_z", 1) < 0.74:
            return _pick([("gear", "disc with a bore and a notched rim (teeth)"),
                          ("ring", "disc with a bore")], text)
        discs = [("ring", "annulus: thin disc with one wide bore"),
                 ("wheel", "round disc on a small bore"), ("gear", "disc with a bore")]
        if holes > 1:
            discs.insert(0, ("panel", "flat disc with several holes"))
        elif bore_size < 0.3 * d1:
            discs.insert(0, discs.pop(1))
        return _pick(discs, text)
    if plate:
        base = next((p for p in assembly if p["base_rank"] == 1), None)
        plates = [("panel", "flat plate"), ("cover", "plate that closes something")]
        if base is not None and _footprint_matches(part, base):
            plates.reverse()
        return _pick(plates, text)
    blocks = [("body", "bulky part"), ("brick", "block"), ("connector", "small block")]
    if _has(faces, thin, "stud"):
        blocks.insert(0, ("brick", "block with studs"))
    elif small:
        blocks.insert(0, blocks.pop(2))
    return _pick(blocks, text)


def _footprint_matches(part: dict[str, Any], base: dict[str, Any]) -> bool:
    a, b = part["obb_dims_m"], base["obb_dims_m"]
    return abs(a[0] - b[0]) <= 0.1 * b[0] and abs(a[1] - b[1]) <= 0.1 * b[1]


def relabel(part: dict[str, Any], role: str) -> list[dict[str, str]]:
    """Interface types that follow from the role, where the carving cannot see them.

    A nut's bore is threaded; a plain rod's ends are pegs; a fastener's slender
    end is its thread; and "flat" is only a mating face on the broad faces of
    plates and blocks (+-z) or the end of a rod (+-x): a side wall is none.
    """
    faces = _features(part)
    shape = part.get("shape", {})
    out: dict[str, str] = {}
    for d, f in faces.items():
        feature = f["feature"]
        if feature == "flat" and d not in ("+z", "-z") and not (role in ("pin", "shaft",
                                                                         "fastener")
                                                                and d in ("+x", "-x")):
            out[d] = "none"
    if role == "nut":
        for d in ("+z", "-z"):
            if faces[d]["feature"] in ("hole", "socket"):
                out[d] = "thread"
    if role in ("pin", "shaft"):
        for d in ("+x", "-x"):
            if faces[d]["feature"] in ("flat", "none", "stud"):
                out[d] = "peg"
    if role == "fastener":
        small = min(("+x", "-x"), key=lambda d: faces[d]["size_m"] if faces[d]["feature"] in
                    ("peg", "stud", "thread") else 1e9)
        if faces[small]["feature"] in ("peg", "stud"):
            out[small] = "thread"
        other = "-x" if small == "+x" else "+x"
        if faces[other]["feature"] == "none":
            out[other] = "flat"
    if role in ("pin", "shaft", "fastener") and shape.get("section_x", 1.0) < ROUND_MAX:
        for d in ("+y", "-y", "+z", "-z"):
            if faces[d]["feature"] == "flat":
                out[d] = "none"
    return [{"direction": d, "feature": f} for d, f in sorted(out.items())
            if f != faces[d]["feature"]]


NAMES = {
    "base": "base", "body": "body", "panel": "plate", "leg": "leg", "rail": "rail",
    "shaft": "shaft", "gear": "gear", "ring": "ring", "fastener": "screw", "pin": "pin",
    "nut": "nut", "cover": "cover", "wheel": "wheel", "brick": "brick",
    "connector": "connector", "other": "part",
}
FUNCTION = {
    "base": "the foundation the other parts are placed on; goes first",
    "body": "a main component seated on or in the base",
    "panel": "a plate stacked or fixed onto the structure",
    "leg": "a support fixed to the main part",
    "rail": "a long member bridging other parts",
    "shaft": "an axle that other parts slide onto",
    "gear": "slides onto a shaft",
    "ring": "a spacer or bearing that slides onto a shaft or bolt",
    "fastener": "fixes parts together; goes late, through aligned holes",
    "pin": "locates two parts; inserted into matching holes",
    "nut": "screwed onto a thread last to retain the stack",
    "cover": "closes the base; goes after what it covers",
    "wheel": "turns on an axle",
    "brick": "stacks on studs",
    "connector": "joins two or more parts",
    "other": "supports the assembly",
}


def answer(request: VLMRequest) -> dict[str, Any]:
    """The heuristic ``parse_part`` answer (see :func:`classify` and :func:`relabel`)."""
    payload = request.payload or {}
    part, assembly = payload["part"], payload["assembly"]
    role, reason = classify(part, assembly, payload.get("goal") or "")
    d0, d1, d2 = (float(v) * 1000 for v in part["obb_dims_m"])
    colour = part.get("colour", "grey")
    shape = "round" if part.get("shape", {}).get("section_x", 1.0) < ROUND_MAX else "square"
    feats = sorted({f["feature"] for f in part["interfaces"]} - {"none", "flat"})
    described = ", ".join(feats) if feats else "no mating features"
    dup = part.get("duplicate_group")
    name = f"{colour} {shape if role in ('pin', 'shaft', 'leg', 'rail') else ''} {NAMES[role]}"
    return {
        "part_id": part["part_id"],
        "sem_sum": {
            "name": " ".join(name.split()),
            "role": role,
            "colour": colour,
            "material": MATERIAL_BY_COLOUR.get(colour, "plastic"),
            "description": f"{d0:.0f} x {d1:.0f} x {d2:.0f} mm, {described}; {reason}"
                           + (f"; identical to the other parts of group {dup}"
                              if dup is not None else ""),
            "assembly_role": FUNCTION[role],
        },
        "interface_labels": relabel(part, role),
    }


register_heuristic(TASK_PART, answer)
