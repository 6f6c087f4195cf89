"""Arguments and output helpers shared by the subcommands."""

from __future__ import annotations

import argparse

from rich.console import Console

from zap.assembly import Assembly, load_assembly

console = Console()
err_console = Console(stderr=True)


def add_assembly_argument(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("assembly", help="assembly folder: one mesh per part (+ assembly.json)")
    parser.add_argument("--max-mesh-mb", type=float, default=None,
                        help="refuse mesh files larger than this (default 200, env ZAP_MAX_MESH_MB)")


def load_from_args(args: argparse.Namespace) -> Assembly:
    return load_assembly(args.assembly, max_mesh_mb=args.max_mesh_mb)


def parse_id_list(text: str | None) -> list[str]:
    """'0,3, 1' -> ['0', '3', '1']; empty or None -> []."""
    if not text:
        return []
    return [t.strip() for t in text.split(",") if t.strip()]
