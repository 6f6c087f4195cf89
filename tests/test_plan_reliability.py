"""Issue 12: `zap plan` and friends under bad input and misbehaving model servers.

Model servers are real HTTP servers on 127.0.0.1 (tests/vlm_servers.py) spoken to by
the official openai client; assemblies are generated meshes and the real ASAP beam.
"""

from __future__ import annotations

import json
import shutil
import time
from pathlib import Path

import pytest
import trimesh

from tests.conftest import real_path
from tests.test_planner_real import write_pegboard
from tests.vlm_servers import ScriptedServer, fail, reply, vlm_env  # noqa: F401 - fixture
from zap.cli.main import main


@pytest.fixture(scope="module")
def board_dir(tmp_path_factory) -> Path:
    return write_pegboard(tmp_path_factory.mktemp("pegboard"))


@pytest.fixture(scope="module")
def board_obs(board_dir, tmp_path_factory) -> Path:
    """The pegboard observed once (offline plan), reused with --obs by the model tests."""
    out = tmp_path_factory.mktemp("observed")
    assert main(["plan", str(board_dir), "--out", str(out), "--no-gif"]) == 0
    return out / "observations"


def _one_line_error(capsys, *needles: str) -> str:
    err = capsys.readouterr().err
    lines = [line for line in err.splitlines() if line.strip()]
    assert len(lines) == 1 and "Traceback" not in err, err
    for needle in needles:
        assert needle in lines[0], lines[0]
    return lines[0]


def _cubes(folder: Path, size: float = 0.1, count: int = 2) -> Path:
    folder.mkdir(parents=True)
    for k in range(count):
        box = trimesh.creation.box((size, size, size))
        box.apply_translation((0, 0, size * (k + 0.5)))
        box.export(folder / f"{k}.obj")
    return folder


# ----- item 1: a model server that never replies -------------------------------------------

@pytest.mark.slow
@pytest.mark.usefixtures("vlm_env")
def test_silent_model_server_cannot_hang_plan(board_dir, board_obs, tmp_path, capsys) -> None:
    """Default --vlm-timeout (60 s) and --vlm-retries (4): only the wall-time budget ends it.

    The budget leaves room for the parser's geometric stream (seconds of CPU), so the run
    is waiting on the model when the budget ends.
    """
    budget = 30
    with ScriptedServer("openai", then=reply("{}", delay_s=3600)) as server:
        started = time.monotonic()
        code = main(["plan", str(board_dir), "--out", str(tmp_path / "out"), "--no-gif",
                     "--obs", str(board_obs), "--vlm", f"openai:silent@{server.url}",
                     "--time-budget", str(budget)])
        elapsed = time.monotonic() - started
        asked = len(server.received)
    captured = capsys.readouterr()
    assert code == 1 and asked >= 1
    assert budget - 1 < elapsed < budget + 5, elapsed
    failure = [line for line in captured.out.splitlines() if "FAILURE" in line]
    assert len(failure) == 1 and f"wall_time_s budget of {budget} s" in failure[0], captured.out
    assert "model calls failed" in failure[0] and "no answer" in failure[0]
    data = json.loads((tmp_path / "out" / "plan.json").read_text())
    assert not data["success"] and data["vlm_fallback"]["failed_calls"] >= 1


@pytest.mark.usefixtures("vlm_env")
@pytest.mark.parametrize("protocol", ["openai", "gemini"])
def test_deadline_cuts_request_timeouts_and_retries(protocol) -> None:
    """The default 60 s x 5 attempts per request shrink to what the run's deadline leaves."""
    from zap.vlm import VLMUnavailable, get_backend
    from zap.vlm.ping import ping_request

    pytest.importorskip("openai" if protocol == "openai" else "google.genai")  # import time aside
    with ScriptedServer(protocol, then=reply("{}", delay_s=3600)) as server:
        backend = get_backend(f"{protocol}:silent@{server.url}", api_key="k")
        backend.deadline = time.monotonic() + 2.0
        started = time.monotonic()
        with pytest.raises(VLMUnavailable, match="within the run's wall-time budget"):
            backend.complete(ping_request())
        assert time.monotonic() - started < 3.5
        started = time.monotonic()  # once the budget is spent, no request is even sent
        with pytest.raises(VLMUnavailable, match="within the run's wall-time budget"):
            backend.complete(ping_request())
        assert time.monotonic() - started < 0.5 and len(server.received) == 1


# ----- item 8: the fallback is printed and recorded ------------------------------------------

@pytest.mark.slow  # each run parses the pegboard again (seconds of CPU)
@pytest.mark.parametrize("status", [500, 401])
@pytest.mark.usefixtures("vlm_env")
def test_vlm_fallback_is_printed_and_recorded(status, board_dir, board_obs, tmp_path,
                                              capsys) -> None:
    out = tmp_path / "out"
    with ScriptedServer("openai", then=fail(status)) as server:
        code = main(["plan", str(board_dir), "--out", str(out), "--no-gif", "--vlm-retries", "0",
                     "--obs", str(board_obs), "--vlm", f"openai:broken@{server.url}"])
        asked = len(server.received)
    captured = capsys.readouterr()
    assert code == 0 and "plan found" in captured.out  # the heuristic still plans
    data = json.loads((out / "plan.json").read_text())
    fallback = data["vlm_fallback"]
    assert fallback["failed_calls"] == fallback["calls"] == asked > 0
    assert set(fallback["tasks"]) == {"parse_part", "propose_next"}
    assert f"HTTP {status}" in fallback["first_error"]
    assert f"VLM fallback: {asked} of {asked} model calls failed" in captured.err


@pytest.mark.slow
def test_plan_json_says_no_fallback_offline(board_obs) -> None:
    assert json.loads((board_obs.parent / "plan.json").read_text())["vlm_fallback"] is None


# ----- items 2, 6, 12: plan refuses what validate rejects, and says what is wrong --------------

@pytest.mark.real
def test_plan_refuses_a_duplicated_part(tmp_path, capsys) -> None:
    folder = tmp_path / "beam"
    shutil.copytree(real_path("asap_beam"), folder)
    shutil.copy(folder / "2.obj", folder / "5.obj")
    assert main(["plan", str(folder), "--out", str(tmp_path / "out")]) == 2
    _one_line_error(capsys, "not usable: interpenetration", "part 5 lies inside part 2",
                    "zap validate")
    assert not (tmp_path / "out").exists()  # refused before any work


def test_plan_refuses_a_degenerate_mesh_without_a_traceback(tmp_path, capsys) -> None:
    folder = _cubes(tmp_path / "flat")
    flat = trimesh.Trimesh(vertices=[[0, 0, 0.2], [0.1, 0, 0.2], [0, 0.1, 0.2]], faces=[[0, 1, 2]])
    flat.export(folder / "2.obj")
    assert main(["plan", str(folder), "--out", str(tmp_path / "out")]) == 2
    _one_line_error(capsys, "not usable: degenerate", "part 2")


def test_one_part_is_nothing_to_plan(tmp_path, capsys) -> None:
    folder = _cubes(tmp_path / "one", count=1)
    assert main(["plan", str(folder), "--out", str(tmp_path / "out")]) == 2
    _one_line_error(capsys, "nothing to plan", "at least 2 parts, found 1")


def test_parts_1000x_too_big_say_check_units(tmp_path, capsys) -> None:
    folder = _cubes(tmp_path / "huge", size=100.0)  # millimetre numbers declared as metres
    (folder / "assembly.json").write_text(json.dumps({"units": "m"}))
    assert main(["plan", str(folder), "--out", str(tmp_path / "out")]) == 2
    _one_line_error(capsys, "m across", "'units'")


# ----- item 4: unwritable outputs are bad input, exit 2 --------------------------------------

def test_unwritable_plan_and_observe_outputs_exit_2(board_dir, tmp_path, capsys) -> None:
    a_file = tmp_path / "taken.txt"
    a_file.write_text("not a folder")
    for command in ("plan", "observe"):
        assert main([command, str(board_dir), "--out", str(a_file)]) == 2
        _one_line_error(capsys, str(a_file), "is a file, not a folder", "--out")
        assert main([command, str(board_dir), "--out", str(a_file / "sub")]) == 2
        _one_line_error(capsys, str(a_file / "sub"), "cannot write here", "writable --out")
    assert sorted(p.name for p in tmp_path.iterdir()) == ["taken.txt"]  # no temporary folders


def test_unwritable_bench_outputs_exit_2(tmp_path, capsys) -> None:
    a_file = tmp_path / "taken.txt"
    a_file.write_text("not a folder")
    suite = tmp_path / "suite"
    _cubes(suite / "a")
    assert main(["bench", "build", "--out", str(a_file)]) == 2
    _one_line_error(capsys, str(a_file), "is a file, not a folder")
    assert main(["bench", "run", str(suite), "--out", str(a_file / "results.jsonl")]) == 2
    _one_line_error(capsys, str(a_file), "is a file, not a folder", "--out")
    assert main(["bench", "run", str(suite), "--out", str(suite)]) == 2
    _one_line_error(capsys, "is a folder, not a file")
    results = tmp_path / "results.jsonl"
    results.write_text(json.dumps({"key": "a|ida|0|400|heuristic|", "method": "ida",
                                   "success": True, "verifier_calls": 3}) + "\n")
    assert main(["bench", "report", str(results), "--out", str(a_file)]) == 2
    _one_line_error(capsys, "is a file, not a folder")
    assert sorted(p.name for p in tmp_path.iterdir()) == ["results.jsonl", "suite", "taken.txt"]


# ----- items 11, 13: small things ---------------------------------------------------------

def test_verify_order_with_no_ids_is_unusable_input(board_dir, capsys) -> None:
    assert main(["verify", str(board_dir), "--order", ","]) == 2
    _one_line_error(capsys, "--order ','", "names no part")


def test_time_budget_must_be_positive(board_dir, tmp_path, capsys) -> None:
    assert main(["plan", str(board_dir), "--out", str(tmp_path), "--time-budget", "0"]) == 2
    _one_line_error(capsys, "--time-budget must be more than 0 s")


def test_unknown_flag_shows_the_subcommand_usage(board_dir, capsys) -> None:
    with pytest.raises(SystemExit) as exit_:
        main(["plan", str(board_dir), "--out", "x", "--bogus"])
    err = capsys.readouterr().err
    assert exit_.value.code == 2
    assert err.startswith("usage: zap plan") and "zap plan: error: unrecognized arguments: --bogus" in err


# ----- issue 11 "shared CLI options": one group each, passed through ---------------------------

@pytest.mark.slow
def test_plan_passes_the_verifier_options_through(board_dir, board_obs, tmp_path) -> None:
    from zap.verify import VerifierConfig

    cache = tmp_path / "vcache"
    assert main(["plan", str(board_dir), "--out", str(tmp_path / "o"), "--no-gif", "--obs",
                 str(board_obs), "--no-screws", "--penetration", "0.002",
                 "--cache-dir", str(cache)]) == 0
    key = VerifierConfig(screws=False, penetration_rel=0.002).cache_key()
    # the relation and, beside it, the grasps: both under the options' key
    names = sorted(p.name.split("-", 1)[1] for p in (cache / "verify").iterdir())
    assert names == [f"{key}-grasps.json", f"{key}.json"]


def test_every_model_and_verifier_command_takes_the_same_options() -> None:
    from zap.cli.main import build_parser

    parser = build_parser()
    model = ["--vlm", "heuristic", "--cache-mode", "off", "--vlm-timeout", "5", "--vlm-retries", "1"]
    verifier = ["--penetration", "0.003", "--no-screws", "--cache-dir", "d"]
    for argv in (["plan", "A", "--out", "o", *model, *verifier], ["parse", "O", *model],
                 ["vlm", "ping", *model], ["verify", "A", "--order", "0,1", *verifier],
                 ["bench", "run", "S", *model, *verifier]):
        args = parser.parse_args(argv)
        for name, value in (("vlm_timeout", 5.0), ("vlm_retries", 1), ("penetration", 0.003),
                            ("no_screws", True)):
            if hasattr(args, name):
                assert getattr(args, name) == value, (argv[0], name)


def test_bench_run_turns_the_shared_options_into_case_options(monkeypatch, tmp_path) -> None:
    from zap.cli.bench_run import case_options
    from zap.cli.main import build_parser

    parser = build_parser()
    results = tmp_path / "results.jsonl"
    assert case_options(parser.parse_args(["bench", "run", "S"]), results) == {}  # keys unchanged
    monkeypatch.setenv("ZAP_VLM", "heuristic")
    args = parser.parse_args(["bench", "run", "S", "--no-screws", "--vlm-timeout", "5",
                              "--cache-dir", "d"])
    assert case_options(args, results) == {"verifier": {"screws": False}, "vlm_timeout": 5.0,
                                           "verifier_cache_dir": "d"}
    live = parser.parse_args(["bench", "run", "S", "--vlm", "openai:m@http://127.0.0.1:9/v1"])
    assert case_options(live, results)["vlm_cache"] == str(tmp_path.resolve() / "vlm_cache.sqlite")
