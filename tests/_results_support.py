"""A hand-made results folder for the tests of the readers and reports of results folders."""

import json
import pickle


def results_folder(path, levels, trials=4, config=None):
    """A results folder of one-run parts (row checkpoints of one row each): run r's trials all
    have speed levels[r], and each CSV part has one row past its checkpoint."""
    parts = path / "parts"
    parts.mkdir(parents=True)
    for run, level in enumerate(levels):
        rows = "".join(f"rl,{run},{t},{level}\n" for t in range(1, trials + 1))
        text = "controller,experiment,trial,speed\n" + rows
        (parts / f"rl_{run}.csv").write_text(text + "rl,0,5,99.0\n")  # a row after the checkpoint
        ck = {"rows": {run: {"progress": trials, "trial": trials, "learner": None,
                             "counts": None}}}
        (parts / f"rl_{run}.ckpt").write_bytes(pickle.dumps(ck))
    if config is not None:
        (path / "hexapod.config.json").write_text(json.dumps(config))
    return path
