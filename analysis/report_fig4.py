"""The pre-registered result of a finished Fig. 4 run, in the order of its analysis plan.

    python analysis/report_fig4.py results/fig4 [--update-doc docs/results.md]

Prints what docs/results.md ("Fig. 4 decided: analysis plan") fixed before the data: the primary
and secondary one-sided Mann-Whitney tests with U, p and n, the ratio of means with its bootstrap
interval, how many hk runs exceed the best rl run, the plan's reading, then the mean speed of every
200-trial window with Student-t intervals and each run's mean. The numbers are the summary in
``hexapod.json`` (written by the run) and the CSV parts; nothing is recomputed differently here.
``--update-doc`` replaces the block between the ``fig4-result: begin`` / ``end`` markers.
"""

from __future__ import annotations

import argparse
import json
from pathlib import Path

from fig4_reports import fig4_result_lines

from hkrl_edu.experiments.reports import read_parts, run_arrays, window_table


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("out", type=Path, help="results folder of a finished hexapod run")
    ap.add_argument("--window", type=int, default=200, help="trials per table window")
    ap.add_argument("--update-doc", type=Path, default=None,
                    help="also replace the block between the 'fig4-result: begin/end' markers")
    args = ap.parse_args(argv)
    meta = json.loads((args.out / "hexapod.json").read_text())
    lines = fig4_result_lines(meta["summary"])
    lines += ["", f"Wall time: {meta['wall_time_s'] / 3600:.2f} h ({meta['wall_time_s']:.0f} s, "
                  f"summed over sessions), {meta['workers']} workers.", ""]
    lines += window_table(run_arrays(read_parts(args.out)[0]), args.window)
    text = "\n".join(lines)
    print(text)
    if args.update_doc is not None:
        doc = args.update_doc.read_text()
        begin = doc.index("\n", doc.index("<!-- fig4-result: begin")) + 1
        end = doc.index("<!-- fig4-result: end -->")
        args.update_doc.write_text(doc[:begin] + text.strip() + "\n" + doc[end:])


if __name__ == "__main__":
    main()
