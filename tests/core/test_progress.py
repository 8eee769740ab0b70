"""Progress bars in a log file: one line per update, no carriage returns."""

from __future__ import annotations

from redax.core.progress import progress_bar


def test_a_bar_in_a_log_file_writes_lines(capsys):
    for _ in progress_bar(range(3), desc="sampling", mininterval=0, miniters=1):
        pass
    for _ in progress_bar(range(2), desc="game", mininterval=0, miniters=1):
        pass
    err = capsys.readouterr().err
    assert "\r" not in err
    lines = err.splitlines()
    assert any(line.startswith("sampling") for line in lines)
    assert any(line.startswith("game") for line in lines)
    assert all(line.startswith(("sampling", "game")) for line in lines)
