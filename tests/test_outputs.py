"""Outputs are written atomically and as sets (issue 14 item 6): a reader never sees a mix of two
runs or a partly written file, and a failed or interrupted run leaves the previous one as it was."""

import json

import pytest

from constitutive.plotting import pyplot, save
from granular_rheology.outputs import MARKER, atomic_write_text, check_output_dir, output_set


def _entries(folder):
    return sorted(p.name for p in folder.iterdir())


def _write_run(out, tag, fail=None):
    with output_set(out, "test") as tmp:
        (tmp / "parameters.json").write_text(json.dumps({"run": tag}))
        if fail is not None:
            raise fail
        (tmp / "report.md").write_text(f"report of run {tag}")


def test_a_set_appears_whole_and_replaces_the_previous_one(tmp_path):
    out = tmp_path / "report"
    _write_run(out, 1)
    assert _entries(out) == sorted([MARKER, "parameters.json", "report.md"])
    _write_run(out, 2)
    assert json.loads((out / "parameters.json").read_text()) == {"run": 2}
    assert (out / "report.md").read_text() == "report of run 2"
    assert _entries(tmp_path) == ["report"]  # no temporary or old folder left
    assert json.loads((out / MARKER).read_text())["files"] == ["parameters.json", "report.md"]


@pytest.mark.parametrize("fail", [KeyboardInterrupt(), RuntimeError("plot failed")])
def test_an_interrupted_or_failed_run_leaves_the_previous_set(tmp_path, fail):
    out = tmp_path / "report"
    _write_run(out, 1)
    with pytest.raises(type(fail)):
        _write_run(out, 2, fail=fail)  # after its parameters.json was written
    assert json.loads((out / "parameters.json").read_text()) == {"run": 1}
    assert (out / "report.md").read_text() == "report of run 1"
    assert _entries(tmp_path) == ["report"]


def test_a_failed_first_run_leaves_nothing(tmp_path):
    with pytest.raises(RuntimeError):
        _write_run(tmp_path / "report", 1, fail=RuntimeError("x"))
    assert _entries(tmp_path) == []


def test_a_folder_of_the_users_own_files_is_never_replaced(tmp_path):
    mine = tmp_path / "mine"
    mine.mkdir()
    (mine / "notes.txt").write_text("keep me")
    with pytest.raises(ValueError, match="not empty"):
        _write_run(mine, 1)
    assert _entries(mine) == ["notes.txt"]
    (tmp_path / "empty").mkdir()
    _write_run(tmp_path / "empty", 1)  # an empty folder is fine


def test_output_path_that_is_a_file_is_an_os_error(tmp_path):
    blocker = tmp_path / "f"
    blocker.write_text("x")
    for path in (blocker, blocker / "sub"):
        with pytest.raises(NotADirectoryError, match="not a folder"):
            check_output_dir(path)
    assert blocker.read_text() == "x"


def test_atomic_write_leaves_the_old_file_on_failure_and_names_the_target(tmp_path):
    target = tmp_path / "a.csv"
    atomic_write_text(target, "old")
    atomic_write_text(target, "new")
    assert target.read_text() == "new" and _entries(tmp_path) == ["a.csv"]
    with pytest.raises(OSError, match="a.csv/x.csv"):
        atomic_write_text(target / "x.csv", "under a file")


def test_a_figure_is_saved_atomically(tmp_path, monkeypatch):
    target = tmp_path / "fig.png"
    fig, ax = pyplot().subplots()
    ax.plot([0, 1], [0, 1])
    save(fig, target)
    first = target.read_bytes()
    assert first[:8] == b"\x89PNG\r\n\x1a\n"

    fig, ax = pyplot().subplots()

    def broken(*args, **kwargs):
        raise RuntimeError("renderer failed half way")

    monkeypatch.setattr(fig, "savefig", broken)
    with pytest.raises(RuntimeError):
        save(fig, target)
    assert target.read_bytes() == first and _entries(tmp_path) == ["fig.png"]
    assert not pyplot().get_fignums()  # closed even on failure


def test_a_report_folder_of_an_earlier_version_is_replaced(tmp_path):
    old = tmp_path / "granular-rheology-report"
    old.mkdir()
    for name in ("report.md", "parameters.json", "fig1.png", "GranularRheology.fmu"):
        (old / name).write_text("old")
    _write_run(old, 1)
    assert (old / "report.md").read_text() == "report of run 1" and not (old / "fig1.png").exists()
    (tmp_path / "other").mkdir()
    (tmp_path / "other" / "report.md").write_text("mine")
    (tmp_path / "other" / "script.py").write_text("mine")
    with pytest.raises(ValueError, match="not empty"):
        _write_run(tmp_path / "other", 1)


def test_written_files_and_folders_have_ordinary_permissions(tmp_path):
    from constitutive.atomic import umask

    atomic_write_text(tmp_path / "a.txt", "x")
    _write_run(tmp_path / "set", 1)
    assert (tmp_path / "a.txt").stat().st_mode & 0o777 == 0o666 & ~umask()
    assert (tmp_path / "set").stat().st_mode & 0o777 == 0o777 & ~umask()
