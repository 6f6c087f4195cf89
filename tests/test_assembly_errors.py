"""Bad input: one line on stderr naming the file and the fix, exit code 2, no traceback."""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

import pytest
import trimesh

from zap.cli.main import main


def cube(folder: Path, pid: str, z: float) -> None:
    box = trimesh.creation.box((0.1, 0.1, 0.1))
    box.apply_translation((0, 0, z))
    box.export(folder / f"{pid}.obj")


@pytest.fixture
def good(tmp_path: Path) -> Path:
    folder = tmp_path / "good"
    folder.mkdir()
    cube(folder, "0", 0.05)
    cube(folder, "1", 0.15)
    return folder


def run_cli(args: list[str], capsys: pytest.CaptureFixture) -> tuple[int, str]:
    code = main(args)
    err = capsys.readouterr().err
    return code, err


def assert_one_line_error(code: int, err: str, *needles: str) -> None:
    assert code == 2
    lines = [line for line in err.splitlines() if line.strip()]
    assert len(lines) == 1, err
    assert "Traceback" not in err
    for needle in needles:
        assert needle in lines[0], lines[0]


def test_missing_folder(tmp_path: Path, capsys) -> None:
    missing = tmp_path / "nope"
    code, err = run_cli(["validate", str(missing)], capsys)
    assert_one_line_error(code, err, str(missing), "no such folder")


def test_empty_folder(tmp_path: Path, capsys) -> None:
    (tmp_path / "empty").mkdir()
    code, err = run_cli(["info", str(tmp_path / "empty")], capsys)
    assert_one_line_error(code, err, "empty", "no part meshes", "add one")


def test_corrupt_mesh(good: Path, capsys) -> None:
    (good / "2.stl").write_bytes(b"solid x\n facet normal banana\n endsolid")
    code, err = run_cli(["validate", str(good)], capsys)
    assert_one_line_error(code, err, "2.stl", "re-export")


def test_unknown_extension_is_an_error_finding(good: Path, capsys) -> None:
    (good / "2.step").write_text("ISO-10303-21;")
    assert main(["validate", str(good)]) == 1
    out = capsys.readouterr().out
    assert "unknown-extension" in out and "2.step" in out and "convert it" in out


def test_unknown_extension_named_in_assembly_json(good: Path, capsys) -> None:
    (good / "part.step").write_text("ISO-10303-21;")
    (good / "assembly.json").write_text(json.dumps({"parts": {"2": {"file": "part.step"}}}))
    code, err = run_cli(["info", str(good)], capsys)
    assert_one_line_error(code, err, "assembly.json", "unknown extension")


def test_mesh_over_size_limit(good: Path, capsys) -> None:
    code, err = run_cli(["info", str(good), "--max-mesh-mb", "0.0001"], capsys)
    assert_one_line_error(code, err, "0.obj", "limit", "--max-mesh-mb")


def test_assembly_json_not_json(good: Path, capsys) -> None:
    (good / "assembly.json").write_text("{name: lamp,,}")
    code, err = run_cli(["validate", str(good)], capsys)
    assert_one_line_error(code, err, "assembly.json", "not valid JSON")


@pytest.mark.parametrize("name", ["../outside.obj", "/etc/passwd", "sub/../../x.obj"])
def test_assembly_json_names_files_outside(good: Path, capsys, name: str) -> None:
    (good / "assembly.json").write_text(json.dumps({"parts": {"0": {"file": name}}}))
    code, err = run_cli(["validate", str(good)], capsys)
    assert_one_line_error(code, err, "assembly.json", "outside the assembly folder")


def test_duplicate_ids_reported(good: Path, capsys) -> None:
    box = trimesh.creation.box((0.1, 0.1, 0.1))
    box.export(good / "1.stl")
    assert main(["validate", str(good)]) == 1
    out = capsys.readouterr().out
    assert "duplicate-id" in out and "'1'" in out


def test_findings_for_floating_and_degenerate_parts(good: Path, capsys) -> None:
    cube(good, "2", 0.9)  # far above: touches nothing
    flat = trimesh.Trimesh(vertices=[[0, 0, 0], [0.1, 0, 0], [0, 0.1, 0]], faces=[[0, 1, 2]])
    flat.export(good / "3.obj")
    assert main(["validate", str(good)]) == 1
    out = capsys.readouterr().out
    assert "ERROR   floating" in out and "part 2" in out
    assert "degenerate" in out and "part 3" in out


def test_deep_interpenetration_is_an_error_with_the_amount(tmp_path: Path, capsys) -> None:
    folder = tmp_path / "deep"
    folder.mkdir()
    cube(folder, "0", 0.05)
    cube(folder, "1", 0.13)  # 20 mm into part 0
    assert main(["validate", str(folder)]) == 1
    out = capsys.readouterr().out
    assert "interpenetration: parts 0 and 1 overlap 20.0" in out


@pytest.mark.slow
def test_console_script_prints_no_traceback(tmp_path: Path) -> None:
    proc = subprocess.run([sys.executable, "-m", "zap.cli.main", "info", str(tmp_path / "x")],
                          capture_output=True, text=True)
    assert proc.returncode == 2
    assert "Traceback" not in proc.stderr and proc.stderr.count("\n") == 1


@pytest.mark.slow
def test_output_piped_into_head_ends_quietly(good: Path) -> None:
    """`zap info --json DIR | head -1`: the reader leaves early; no BrokenPipe traceback."""
    proc = subprocess.Popen([sys.executable, "-m", "zap.cli.main", "info", "--json", str(good)],
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE)
    assert proc.stdout.read(1) == b"{"
    proc.stdout.close()  # what head does after its first line
    err = proc.stderr.read().decode()
    assert proc.wait() == 0 and "Traceback" not in err and "BrokenPipe" not in err


def test_nan_vertices_are_an_error_naming_the_file(good: Path, capsys) -> None:
    """Issue 12.9: trimesh's processing would drop them (and their faces) without a word."""
    text = (good / "1.obj").read_text().splitlines()
    first = next(i for i, line in enumerate(text) if line.startswith("v "))
    text[first] = "v nan 0.05 inf"
    (good / "1.obj").write_text("\n".join(text) + "\n")
    code, err = run_cli(["validate", str(good)], capsys)
    assert_one_line_error(code, err, "1.obj", "NaN/inf", "re-export")


def test_part_listed_without_a_mesh_is_a_warning(good: Path, capsys) -> None:
    """Issue 12.10: a part in assembly.json with no mesh file and no 'file' entry."""
    (good / "assembly.json").write_text(json.dumps({"parts": {"0": {"name": "base"},
                                                              "7": {"name": "bolt"}}}))
    assert main(["validate", str(good)]) == 0
    out = capsys.readouterr().out
    assert "WARNING missing-mesh: part '7' is listed in assembly.json but has no mesh" in out


def test_symlink_to_a_mesh_outside_the_folder_is_refused(good: Path, tmp_path: Path, capsys) -> None:
    """Issue 12.13: refused like a 'file: ../x' entry is."""
    outside = tmp_path / "elsewhere"
    outside.mkdir()
    cube(outside, "secret", 0.25)
    (good / "2.obj").symlink_to(outside / "secret.obj")
    code, err = run_cli(["info", str(good)], capsys)
    assert_one_line_error(code, err, "2.obj", "outside the assembly folder", "copy the mesh")
    inside = good / "sub"
    inside.mkdir()
    cube(inside, "x", 0.25)
    (good / "2.obj").unlink()
    (good / "2.obj").symlink_to(inside / "x.obj")  # a link that stays inside is fine
    assert main(["info", str(good), "--json"]) == 0
