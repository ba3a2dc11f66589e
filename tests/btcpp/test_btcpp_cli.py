"""``cip-bt export``: the compiled tree as BehaviorTree.CPP XML from the command line."""

from __future__ import annotations

from cip_bt.btcpp import to_xml
from cip_bt.cli import main


def test_cli_export(box_graph, tmp_path, capsys):
    out = tmp_path / "box.xml"
    assert main(["export", "box-sorting", "--btcpp", str(out)]) == 0
    assert out.read_text(encoding="utf-8") == to_xml(box_graph)
    assert str(out) in capsys.readouterr().out


def test_cli_export_names_a_missing_graph(tmp_path, capsys):
    assert main(["export", str(tmp_path / "nothing"), "--btcpp", str(tmp_path / "x.xml")]) == 2
    assert "no graph folder" in capsys.readouterr().err
    assert not (tmp_path / "x.xml").exists()
