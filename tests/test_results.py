"""The committed Fig. 2 results and the numbers quoted in docs/results.md agree."""

import json
from pathlib import Path

import numpy as np
import pytest
from conftest import ROOT

from hkrl_edu.experiments import PendulumConfig, load_csv, summarise_pendulum

RUN = ROOT / "results" / "fig2"


def _committed(run: Path, task: str, shape: tuple):
    """A committed run's per-trial data (both controllers, all finite), metadata and results.md."""
    data = load_csv(run / f"{task}.csv")
    assert {c: a.shape for c, a in data.items()} == {"rl": shape, "hk": shape}
    assert np.isfinite(data["rl"]).all() and np.isfinite(data["hk"]).all()
    meta = json.loads((run / f"{task}.json").read_text())
    return data, meta, (ROOT / "docs" / "results.md").read_text()


@pytest.mark.skipif(not (RUN / "pendulum.csv").exists(), reason="no committed Fig. 2 run")
def test_fig2_summary_recomputes_from_csv_and_matches_docs():
    data, meta, doc = _committed(RUN, "pendulum", (50, 400))
    cfg = PendulumConfig.from_dict(meta["config"])
    summary = summarise_pendulum(data, cfg)
    assert json.loads(json.dumps(summary)) == meta["summary"]
    for c in ("rl", "hk"):
        for w in ("1-20", "181-200", "381-400"):
            cell = summary[c]["windows"][w]
            assert f"{cell['mean']:.2f} +- {cell['ci95']:.2f}" in doc, (c, w)
        t = summary[c]["trials_to_10_successes"]
        assert f"[{t['min']}-{t['max']}], {t['reached']}/50" in doc, c


HEX = ROOT / "results" / "variants" / "hexapod" / "3runs_200hz"


@pytest.mark.skipif(not (HEX / "hexapod.csv").exists(), reason="no committed Fig. 4 run")
def test_fig4_summary_recomputes_from_csv_and_matches_docs():
    from hkrl_edu.experiments import summarise_hexapod

    data, meta, doc = _committed(HEX, "hexapod", (3, 4000))
    summary = json.loads(json.dumps(summarise_hexapod(data)))
    for c in ("rl", "hk"):  # the 3-run set was summarised before the pre-registered test existed
        assert summary[c]["windows"] == meta["summary"][c]["windows"]
    for c in ("rl", "hk"):
        for w in ("1-200", "1801-2000", "3801-4000"):
            cell = summary[c]["windows"][w]
            assert f"{cell['mean']:.4f} +- {cell['ci95']:.4f}" in doc, (c, w)
            runs = " / ".join(f"{v:.4f}" for v in cell["per_run"])
            assert runs in doc, (c, w)


DECIDED = ROOT / "results" / "variants" / "hexapod" / "10runs_100hz"  # the first decisive run


@pytest.mark.skipif(not (DECIDED / "hexapod.csv").exists(), reason="the decisive run has not finished")
def test_fig4_decided_recomputes_from_csv_and_results_md_reports_the_plan():
    import importlib
    import sys

    from hkrl_edu.experiments import summarise_hexapod

    sys.path.insert(0, str(ROOT / "analysis"))  # the analysis scripts' library, as they import it
    fig4_result_lines = importlib.import_module("fig4_reports").fig4_result_lines

    data, meta, doc = _committed(DECIDED, "hexapod", (10, 4000))
    summary = json.loads(json.dumps(summarise_hexapod(data)))
    assert summary == meta["summary"]  # windows, and the pre-registered test with U, p and n
    for w in ("3801-4000", "1801-2000"):
        assert summary["hk"]["test"][w]["mann_whitney"]["n_hk"] == 10
    block = doc[doc.index("<!-- fig4-result: begin"):doc.index("<!-- fig4-result: end -->")]
    for line in fig4_result_lines(summary):
        assert line in block, line


CONVERGED = ROOT / "results" / "fig4"  # the decisive run at the converged step (second plan)


@pytest.mark.skipif(not (CONVERGED / "hexapod.csv").exists(),
                    reason="the decisive run at the converged step has not finished")
def test_fig4_converged_run_windows_in_results_md_are_what_its_csv_gives():
    from hkrl_edu.experiments import summarise_hexapod
    from hkrl_edu.experiments.reports import window_table

    data, meta, doc = _committed(CONVERGED, "hexapod", (10, 4000))
    assert json.loads(json.dumps(summarise_hexapod(data))) == meta["summary"]
    block = doc[doc.index("<!-- fig4-windows-400hz: begin"):doc.index("<!-- fig4-windows-400hz: end -->")]
    lines = window_table(data, 200)
    assert len(lines) == 2 + 20  # header, rule and the twenty 200-trial windows
    for line in lines:
        assert line in block, line
