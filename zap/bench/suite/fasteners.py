"""Threaded and plain fasteners shared by several families (millimetres, axis along z).

Each threaded helper returns the fastener *and* the thread solid, so the caller
can subtract the very same thread from the nut or the tapped part: the two then
fit exactly and come apart only by the screw motion of that pitch.
"""

from __future__ import annotations

from dataclasses import dataclass

from zap.bench.suite.csg import Solid, cylinder, helix
from zap.verify.gripper import PAD_ENGAGE

#: Thread proportions relative to the plain shank radius: the thread's crest
#: (core + depth = 0.9 r) stays inside the shank, so the threaded end passes
#: through a hole that fits the shank exactly.
CORE = 0.6
DEPTH = 0.3
PITCH = 1.25
#: The least head height (mm) a Robotiq 2F-85 holds a bolt by: a grasp keeps PAD_ENGAGE of
#: pad beyond its contacts, so on a lower head the fingertips would end in the face the
#: head rests on; the margin leaves room for contacts sampled over the head's height.
GRIP_HEAD = 2 * PAD_ENGAGE * 1e3 + 2.0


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

    ``plain`` mm of full-radius shank below the head, then ``threaded`` mm of thread; the
    head is 1.4 r tall, at least :data:`GRIP_HEAD`.
    """
    head = cylinder(1.8 * r, (x, y, z_head), max(1.4 * r, GRIP_HEAD),
                    segments=6 if hex_head else 24)
    shank = cylinder(r, (x, y, z_head - plain), plain)
    thread = Thread(x, y, z_head - plain - threaded, threaded, r)
    return head + shank + thread.solid(), thread


def nut(thread: Thread, z_bottom: float, height: float) -> Solid:
    """Hexagon nut between ``z_bottom`` and ``z_bottom + height`` on ``thread``."""
    body = cylinder(1.8 * thread.r_shank, (thread.x, thread.y, z_bottom), height, segments=6)
    return body - thread.solid()
