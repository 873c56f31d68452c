"""Figure and table of a reproduction that is still running (or was interrupted).

    python analysis/report_partial.py results/variants/hexapod/3runs_200hz --fig docs/figures/fig4_partial.png

Reads the CSV parts (rows up to each job's last checkpoint only, so the numbers are the ones a
``--resume`` keeps), the occupancy counts in the checkpoints, and prints a markdown summary: trials
done per job, mean speed over 200-trial windows, and the occupancy entropy of the visited
(theta, omega) cells per axis. The reading and the tables are
:mod:`hkrl_edu.experiments.reports`; this script parses its arguments and writes.
"""

from __future__ import annotations

import argparse
from pathlib import Path

from hkrl_edu.experiments.reports import partial_report, read_parts, run_arrays


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("out", type=Path, help="results folder of a hexapod run")
    ap.add_argument("--fig", type=Path, default=None, help="write the Fig. 4-style figure here")
    ap.add_argument("--window", type=int, default=200, help="trials per table window")
    ap.add_argument("--occupancy", type=Path, default=None,
                    help="write heat maps of the visited (theta, omega) cells per axis here "
                         "(one file per controller: NAME_rl.png, NAME_hk.png)")
    ap.add_argument("--update-doc", type=Path, default=None,
                    help="also replace the block between the 'partial: begin/end' markers here")
    args = ap.parse_args(argv)
    table = "\n".join(partial_report(args.out, args.window))
    print(table)
    if args.update_doc is not None:
        doc = args.update_doc.read_text()
        begin = doc.index("<!-- partial: begin")
        begin = doc.index("\n", begin) + 1
        end = doc.index("<!-- partial: end -->")
        args.update_doc.write_text(doc[:begin] + "```text\n" + table.strip() + "\n```\n"
                                   + doc[end:])
    if args.occupancy is None and args.fig is None:
        return
    data, counts, _ = read_parts(args.out)
    if args.occupancy is not None:
        from hkrl_edu.hexapod import AXIS_NAMES
        from hkrl_edu.nbplots import occupancy_map
        from hkrl_edu.plotting import save

        for c, runs in counts.items():
            total = sum(v for v in runs.values() if v is not None)
            fig = occupancy_map(total, axis_names=AXIS_NAMES,
                                title=f"{c}: visited (theta, omega) cells, log(1 + count), run 0"
                                      f"{'-' + str(max(runs)) if len(runs) > 1 else ''}")
            path = args.occupancy.with_name(f"{args.occupancy.stem}_{c}{args.occupancy.suffix}")
            save(fig, path)
            print(f"wrote {path}")
    arrays = run_arrays(data)
    T = max((a.shape[1] for a in arrays.values()), default=0)
    if args.fig is not None and T > 0:
        from hkrl_edu.plotting import plot_hexapod

        plot_hexapod(arrays, args.fig, every=min(200, max(1, T // 10)), window=min(50, T))
        print(f"\nwrote {args.fig}")


if __name__ == "__main__":
    main()
