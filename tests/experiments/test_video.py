"""The video of a learned behaviour : ``hkrl-edu video TASK --checkpoint PATH``.

Tiny runs (one trial of 0.5 s per controller) make the checkpoints; the videos are a fraction of
a second, so the whole module takes a few seconds.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
from PIL import Image

from hkrl_edu.cli import main
from hkrl_edu.experiments import checkpoint_rows
from hkrl_edu.experiments import video as vid
from hkrl_edu.render import caption, save_gif

ROOT = Path(__file__).resolve().parents[2]
EARLY_RUN = ROOT / "results/variants/hexapod/3runs_200hz/parts/hk_0.ckpt"


def _tiny_run(out: Path, task: str) -> Path:
    count = "--runs" if task == "hexapod" else "--experiments"
    assert main([task, count, "1", "--trials", "1", "--set", "trial_duration=0.5",
                 "--out", str(out), "--no-progress"]) == 0
    return out / "parts"


@pytest.fixture(scope="module")
def hexapod_parts(tmp_path_factory):
    return _tiny_run(tmp_path_factory.mktemp("hexapod"), "hexapod")


@pytest.fixture(scope="module")
def pendulum_parts(tmp_path_factory):
    return _tiny_run(tmp_path_factory.mktemp("pendulum"), "pendulum")


def _gif(path: Path) -> tuple[int, str]:
    with Image.open(path) as im:
        assert im.format == "GIF"
        return im.n_frames, im.info["comment"].decode()


# ------------------------------------------------------------------------------------------------
# the videos


@pytest.mark.parametrize("controller", ["rl", "hk"])
def test_hexapod_video_has_the_frames_and_names_the_policy(hexapod_parts, tmp_path, controller):
    ckpt = hexapod_parts / f"{controller}_0-0.ckpt"
    # 0.4 s at 50 Hz control = 20 steps; 25 frames/s = a frame every 2 steps: 1 + 20 // 2 frames
    small = {"render_width": 160, "render_height": 120}
    path = vid.hexapod_video(ckpt, tmp_path / "h.gif", seconds=0.4, fps=25, **small)
    frames, title = _gif(path)
    assert frames == 11
    assert f": {controller} run 0 at trial 1" in title
    assert "training command" in title and "learning off" in title and "m/s" in title
    path = vid.hexapod_video(ckpt, tmp_path / "a.gif", seconds=0.2, fps=25, policy="actor",
                             **small)
    frames, title = _gif(path)
    assert frames == 6 and "actor alone" in title and "sigma = 0" in title


@pytest.mark.parametrize("controller", ["rl", "hk"])
def test_pendulum_video_has_the_frames_and_names_the_policy(pendulum_parts, tmp_path, controller):
    ckpt = pendulum_parts / f"{controller}_0-0.ckpt"
    # 0.4 s at dt = 0.02 s = 20 samples, one frame every 2 at 25 frames/s
    for policy, words in (("training", "training command"), ("actor", "actor alone")):
        path = vid.pendulum_video(ckpt, tmp_path / f"{policy}.gif", seconds=0.4, policy=policy)
        frames, title = _gif(path)
        assert frames == 10
        assert f": {controller} experiment 0 at trial 1" in title and words in title


def test_the_command_line_writes_the_gif(hexapod_parts, pendulum_parts, tmp_path, capsys):
    out = tmp_path / "cli.gif"
    assert main(["video", "hexapod", "--checkpoint", str(hexapod_parts / "hk_0-0.ckpt"),
                 "--run", "0", "--policy", "actor", "--seconds", "0.1", "--out", str(out)]) == 0
    assert "actor alone" in _gif(out)[1] and f"wrote {out}" in capsys.readouterr().out
    assert main(["video", "pendulum", "--checkpoint", str(pendulum_parts / "rl_0-0.ckpt"),
                 "--experiment", "0", "--seconds", "0.1", "--out", str(out)]) == 0
    assert "training command" in _gif(out)[1]


def test_the_restored_learner_is_the_checkpoints_row(hexapod_parts):
    cfg, controller, rows = vid.load_checkpoint(hexapod_parts / "hk_0-0.ckpt", "hexapod")
    learner = vid._learner(cfg, controller, 0, rows[0])
    assert learner.batch == 1 and controller == "hk"
    np.testing.assert_array_equal(learner.ac.w_A[0], rows[0]["learner"]["ac"]["w_A"])
    np.testing.assert_array_equal(learner.hk.C[0], rows[0]["learner"]["hk"]["C"])
    # the actor alone is s(A(x)), the same command twice for the same observation
    act = vid.checkpoint_policy(learner, "actor")
    obs = np.zeros(24)
    np.testing.assert_array_equal(act(obs), act(obs))
    assert act(obs).shape == (12,) and np.all(np.abs(act(obs)) < 1)


@pytest.mark.skipif(not EARLY_RUN.exists(), reason="the committed 3-run set is not here")
def test_a_converted_early_checkpoint_plays(tmp_path):
    """results/variants/hexapod/3runs_200hz holds row checkpoints of one run each, converted from
    the earliest format (analysis/convert_row_checkpoints.py)."""
    path = vid.hexapod_video(EARLY_RUN, tmp_path / "old.gif", seconds=0.04, fps=25)
    frames, title = _gif(path)
    trials = checkpoint_rows(EARLY_RUN)[0]["trial"]
    assert frames == 2 and f"3runs_200hz: hk run 0 at trial {trials}" in title


# ------------------------------------------------------------------------------------------------
# bad arguments name the parameter


def test_a_missing_checkpoint_is_named(tmp_path):
    with pytest.raises(ValueError, match="checkpoint must be an existing file"):
        vid.hexapod_video(tmp_path / "parts" / "hk_0-0.ckpt", tmp_path / "x.gif")


def test_a_row_not_in_the_checkpoint_is_named(hexapod_parts, pendulum_parts, tmp_path):
    with pytest.raises(ValueError, match=r"run must be one of the checkpoint's \[0\].*got 3"):
        vid.hexapod_video(hexapod_parts / "hk_0-0.ckpt", tmp_path / "x.gif", run=3)
    with pytest.raises(ValueError, match=r"experiment must be one of the checkpoint's \[0\]"):
        vid.pendulum_video(pendulum_parts / "rl_0-0.ckpt", tmp_path / "x.gif", experiment=7)
    with pytest.raises(ValueError, match="policy must be one of"):
        vid.pendulum_video(pendulum_parts / "rl_0-0.ckpt", tmp_path / "x.gif", policy="greedy")


def test_a_checkpoint_of_the_other_task_is_named(pendulum_parts, tmp_path):
    with pytest.raises(ValueError, match="hexapod.config.json"):
        vid.hexapod_video(pendulum_parts / "rl_0-0.ckpt", tmp_path / "x.gif")


def test_the_command_line_names_the_bad_option(hexapod_parts, tmp_path, capsys):
    ckpt = str(hexapod_parts / "hk_0-0.ckpt")
    out = str(tmp_path / "x.gif")
    cases = [
        (["video", "hexapod", "--checkpoint", str(tmp_path / "none.ckpt"), "--out", out],
         "checkpoint must be an existing file"),
        (["video", "hexapod", "--checkpoint", ckpt, "--run", "5", "--out", out],
         "run must be one of"),
        (["video", "pendulum", "--run", "0", "--out", out], "--run applies to the hexapod"),
        (["video", "hexapod", "--policy", "actor", "--out", out], "--policy: only with"),
    ]
    for argv, message in cases:
        assert main(argv) == 2
        assert message in capsys.readouterr().err
    assert not Path(out).exists()


# ------------------------------------------------------------------------------------------------
# the GIF writer


def test_a_shared_palette_keeps_the_frames_and_the_comment(tmp_path):
    rng = np.random.default_rng(0)
    frames = [caption(rng.integers(0, 255, (40, 60, 3), dtype=np.uint8), ["frame", str(k)])
              for k in range(5)]
    path = save_gif(frames, tmp_path / "p.gif", fps=10, colours=8, comment="five frames")
    with Image.open(path) as im:
        assert im.n_frames == 5 and im.info["comment"] == b"five frames"
        assert im.info["duration"] == 100 and im.size == (60, 40)
    with pytest.raises(ValueError, match="colours"):
        save_gif(frames, tmp_path / "q.gif", colours=1)
    with pytest.raises(ValueError, match="one shape"):
        save_gif([frames[0], frames[0][:20]], tmp_path / "q.gif", colours=8)
