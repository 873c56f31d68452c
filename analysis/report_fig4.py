"""The pre-registered result of a finished Fig. 4 run, in the order of its analysis plan.

    python analysis/report_fig4.py results/variants/hexapod/10runs_100hz [--update-doc docs/results.md]
    python analysis/report_fig4.py results/fig4 --windows-only --marker fig4-windows-400hz \
        [--update-doc docs/results.md]

Prints what docs/results.md ("Fig. 4 decided: analysis plan") fixed before the data: the primary
and secondary one-sided Mann-Whitney tests with U, p and n, the ratio of means with its bootstrap
interval, how many hk runs exceed the best rl run, the plan's reading, then the mean speed of every
200-trial window with Student-t intervals and each run's mean. The numbers are the summary in
``hexapod.json`` (written by the run) and the CSV parts; nothing is recomputed differently here.
``--update-doc`` replaces the block between the ``fig4-result: begin`` / ``end`` markers (or
those of ``--marker``).

``--windows-only`` leaves out the first plan's tests and prints the wall time and the window table
only: for a run judged by the second plan (docs/results.md, "Fig. 4, the whole claim"), whose
tests are the claim table of ``fig4_claims.py``.
"""

from __future__ import annotations

import argparse
import json
from pathlib import Path

from _docblock import replace_block
from fig4_reports import fig4_result_lines

from hkrl_edu.experiments.reports import read_parts, run_arrays, window_table


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("out", type=Path, help="results folder of a finished hexapod run")
    ap.add_argument("--window", type=int, default=200, help="trials per table window")
    ap.add_argument("--update-doc", type=Path, default=None,
                    help="also replace the block between the MARKER's begin/end markers")
    ap.add_argument("--marker", default="fig4-result",
                    help="the name of the page's block markers (default: fig4-result)")
    ap.add_argument("--windows-only", action="store_true",
                    help="leave out the first plan's tests: wall time and window table only")
    args = ap.parse_args(argv)
    meta = json.loads((args.out / "hexapod.json").read_text())
    lines = [] if args.windows_only else fig4_result_lines(meta["summary"]) + [""]
    lines += [f"Wall time: {meta['wall_time_s'] / 3600:.2f} h ({meta['wall_time_s']:.0f} s, "
                  f"summed over sessions), {meta['workers']} workers.", ""]
    lines += window_table(run_arrays(read_parts(args.out)[0]), args.window)
    text = "\n".join(lines)
    print(text)
    if args.update_doc is not None:
        replace_block(args.update_doc, args.marker, text.strip())


if __name__ == "__main__":
    main()
