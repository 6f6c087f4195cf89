"""``registration.json``: which twin part each instance is and where it lies (``zap.registration/1``).

This file is the contract between perception and robot execution (which picks each
part at its staging pose); :func:`read_registration` is the one way to read it.
"""

from __future__ import annotations

import json
import math
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from zap.errors import ZapError
from zap.perception.register import Registration

FORMAT = "zap.registration/1"
FILE = "registration.json"
STATUSES = ("ok", "ambiguous", "unmatched")
SHOWN_IDS = 5  # ids per kind in a failure's one-line summary


@dataclass(frozen=True)
class RegisteredInstance:
    """One segmented instance: its twin part id (None when unmatched) and staging pose."""

    instance: int  # 0-based; label instance + 1 in views/<view>/labels.png
    part: str | None
    pose: np.ndarray  # 4x4, the part's mesh frame (assembled pose) -> table/world frame
    residual: float | None  # metres, RMS distance of the observed points to the posed mesh
    confidence: float  # 0..1
    status: str  # "ok" | "ambiguous" | "unmatched"


@dataclass(frozen=True)
class RegistrationRecord:
    instances: list[RegisteredInstance]
    unobserved: list[str]  # twin parts no instance was assigned to

    def by_part(self) -> dict[str, RegisteredInstance]:
        """The instance registered as each part (unmatched instances have none)."""
        return {r.part: r for r in self.instances if r.part is not None}

    def failures(self) -> list[str]:
        """Why this registration cannot drive a run: unmatched instances, unobserved parts."""
        out = [f"instance {r.instance} matches no twin part" for r in self.instances
               if r.part is None]
        return out + [f"twin part {pid} was not observed" for pid in self.unobserved]

    def failure_summary(self, shown: int = SHOWN_IDS) -> str:
        """:meth:`failures` in one line: the counts and the first ``shown`` ids of each kind.

        An over-segmented layout leaves a hundred unmatched instances, and a message listing
        each one is no longer a line a person reads; ``registration.json`` keeps every one.
        """
        unmatched = [str(r.instance) for r in self.instances if r.part is None]
        out = []
        if unmatched:
            verb = "instance matches" if len(unmatched) == 1 else "instances match"
            out.append(f"{len(unmatched)} {verb} no twin part ({few(unmatched, shown)})")
        if self.unobserved:
            verb = "twin part was" if len(self.unobserved) == 1 else "twin parts were"
            out.append(f"{len(self.unobserved)} {verb} not observed ({few(self.unobserved, shown)})")
        return "; ".join(out)


def few(ids: list[str], shown: int) -> str:
    """``ids`` joined, the first ``shown`` of them and how many more."""
    more = len(ids) - shown
    return ", ".join(ids[:shown]) + (f" and {more} more" if more > 0 else "")


def registration_json(reg: Registration) -> dict:
    """The ``zap.registration/1`` document of ``reg`` (exactly the contract's keys)."""
    instances = []
    for m in reg.matches:
        residual = float(m.residual) if math.isfinite(m.residual) else None
        instances.append({"instance": m.instance, "part": m.part,
                          "pose": [[float(x) for x in row] for row in m.pose],
                          "residual": residual, "confidence": float(m.confidence),
                          "status": m.status})
    return {"format": FORMAT, "instances": instances, "unobserved": list(reg.unobserved)}


def write_registration(obs_dir: Path, reg: Registration) -> Path:
    path = Path(obs_dir) / FILE
    path.write_text(json.dumps(registration_json(reg), indent=1))
    return path


def read_registration(obs_dir: str | Path) -> RegistrationRecord:
    """Read ``OBS/registration.json``; every malformed field is one :class:`ZapError` line."""
    path = Path(obs_dir) / FILE
    fix = "rerun `zap observe` with the twin (ASSEMBLY) so that registration runs"
    if not path.exists():
        raise ZapError("registration.json is missing", path=path, fix=fix)
    try:
        doc = json.loads(path.read_text(encoding="utf-8"))
    except (json.JSONDecodeError, UnicodeDecodeError) as exc:
        raise ZapError(f"not valid JSON ({exc.__class__.__name__})", path=path, fix=fix) from None
    if not isinstance(doc, dict) or doc.get("format") != FORMAT:
        found = doc.get("format") if isinstance(doc, dict) else None
        raise ZapError(f"format is {found!r}, expected {FORMAT!r}", path=path, fix=fix)
    try:
        instances = []
        for entry in doc["instances"]:
            pose = np.asarray(entry["pose"], dtype=float)
            if pose.shape != (4, 4) or entry["status"] not in STATUSES:
                raise ValueError(f"instance {entry.get('instance')}: pose must be 4x4 and status "
                                 f"one of {STATUSES}")
            part = entry["part"]
            residual = entry["residual"]
            instances.append(RegisteredInstance(int(entry["instance"]), None if part is None else str(part),
                                                pose, None if residual is None else float(residual),
                                                float(entry["confidence"]), str(entry["status"])))
        unobserved = [str(p) for p in doc["unobserved"]]
    except (KeyError, TypeError, ValueError) as exc:
        raise ZapError(f"bad registration entry ({exc.__class__.__name__}: {exc})", path=path,
                       fix=fix) from None
    return RegistrationRecord(instances, unobserved)
