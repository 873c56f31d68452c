"""The command line loses nothing and locks no folder: a refused value is refused before the
results folder is touched, --force starts over (and says what it removed), --resume refuses the
other task's folder and says when it starts fresh."""

from __future__ import annotations

import hashlib
from pathlib import Path

import pytest

from hkrl_edu.cli import main

TINY = ["--experiments", "1", "--trials", "1", "--set", "trial_duration=0.5", "--no-progress"]


def _cli(argv, capsys) -> tuple[int, str]:
    try:
        rc = main(argv)
    except SystemExit as exc:  # argparse's own errors
        rc = exc.code
    return (0 if rc is None else rc), capsys.readouterr().err


def _tree(folder: Path) -> dict:
    return {p.relative_to(folder).as_posix(): hashlib.sha256(p.read_bytes()).hexdigest()
            for p in sorted(folder.rglob("*")) if p.is_file()}


def test_force_starts_over_whatever_the_folder_holds(tmp_path, capsys):
    out = tmp_path / "q"
    assert _cli(["pendulum", *TINY[:1], "2", *TINY[2:], "--out", str(out)], capsys)[0] == 0
    (out / "notes.txt").write_text("mine")
    rc, err = _cli(["pendulum", *TINY, "--set", "seed=1", "--out", str(out), "--force"], capsys)
    assert rc == 0, err
    assert "--force: removed pendulum.config.json, pendulum.csv, pendulum.json, pendulum.png, " \
           "parts/" in err
    assert (out / "pendulum.csv").read_text().count("\n") == 1 + 2  # header, rl and hk rows
    assert (out / "notes.txt").read_text() == "mine"  # not a result: left alone
    rc, err = _cli(["pendulum", *TINY, "--out", str(out), "--force"], capsys)  # again: fine
    assert rc == 0, err


@pytest.mark.parametrize(("setting", "culprit"), [
    ("physics_hz=7", "physics_hz"), ("physics_hz=75", "physics_hz"),
    ("physics_hz=10050", "physics_hz"), ("trial_duration=0.001", "trial_duration"),
    ("hk.mode=bad", "mode"), ("hk.model_input=q", "model_input"), ("ac.dt=5", "ac.dt"),
])
def test_a_refused_value_touches_no_folder(tmp_path, capsys, setting, culprit):
    out = tmp_path / "h"
    rc, err = _cli(["hexapod", "--runs", "1", "--trials", "1", "--set", setting, "--out",
                    str(out), "--no-progress"], capsys)
    assert rc == 2 and culprit in err, err
    assert not out.exists()
    # the corrected command then simply runs
    rc, err = _cli(["hexapod", "--runs", "1", "--trials", "1", "--set", "trial_duration=0.1",
                    "--out", str(out), "--no-progress"], capsys)
    assert rc == 0 and (out / "hexapod.csv").exists(), err


def test_resume_refuses_the_other_tasks_folder_and_changes_nothing(tmp_path, capsys):
    out = tmp_path / "p"
    assert _cli(["pendulum", *TINY, "--out", str(out)], capsys)[0] == 0
    before = _tree(out)
    rc, err = _cli(["hexapod", "--runs", "1", "--trials", "1", "--out", str(out), "--resume",
                    "--no-progress"], capsys)
    assert rc == 2 and "holds a pendulum run" in err, err
    assert _tree(out) == before


def test_resume_of_an_empty_or_missing_folder_says_it_starts_fresh(tmp_path, capsys):
    for out in (tmp_path / "missing", tmp_path / "empty"):
        if out.name == "empty":
            out.mkdir()
        rc, err = _cli(["pendulum", *TINY, "--out", str(out), "--resume"], capsys)
        assert rc == 0 and "holds no pendulum run to continue; starting a new one" in err, err
        assert (out / "pendulum.csv").exists()


def test_out_under_a_file_and_video_out_a_folder_are_refused_before_any_work(tmp_path, capsys):
    (tmp_path / "afile").write_text("x")
    rc, err = _cli(["pendulum", *TINY, "--out", str(tmp_path / "afile" / "run")], capsys)
    assert rc == 2 and "afile is a file" in err and "Traceback" not in err
    rc, err = _cli(["video", "hexapod", "--out", str(tmp_path)], capsys)
    assert rc == 2 and "is a folder" in err
    rc, err = _cli(["video", "hexapod", "--out", str(tmp_path / "afile" / "v.gif")], capsys)
    assert rc == 2 and "afile is a file" in err
    assert sorted(p.name for p in tmp_path.iterdir()) == ["afile"]


@pytest.mark.parametrize("damage", [b"", b"\x80\x04\x95", b"not a pickle at all"])
def test_a_broken_checkpoint_is_named_and_nothing_is_lost(tmp_path, capsys, damage):
    out = tmp_path / "p"
    args = ["pendulum", "--experiments", "1", "--trials", "2", "--set", "trial_duration=0.5",
            "--no-progress", "--out", str(out)]
    assert _cli(args[:4] + ["1"] + args[5:], capsys)[0] == 0  # 1 trial, then resume to 2
    (ckpt,) = (out / "parts").glob("rl_*.ckpt")
    ckpt.write_bytes(damage)
    before = _tree(out)
    rc, err = _cli(args + ["--resume"], capsys)
    assert rc == 2 and ckpt.name in err and "not a readable checkpoint" in err, err
    assert "Traceback" not in err and _tree(out) == before
    rc, err = _cli(["video", "pendulum", "--checkpoint", str(ckpt), "--out",
                    str(tmp_path / "v.gif")], capsys)
    assert rc == 2 and ckpt.name in err and not (tmp_path / "v.gif").exists()


def test_a_damaged_part_csv_is_named(tmp_path, capsys):
    out = tmp_path / "p"
    args = ["pendulum", *TINY, "--out", str(out)]
    assert _cli(args, capsys)[0] == 0
    (part,) = (out / "parts").glob("rl_*.csv")
    text = part.read_text().splitlines()
    for bad in (text[0] + "\n" + text[1].replace(text[1].split(",")[3], "abc") + "\n",
                b"\xff\xfe\x00garbage\n"):
        part.write_bytes(bad if isinstance(bad, bytes) else bad.encode())
        rc, err = _cli(args + ["--resume"], capsys)
        assert rc == 2 and part.name in err and "Traceback" not in err, err


def test_a_full_disk_is_one_line_and_leaves_no_tmp_file(tmp_path, capsys, monkeypatch):
    import errno

    from hkrl_edu.experiments import runner

    def full(fd):
        raise OSError(errno.ENOSPC, "No space left on device")

    monkeypatch.setattr(runner.os, "fsync", full)
    out = tmp_path / "p"
    rc, err = _cli(["pendulum", *TINY, "--out", str(out)], capsys)
    assert rc == 2 and "the disk is full" in err and "Traceback" not in err, err
    assert not list(out.rglob("*.tmp"))
