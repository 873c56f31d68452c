"""A hand-made results folder for the tests of the readers and reports of results folders."""

import json
import pickle


def results_folder(path, levels, trials=4, config=None, controller="rl"):
    """A results folder of one-run parts (row checkpoints of one row each) of ``controller``: run
    r's trials all have speed levels[r], and each CSV part has one row past its checkpoint.  A
    second call on the same path adds the other controller's parts."""
    parts = path / "parts"
    parts.mkdir(parents=True, exist_ok=True)
    c = controller
    for run, level in enumerate(levels):
        rows = "".join(f"{c},{run},{t},{level}\n" for t in range(1, trials + 1))
        text = "controller,experiment,trial,speed\n" + rows
        (parts / f"{c}_{run}.csv").write_text(text + f"{c},0,{trials + 1},99.0\n")  # past the checkpoint
        ck = {"rows": {run: {"progress": trials, "trial": trials, "learner": None,
                             "counts": None}}}
        (parts / f"{c}_{run}.ckpt").write_bytes(pickle.dumps(ck))
    if config is not None:
        (path / "hexapod.config.json").write_text(json.dumps(config))
    return path
