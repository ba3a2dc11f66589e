"""The --web options of cip-bt teach and run."""

from __future__ import annotations

import pytest

from cip_bt.cli import build_parser, main


@pytest.mark.parametrize("command", [["teach", "--scene", "box-sorting"],
                                     ["run", "box-sorting", "--scene", "box-sorting",
                                      "--condition", "wide-light"]])
def test_teach_and_run_take_the_web_options(command):
    args = build_parser().parse_args([*command, "--web", "--web-host", "0.0.0.0",
                                      "--web-port", "0", "--web-speed", "0"])
    assert args.web and args.web_host == "0.0.0.0" and args.web_port == 0
    assert args.web_speed == 0.0
    plain = build_parser().parse_args(command)
    assert not plain.web and plain.web_host == "127.0.0.1" and plain.web_speed == 1.0


def test_run_refuses_json_with_web(capsys):
    code = main(["run", "box-sorting", "--scene", "box-sorting", "--condition",
                 "wide-light", "--web", "--json"])
    assert code == 2 and "--json and --web" in capsys.readouterr().err
