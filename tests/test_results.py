"""The committed Fig. 2 results and the numbers quoted in docs/results.md agree."""

import json
from pathlib import Path

import numpy as np
import pytest

from hkrl_edu.experiments import PendulumConfig, load_csv, summarise_pendulum

ROOT = Path(__file__).resolve().parent.parent
RUN = ROOT / "results" / "pendulum"


@pytest.mark.skipif(not (RUN / "pendulum.csv").exists(), reason="no committed Fig. 2 run")
def test_fig2_summary_recomputes_from_csv_and_matches_docs():
    data = load_csv(RUN / "pendulum.csv")
    assert {c: a.shape for c, a in data.items()} == {"rl": (50, 400), "hk": (50, 400)}
    assert np.isfinite(data["rl"]).all() and np.isfinite(data["hk"]).all()
    meta = json.loads((RUN / "pendulum.json").read_text())
    cfg = PendulumConfig(**{k: (tuple(v) if isinstance(v, list) else v)
                            for k, v in meta["config"].items()})
    summary = summarise_pendulum(data, cfg)
    assert json.loads(json.dumps(summary)) == meta["summary"]
    doc = (ROOT / "docs" / "results.md").read_text()
    for c in ("rl", "hk"):
        for w in ("1-20", "181-200", "381-400"):
            cell = summary[c]["windows"][w]
            assert f"{cell['mean']:.2f} +- {cell['ci95']:.2f}" in doc, (c, w)
        t = summary[c]["trials_to_10_successes"]
        assert f"[{t['min']}-{t['max']}], {t['reached']}/50" in doc, c


HEX = ROOT / "results" / "hexapod"


@pytest.mark.skipif(not (HEX / "hexapod.csv").exists(), reason="no committed Fig. 4 run")
def test_fig4_summary_recomputes_from_csv_and_matches_docs():
    from hkrl_edu.experiments import summarise_hexapod

    data = load_csv(HEX / "hexapod.csv")
    assert {c: a.shape for c, a in data.items()} == {"rl": (3, 4000), "hk": (3, 4000)}
    assert np.isfinite(data["rl"]).all() and np.isfinite(data["hk"]).all()
    meta = json.loads((HEX / "hexapod.json").read_text())
    summary = summarise_hexapod(data)
    assert json.loads(json.dumps(summary)) == meta["summary"]
    doc = (ROOT / "docs" / "results.md").read_text()
    for c in ("rl", "hk"):
        for w in ("1-200", "1801-2000", "3801-4000"):
            cell = summary[c]["windows"][w]
            assert f"{cell['mean']:.4f} +- {cell['ci95']:.4f}" in doc, (c, w)
            runs = " / ".join(f"{v:.4f}" for v in cell["per_run"])
            assert runs in doc, (c, w)
