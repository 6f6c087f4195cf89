"""Stage 1 of the data flow: read an assembly, describe it, and say what is wrong with it."""

from zap.assembly.contacts import Contact, ContactGraph, contact_graph
from zap.assembly.load import MESH_EXTENSIONS, load_assembly
from zap.assembly.model import Assembly, LoadNote, Part
from zap.assembly.tolerances import Tolerances

__all__ = [
    "MESH_EXTENSIONS",
    "Assembly",
    "Contact",
    "ContactGraph",
    "LoadNote",
    "Part",
    "Tolerances",
    "contact_graph",
    "load_assembly",
]
