"""Figure and table of a reproduction that is still running (or was interrupted).

    python benchmarks/report_partial.py results/variants/hexapod/3runs_200hz --fig docs/figures/fig4_partial.png

Reads the CSV parts (rows up to each job's last checkpoint only, so the numbers are the ones a
``--resume`` keeps), the occupancy counts in the checkpoints, and prints a markdown summary: trials
done per job, mean speed over 200-trial windows, and the occupancy entropy of the visited
(theta, omega) cells per axis.
"""

from __future__ import annotations

import argparse
from pathlib import Path

import numpy as np

from hkrl_edu.experiments import CONTROLLERS, checkpoint_rows, occupancy_entropy
from hkrl_edu.experiments.stats import t_interval
from hkrl_edu.plotting import plot_hexapod


def read_parts(out: Path):
    """Per controller and run: the values up to the last checkpoint, the occupancy counts, and the
    trials done per run (``controller_run``)."""
    data, counts, done = {}, {}, {}
    for ck_path in sorted((out / "parts").glob("*.ckpt")):
        controller = ck_path.stem.split("_", 1)[0]
        for run, row in checkpoint_rows(ck_path).items():
            data.setdefault(controller, {})[int(run)] = np.array(row["values"])
            counts.setdefault(controller, {})[int(run)] = row.get("counts")
            done[f"{controller}_{run}"] = len(row["values"])
    return data, counts, done


def interval_cell(per_run) -> str:
    """'mean +- t-interval (run 0 / run 1 / ...)' for two or more runs' means."""
    half = t_interval(per_run)
    return (f"{np.mean(per_run):.4f} " + (f"+- {half:.4f}" if half is not None else "(n/a)") + " ("
            + " / ".join(f"{v:.4f}" for v in per_run) + ")")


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
    if args.update_doc is not None:
        import contextlib
        import io

        buf = io.StringIO()
        with contextlib.redirect_stdout(buf):
            _report(args)
        text = buf.getvalue()
        print(text, end="")
        doc = args.update_doc.read_text()
        begin = doc.index("<!-- partial: begin")
        begin = doc.index("\n", begin) + 1
        end = doc.index("<!-- partial: end -->")
        table = "\n".join(ln for ln in text.splitlines() if not ln.startswith("wrote "))
        args.update_doc.write_text(doc[:begin] + "```text\n" + table.strip() + "\n```\n" + doc[end:])
        return
    _report(args)


def _report(args):
    data, counts, done = read_parts(args.out)
    print("trials done (to the last checkpoint): " + ", ".join(f"{k} {v}" for k, v in done.items()))
    T = max(len(v) for runs in data.values() for v in runs.values())
    w = args.window
    # each window: mean over the runs that have completed it (n runs in brackets)
    arrays, rows = {}, {}
    for c in CONTROLLERS:
        if c not in data:
            continue
        arr = np.full((len(data[c]), T), np.nan)
        for i, r in enumerate(sorted(data[c])):
            arr[i, :len(data[c][r])] = data[c][r]
        arrays[c] = arr
        for a in range(0, T - w + 1, w):
            per_run = np.array([row[a:a + w].mean() for row in arr if not np.isnan(row[a + w - 1])])
            n = len(per_run)
            if n == 0:
                cell = ""
            elif n == 1:
                cell = f"{per_run[0]:.4f} (1 run)"
            else:  # Student-t 95 % interval over the runs, then each run's mean
                cell = interval_cell(per_run)
            rows.setdefault(a, {})[c] = cell
    names = list(arrays)
    print("\n| trials | " + " | ".join(f"{c}: mean speed (m/s) +- 95% CI (each run)" for c in names)
          + " |")
    print("|---|" + "---|" * len(names))
    for a, cells in rows.items():
        print(f"| {a + 1}-{a + w} | " + " | ".join(cells.get(c, "") for c in names) + " |")
    print("\noccupancy entropy (bits, 225 cells per axis; max 7.81), mean over axes, per run:")
    for c, runs in counts.items():
        ents = [float(occupancy_entropy(v).mean()) for r, v in sorted(runs.items()) if v is not None]
        print(f"  {c}: " + ", ".join(f"{e:.2f}" for e in ents))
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
    if args.fig is not None and T > 0:
        plot_hexapod(arrays, args.fig, every=min(200, max(1, T // 10)), window=min(50, T))
        print(f"\nwrote {args.fig}")


if __name__ == "__main__":
    main()
