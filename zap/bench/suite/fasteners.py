"""Threaded and plain fasteners shared by several families (millimetres, axis along z).

Each threaded helper returns the fastener *and* the thread solid, so the caller
can subtract the very same thread from the nut or the tapped part: the two then
fit exactly and come apart only by the screw motion of that pitch.
"""

from __future__ import annotations

from dataclasses import dataclass

from zap.bench.suite.csg import Solid, cylinder, helix

#: Thread proportions relative to the plain shank radius: the thread's crest
#: (core + depth = 0.9 r) stays inside the shank, so the threaded end passes
#: through a hole that fits the shank exactly.
CORE = 0.6
DEPTH = 0.3
PITCH = 1.25


@dataclass(frozen=True)
class Thread:
    """A right-handed external thread of ``length`` starting at ``z0`` (upwards)."""

    x: float
    y: float
    z0: float
    length: float
    r_shank: float

    @property
    def pitch(self) -> float:
        return PITCH * self.r_shank

    def solid(self) -> Solid:
        return helix(CORE * self.r_shank, DEPTH * self.r_shank, self.pitch,
                     (self.x, self.y, self.z0), self.length)


def bolt_down(x: float, y: float, z_head: float, r: float, plain: float, threaded: float,
              hex_head: bool = True) -> tuple[Solid, Thread]:
    """Bolt whose head rests on the face at ``z_head`` and whose shank points down.

    ``plain`` mm of full-radius shank below the head, then ``threaded`` mm of thread.
    """
    head = cylinder(1.8 * r, (x, y, z_head), 1.4 * r, segments=6 if hex_head else 24)
    shank = cylinder(r, (x, y, z_head - plain), plain)
    thread = Thread(x, y, z_head - plain - threaded, threaded, r)
    return head + shank + thread.solid(), thread


def nut(thread: Thread, z_bottom: float, height: float) -> Solid:
    """Hexagon nut between ``z_bottom`` and ``z_bottom + height`` on ``thread``."""
    body = cylinder(1.8 * thread.r_shank, (thread.x, thread.y, z_bottom), height, segments=6)
    return body - thread.solid()
