"""The command line against hostile input: names that would fake output, failures of
--json commands, graphs that must not be overwritten, signals at the teach prompt, a Ray
address that does not answer."""

from __future__ import annotations

import json
import shutil
import signal
import subprocess
import sys
from pathlib import Path

import pytest
import yaml
from persistence_faults import content

from cip_bt.cli import EXIT_ERROR, EXIT_OK, main
from cip_bt.cli.existing import EXISTING, Output
from cip_bt.data import shipped_tree
from cip_bt.graph import TaskGraph
from cip_bt.graph.schema import document_sha256

ROOT = Path(__file__).resolve().parents[1]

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


# -- nothing overwritten without asking ----------------------------------------------


def saved_graph(folder: Path) -> dict[str, bytes]:
    return {p.name: p.read_bytes() for p in sorted(folder.iterdir())}


def test_dataset_import_refuses_a_folder_holding_a_graph_naming_the_option(tmp_path, capsys):
    target = tmp_path / "graph"
    shutil.copytree(BOX_SORTING, target)
    before = saved_graph(target)
    # refused before the file is read: it does not even exist
    args = ["dataset", "import", str(tmp_path / "none.h5"), "--out", str(target)]
    assert main(args) == EXIT_ERROR
    err = capsys.readouterr().err
    assert f"{target} holds a graph already, which cip-bt dataset import would replace" in err
    assert f"--existing revision writes to {target}.2 beside it" in err
    assert "--existing replace replaces it" in err and "continue" not in err
    assert saved_graph(target) == before


def test_dataset_import_writes_a_revision_beside_or_replaces_when_asked(tmp_path, capsys):
    pytest.importorskip("h5py")
    file = tmp_path / "box.h5"
    assert main(["dataset", "export", "box-sorting", str(file)]) == EXIT_OK
    target = tmp_path / "graph"
    shutil.copytree(BOX_SORTING, target)
    before = saved_graph(target)
    (tmp_path / "graph.2").mkdir()  # taken (by anything): the next number is used
    args = ["dataset", "import", str(file), "--out", str(target)]
    assert main([*args, "--existing", "revision"]) == EXIT_OK
    assert f"saved to {target}.3" in capsys.readouterr().out
    assert saved_graph(target) == before and (tmp_path / "graph.3" / "graph.yaml").exists()
    assert main([*args, "--existing", "replace"]) == EXIT_OK
    assert f"saved to {target}\n" in capsys.readouterr().out


def test_teach_refuses_an_output_holding_a_graph_before_anything_runs(tmp_path, capsys):
    shutil.copytree(BOX_SORTING, tmp_path / "graph")
    before = saved_graph(tmp_path / "graph")
    assert main(["teach", "--scene", "box-sorting", "--out", str(tmp_path)]) == EXIT_ERROR
    err = capsys.readouterr().err
    assert f"{tmp_path / 'graph'} holds a graph already, which cip-bt teach would replace" in err
    assert "--existing continue teaches it further" in err
    assert f"--existing revision writes to {tmp_path}.2 beside it" in err
    assert saved_graph(tmp_path / "graph") == before


def test_a_graph_saved_meanwhile_is_kept_and_the_session_goes_beside_it(tmp_path):
    notes = []
    output = Output(
        tmp_path / "out", graph=lambda out: out / "graph", existing="refuse",
        choices=EXISTING, command="teach", say=notes.append,
    )  # fmt: skip
    assert output.graph == tmp_path / "out" / "graph" and not output.continues
    shutil.copytree(BOX_SORTING, tmp_path / "out" / "graph")  # another process saved
    assert output.for_save() == tmp_path / "out.2" / "graph"
    assert notes == [
        f"{tmp_path / 'out' / 'graph'} holds a graph saved meanwhile; saving to "
        f"{tmp_path / 'out.2' / 'graph'} instead"
    ]
    assert output.for_save() == tmp_path / "out.2" / "graph"  # its own from now on


def teach(out: Path, *extra: str) -> subprocess.Popen:
    return subprocess.Popen(
        [sys.executable, "-m", "cip_bt.cli", "teach", "--scene", "box-sorting"]
        + ["--out", str(out), *extra],
        stdin=subprocess.PIPE,
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        cwd=ROOT,
        text=True,
    )


def until_prompt(process: subprocess.Popen) -> str:
    """Standard output up to the teach prompt."""
    seen = ""
    while not seen.endswith("[q]uit? "):
        char = process.stdout.read(1)
        assert char, f"no prompt; stderr: {process.stderr.read()}"
        seen += char
    return seen


@pytest.mark.slow
def test_teach_continues_a_saved_graph_when_asked(tmp_path):
    shutil.copytree(BOX_SORTING, tmp_path / "graph")
    shipped = content(TaskGraph.load(BOX_SORTING))
    process = teach(tmp_path, "--existing", "continue")
    out = until_prompt(process)
    assert f"Teaching box-sorting further, from {tmp_path / 'graph'}." in out
    assert "graph revision 4: " in out  # where it stands, as the session's log says
    rest, err = process.communicate("q\n", timeout=300)
    assert process.returncode == EXIT_OK, err
    assert f"saved to {tmp_path / 'graph'};" in rest
    assert content(TaskGraph.load(tmp_path / "graph")) == shipped


@pytest.mark.slow
@pytest.mark.skipif(not hasattr(signal, "SIGHUP"), reason="POSIX signals")
@pytest.mark.parametrize("signum", ["SIGTERM", "SIGHUP"])
def test_sigterm_and_sighup_at_the_teach_prompt_save_like_ctrl_c(tmp_path, signum):
    shutil.copytree(BOX_SORTING, tmp_path / "graph")
    process = teach(tmp_path, "--existing", "continue")
    until_prompt(process)
    process.send_signal(getattr(signal, signum))
    rest, err = process.communicate(timeout=300)
    assert process.returncode == EXIT_ERROR
    saving = f"terminated ({signum}); saving what was taught to {tmp_path / 'graph'}"
    assert saving in err and f"saved to {tmp_path / 'graph'};" in rest
    assert TaskGraph.load(tmp_path / "graph").revision == 4
