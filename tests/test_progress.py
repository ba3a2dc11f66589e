"""Progress lines: elapsed time and the estimate of the time left."""

from __future__ import annotations

import math

import pytest

from cip_bt.progress import ProgressLines, eta, format_duration, format_progress


@pytest.mark.parametrize(
    ("seconds", "text"),
    [
        (0, "00:00:00"),
        (190, "00:03:10"),
        (1805.4, "00:30:05"),
        (101 * 3600 + 61, "101:01:01"),
        (math.nan, "--:--:--"),
        (-1.0, "--:--:--"),
    ],
)
def test_durations(seconds, text):
    assert format_duration(seconds) == text


def test_the_eta_is_the_time_left_at_the_average_pace():
    assert eta(12, 126, 190.0) == pytest.approx(190.0 / 12 * 114)
    assert eta(126, 126, 190.0) == 0.0
    assert math.isnan(eta(0, 126, 5.0))
    assert format_progress(12, 126, 190.0) == "[ 12/126] 00:03:10 elapsed, ETA 00:30:05"
    assert format_progress(0, 7, 0.0) == "[0/7] 00:00:00 elapsed, ETA --:--:--"


@pytest.mark.parametrize(("done", "total", "elapsed"), [(3, 2, 1.0), (-1, 2, 1.0), (1, 2, -1.0)])
def test_bad_counts_are_refused(done, total, elapsed):
    with pytest.raises(ValueError):
        format_progress(done, total, elapsed)


def test_counted_lines_get_elapsed_and_eta():
    now = [100.0]
    lines: list[str] = []
    progress = ProgressLines(lines.append, clock=lambda: now[0])
    now[0] = 130.0
    progress("[  3/10] user  0 reorientation    CIP: success (9 s)")
    now[0] = 160.0
    progress("writing the report")
    progress("[ 10/10] user  2 contact-sorting  UIP: failed (8 s)")
    assert lines == [
        "[ 3/10] 00:00:30 elapsed, ETA 00:01:10  user  0 reorientation    CIP: success (9 s)",
        "00:01:00 writing the report",
        "[10/10] 00:01:00 elapsed, ETA 00:00:00  user  2 contact-sorting  UIP: failed (8 s)",
    ]


def test_study_progress_goes_through_the_formatter(monkeypatch, capsys, tmp_path):
    import cip_bt.study
    from cip_bt.cli import main
    from cip_bt.study import Campaign

    class Result:
        campaign = Campaign(programs=[], backend="local", workers=2)

        def table(self):
            return "the table"

    def run_study(config, *, out, progress, backend):
        progress(f"[  1/{config.users * 6}] user  0 reorientation    CIP: success (3 s)")
        return Result()

    monkeypatch.setattr(cip_bt.study, "run_study", run_study)
    assert main(["study", "--users", "2", "--out", str(tmp_path)]) == 0
    first = capsys.readouterr().out.splitlines()[0]
    assert first.startswith("[ 1/12] 00:00:0") and ", ETA 00:00:" in first
    assert first.endswith("  user  0 reorientation    CIP: success (3 s)")
