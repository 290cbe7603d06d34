"""The process pool's progress: log lines, not a bar's carriage returns, where stderr is no terminal."""

import logging

from surrogate._pool import process_map


def test_progress_off_a_terminal_is_log_lines_not_a_bar(caplog, capsys):
    with caplog.at_level(logging.INFO, logger="surrogate._pool"):
        out = process_map(abs, list(range(-10, 10)), n_jobs=1, desc="folds", unit="fold", progress=True)
    assert out == [abs(x) for x in range(-10, 10)]
    lines = [r.getMessage() for r in caplog.records]
    assert len(lines) == 10 and lines[-1].startswith("folds: 20/20 folds (") and "about 0 s left" in lines[-1]
    assert "\r" not in capsys.readouterr().err


def test_no_progress_is_silent(caplog, capsys):
    with caplog.at_level(logging.INFO, logger="surrogate._pool"):
        process_map(abs, [1, 2, 3], n_jobs=1, desc="folds", progress=False)
    assert not caplog.records and not capsys.readouterr().err
