"""``zap vlm ping``: the first thing to run to check a key, a model or a local server.

Also home of :func:`add_vlm_arguments` / :func:`backend_from_args`, so every command
that talks to a model (parse, plan, bench) offers the same ``--vlm``/``--cache`` flags.
"""

from __future__ import annotations

import argparse
import json
import os

from zap.errors import ZapError
from zap.vlm import SPEC_HELP, Backend, VLMAnswer, get_backend, ping_request


def add_vlm_arguments(parser: argparse.ArgumentParser) -> None:
    """The model-selection flags shared by every command that calls a VLM."""
    group = parser.add_argument_group("model")
    group.add_argument(
        "--vlm",
        default=os.environ.get("ZAP_VLM", "heuristic"),
        metavar="SPEC",
        help=f"{SPEC_HELP} (default: $ZAP_VLM or heuristic)",
    )
    group.add_argument("--cache", metavar="PATH", help="SQLite record/replay cache of replies")
    group.add_argument(
        "--cache-mode",
        choices=["record", "replay", "off"],
        help="record: call and store; replay: never call; off (default: record if --cache)",
    )
    group.add_argument(
        "--vlm-timeout", type=float, default=60.0, metavar="S", help="seconds per request"
    )
    group.add_argument(
        "--vlm-retries",
        type=int,
        default=4,
        metavar="N",
        help="retries on 429/5xx/timeouts, with exponential backoff",
    )
    group.add_argument(
        "--api-key-env",
        metavar="VAR",
        help="environment variable holding the API key (default OPENAI_API_KEY/GEMINI_API_KEY)",
    )


def backend_from_args(args: argparse.Namespace) -> Backend:
    """Build the backend the shared flags describe; keys are read here, never printed."""
    api_key = None
    if args.api_key_env:
        api_key = os.environ.get(args.api_key_env)
        if not api_key:
            raise ZapError(
                f"--api-key-env {args.api_key_env}: that variable is not set",
                fix=f"export {args.api_key_env}=... first",
            )
    return get_backend(
        args.vlm,
        cache=args.cache,
        cache_mode=args.cache_mode,
        timeout=args.vlm_timeout,
        max_retries=args.vlm_retries,
        api_key=api_key,
    )


def register(subparsers: argparse._SubParsersAction) -> None:
    vlm = subparsers.add_parser("vlm", help="check and use model backends")
    vlm_sub = vlm.add_subparsers(dest="vlm_command", metavar="SUBCOMMAND")
    ping = vlm_sub.add_parser(
        "ping", help="send text + one tiny image to a backend; print the answer and usage"
    )
    add_vlm_arguments(ping)
    ping.set_defaults(func=run_ping)
    vlm.set_defaults(func=lambda _args: vlm.print_help() or 2)


def run_ping(args: argparse.Namespace) -> int:
    backend = backend_from_args(args)
    answer = backend.complete(ping_request())
    print(f"backend  {backend.spec}")
    if answer.backend == "heuristic":
        print("         offline heuristic: no model was contacted")
    print(f"answer   {json.dumps(answer.parsed)}")
    print(f"usage    {describe_usage(answer)}")
    return 0


def describe_usage(answer: VLMAnswer) -> str:
    retries = f"{answer.retries} retr{'y' if answer.retries == 1 else 'ies'}"
    if answer.cost_usd is None:
        cost = "cost unknown (model not in the price table)"
    else:
        cost = f"est. cost ${answer.cost_usd:.6f}"
    flags = [name for name, on in (("cached", answer.cached), ("repaired", answer.repaired)) if on]
    return (
        f"{answer.usage.input_tokens} input + {answer.usage.output_tokens} output tokens, "
        f"{answer.latency_s:.2f} s, {retries}, {cost}"
        + (f" [{', '.join(flags)}]" if flags else "")
    )
