"""The command line against hostile input: names that would fake output, failures of
--json commands, graphs that must not be overwritten, signals at the teach prompt, a Ray
address that does not answer."""

from __future__ import annotations

import json
import shutil
from pathlib import Path

import yaml

from cip_bt.cli import EXIT_ERROR, main
from cip_bt.data import shipped_tree
from cip_bt.graph.schema import document_sha256

BOX_SORTING = shipped_tree("box-sorting")
RUN = ["--scene", "box-sorting", "--condition", "wide-light"]


def renamed_copy(tmp_path: Path, name: str) -> Path:
    """The shipped box-sorting graph under another name, its checksum recomputed."""
    folder = tmp_path / "graph"
    shutil.copytree(BOX_SORTING, folder)
    doc = yaml.safe_load((folder / "graph.yaml").read_text(encoding="utf-8"))
    doc["name"] = name
    doc["sha256"] = document_sha256(doc)
    (folder / "graph.yaml").write_text(yaml.safe_dump(doc, sort_keys=False), encoding="utf-8")
    return folder


def test_a_name_that_would_fake_a_result_line_is_refused_on_one_printable_line(
    tmp_path, capsys
):
    fake = "box\x1b[2K\r== all done: success\nexit 0"
    folder = renamed_copy(tmp_path, fake)
    assert main(["run", str(folder), *RUN]) == EXIT_ERROR
    out, err = capsys.readouterr()
    assert out == ""
    (line,) = err.strip().splitlines()[-1:]
    assert line.startswith("cip-bt run: error: ") and "graph.yaml: name: " in line
    assert "\x1b" not in err and "\r" not in err and "\\x1b[2K\\r" in line


def test_a_failing_json_command_prints_a_json_error_with_the_exit_status(tmp_path, capsys):
    folder = renamed_copy(tmp_path, "bad\nname")
    assert main(["run", str(folder), *RUN, "--json"]) == EXIT_ERROR
    out, err = capsys.readouterr()
    (line,) = out.splitlines()
    error = json.loads(line)["error"]
    assert error["type"] == "GraphFileError" and "graph.yaml: name: " in error["message"]
    assert "cip-bt run: error:" in err  # the line for people, as without --json


def test_a_usage_error_of_a_json_command_is_a_json_error_too(capsys):
    try:
        main(["run", str(BOX_SORTING), "--json"])
    except SystemExit as done:
        assert done.code == EXIT_ERROR
    else:
        raise AssertionError("argparse should have refused the arguments")
    out, err = capsys.readouterr()
    error = json.loads(out)["error"]
    assert error == {
        "type": "UsageError",
        "message": "the following arguments are required: --scene, --condition",
    }
    assert "usage: cip-bt run" in err
