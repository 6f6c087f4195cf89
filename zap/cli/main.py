"""Entry point of ``zap``: builds the subcommand parser and turns user errors into one line.

Each stage has one module in :mod:`zap.cli` exposing ``register(subparsers)``,
which adds its subcommand and sets ``func(args) -> int`` as the handler. The
order of :data:`COMMAND_MODULES` is the order of the data flow, and that is the
order ``zap --help`` lists them in.
"""

from __future__ import annotations

import argparse
import importlib
import os
import sys
import traceback

from zap import __version__
from zap.errors import ZapError

COMMAND_MODULES = [
    "zap.cli.assembly_cmds",  # info, validate
    "zap.cli.import_cmd",  # import
    "zap.cli.observe_cmd",  # observe
    "zap.cli.parse_cmd",  # parse
    "zap.cli.vlm_cmd",  # vlm ping
    "zap.cli.verify_cmd",  # verify
    "zap.cli.plan_cmd",  # plan
    "zap.cli.execute_cmd",  # execute, rehearse
    "zap.cli.bench_cmd",  # bench build / gallery / run / report
]


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(
        prog="zap",
        description="Zero-shot assembly planning: load -> observe -> parse -> plan -> verify -> bench.",
    )
    parser.add_argument("--version", action="version", version=f"zap {__version__}")
    sub = parser.add_subparsers(dest="command", metavar="COMMAND")
    for name in COMMAND_MODULES:
        try:
            module = importlib.import_module(name)
        except ModuleNotFoundError as exc:
            if exc.name == name:  # stage not built yet in this checkout
                continue
            raise
        module.register(sub)
    return parser


def innermost_parser(parser: argparse.ArgumentParser, args: argparse.Namespace
                     ) -> argparse.ArgumentParser:
    """The (sub)subcommand's parser that ``args`` went through, so its usage is shown."""
    while True:
        subs = [a for a in parser._actions if isinstance(a, argparse._SubParsersAction)]
        chosen = getattr(args, subs[0].dest, None) if subs else None
        if chosen is None:
            return parser
        parser = subs[0].choices[chosen]


def main(argv: list[str] | None = None) -> int:
    """Run one command; exit codes are documented in docs/formats.md ("Exit codes")."""
    parser = build_parser()
    args, unknown = parser.parse_known_args(argv)
    if unknown:  # exits 2 with the usage of the subcommand, not of ``zap``
        innermost_parser(parser, args).error(f"unrecognized arguments: {' '.join(unknown)}")
    if not getattr(args, "func", None):
        parser.print_help()
        return 2
    try:
        return int(args.func(args) or 0)
    except ZapError as exc:
        print(f"zap {args.command}: error: {exc}", file=sys.stderr)
        return 2
    except BrokenPipeError:  # the reader (``| head``) left: stop quietly, as Unix tools do
        devnull = os.open(os.devnull, os.O_WRONLY)
        os.dup2(devnull, sys.stdout.fileno())  # Python's exit flush must not raise again
        return 0
    except OSError as exc:  # a file the user named could not be read or written
        where = f"{exc.filename}: " if exc.filename else ""
        print(f"zap {args.command}: error: {where}{exc.strerror or exc} (check that the path "
              "exists and is writable, and that the disk has space)", file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        print(f"zap {args.command}: interrupted", file=sys.stderr)
        return 130
    except Exception:  # a bug: never let it exit 1, which means "no plan"
        traceback.print_exc()
        print(f"zap {args.command}: internal error (a bug; please report the traceback above)",
              file=sys.stderr)
        return 3


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
