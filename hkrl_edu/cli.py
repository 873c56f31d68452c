"""The ``hkrl-edu`` command line: ``hkrl-edu SUBCOMMAND --help`` documents each sub-command."""

from __future__ import annotations

import argparse
import os
import sys
from pathlib import Path

from hkrl_edu.experiments.fig2 import PendulumConfig
from hkrl_edu.experiments.fig4 import HexapodConfig


def _positive_int(text: str) -> int:
    try:
        v = int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected a whole number >= 1, got {text!r}") from None
    if v < 1:
        raise argparse.ArgumentTypeError(f"expected a whole number >= 1, got {v}")
    return v


def _nonneg_int(text: str) -> int:
    try:
        v = int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected a whole number >= 0, got {text!r}") from None
    if v < 0:
        raise argparse.ArgumentTypeError(f"expected a whole number >= 0, got {v}")
    return v


def _add_run_args(p: argparse.ArgumentParser, what: str, count_name: str, config,
                  out_default: str) -> None:
    """The run options; their defaults are read from ``config``'s presets (one source)."""
    paper, classroom = config.at_scale("paper"), config.at_scale("classroom")
    one = count_name[:-1]
    p.add_argument("--scale", choices=("paper", "classroom"), default="paper",
                   help=f"preset: paper ({getattr(paper, count_name)} {count_name} x "
                        f"{paper.trials} trials, the default) or classroom "
                        f"({getattr(classroom, count_name)} x {classroom.trials})")
    p.add_argument("--controller", choices=("rl", "hk", "both"), default="both",
                   help="rl: actor-critic with coloured-noise probe; hk: with the homeokinetic "
                        "probe (the paper's combined controller); both (default)")
    p.add_argument(f"--{count_name}", type=_positive_int, default=None,
                   help=f"independent {count_name} per controller (default: the scale's, "
                        f"{getattr(paper, count_name)} at the paper's)")
    p.add_argument("--trials", type=_positive_int, default=None,
                   help=f"trials per {one} (default: the scale's, {paper.trials} at the paper's)")
    p.add_argument("--seed", type=_nonneg_int, default=0, help="root seed (default 0)")
    p.add_argument("--workers", type=_positive_int, default=1,
                   help="worker processes; the results do not depend on it (default 1)")
    p.add_argument("--out", type=Path, default=Path(out_default),
                   help=f"results folder (default {out_default})")
    g = p.add_mutually_exclusive_group()
    g.add_argument("--resume", action="store_true",
                   help="continue an interrupted run in --out (same configuration)")
    g.add_argument("--force", action="store_true",
                   help="overwrite an existing results folder")
    p.add_argument("--no-progress", action="store_true", help="no progress bar")
    p.add_argument("--set", metavar="FIELD=VALUE", action="append", default=[],
                   help=f"override a field of the {what} configuration (repeatable), e.g. "
                        "--set trial_duration=10 --set hk.eps_C=0.05 (a learner's parameter: "
                        "ac.NAME, hk.NAME); --set help lists the fields with their defaults")


def _add_equations(sub) -> None:
    """``hkrl-edu equations``: the equation registry."""
    p = sub.add_parser("equations", help="list the equation registry (label, function, test, "
                                          "notebook section)",
                       description="Print the registry of the paper's equations.")
    p.add_argument("--markdown", action="store_true", help="as a markdown table")
    p.add_argument("--update-map", action="store_true",
                   help="developers: regenerate hkrl_edu/equation_map.json (the test and notebook "
                        "columns) from the source checkout's tests/ and notebooks/")


def _add_pendulum(sub) -> None:
    """``hkrl-edu pendulum``: Fig. 2."""
    p = sub.add_parser("pendulum", help="reproduce Fig. 2: pendulum swing-up, rl vs hk",
                       description="Reproduce the paper's Fig. 2 (pendulum swing-up). Writes "
                                   "OUT/pendulum.csv, OUT/pendulum.png and OUT/pendulum.json.")
    _add_run_args(p, "pendulum", "experiments", PendulumConfig, "runs/pendulum")


def _add_hexapod(sub) -> None:
    """``hkrl-edu hexapod``: Fig. 4."""
    p = sub.add_parser("hexapod", help="reproduce Fig. 4: hexapod walking, rl vs hk",
                       description="Reproduce the paper's Fig. 4 (hexapod walking). Writes "
                                   "OUT/hexapod.csv, OUT/hexapod.png and OUT/hexapod.json.")
    _add_run_args(p, "hexapod", "runs", HexapodConfig, "runs/hexapod")
    p.add_argument("--no-restart", action="store_true",
                   help="one continuous run: no resets between trials (beyond the paper)")


def _add_quickstart(sub) -> None:
    """``hkrl-edu quickstart``: both experiments at the classroom scale."""
    p = sub.add_parser("quickstart", help="a few-minute version of both experiments, with figures",
                       description="Run a classroom-scale version of Fig. 2 and Fig. 4 and write "
                                   "their figures to OUT.")
    p.add_argument("--out", type=Path, default=Path("runs/quickstart"), help="results folder")
    p.add_argument("--seed", type=_nonneg_int, default=0, help="root seed")
    p.add_argument("--workers", type=_positive_int, default=2, help="worker processes")
    g = p.add_mutually_exclusive_group()
    g.add_argument("--resume", action="store_true",
                   help="continue an interrupted quickstart in --out")
    g.add_argument("--force", action="store_true",
                   help="overwrite the results already in --out")
    p.add_argument("--no-progress", action="store_true", help="no progress bar")


def _add_video(sub) -> None:
    """``hkrl-edu video TASK``: a GIF of a checkpoint's behaviour, or the free / scripted motion."""
    p = sub.add_parser("video", help="render a GIF: the behaviour learned in a checkpoint, or the "
                                      "free pendulum / the scripted tripod gait",
                       description="Render an animation of one of the two tasks as a GIF. With "
                                   "--checkpoint RESULTS/parts/<controller>_<rows>.ckpt: the "
                                   "behaviour learned in that checkpoint (the run's own "
                                   "configuration, RESULTS/<task>.config.json, sets the physics), "
                                   "under the policy named in the GIF's title (--policy). Without "
                                   "it: pendulum, a free swing with no controller (zero torque) "
                                   "from a random start angle; hexapod, the scripted tripod gait "
                                   "at 1 Hz, not a learned policy.")
    p.add_argument("task", choices=("pendulum", "hexapod"),
                   help="pendulum or hexapod")
    p.add_argument("--out", type=Path, required=True, help="output .gif file")
    p.add_argument("--checkpoint", type=Path, default=None, metavar="PATH",
                   help="a job checkpoint RESULTS/parts/<controller>_<first>-<last>.ckpt (or an "
                        "older <controller>_<run>.ckpt): show what it learned")
    p.add_argument("--run", type=_nonneg_int, default=None,
                   help="hexapod: the run of the checkpoint to show (default: its first)")
    p.add_argument("--experiment", type=_nonneg_int, default=None,
                   help="pendulum: the experiment of the checkpoint to show (default: its first)")
    p.add_argument("--policy", choices=("training", "actor"), default=None,
                   help="with --checkpoint: training (the default) = the command as in training, "
                        "actor + sigma * probe (noise for rl, K(x) for hk), with learning off, "
                        "the policy whose speeds Fig. 2 and Fig. 4 report; actor = the actor "
                        "alone, sigma = 0")
    p.add_argument("--seconds", type=float, default=None,
                   help="simulated seconds (default 10; 5 for the scripted tripod gait)")
    p.add_argument("--seed", type=_nonneg_int, default=None,
                   help="seed of the start state (default: 0; with --checkpoint, the hexapod "
                        "starts as the run's next trial would and the pendulum hangs at rest)")


def _add_assignment(sub) -> None:
    """``hkrl-edu assignment make|grade``: course assignments."""
    p = sub.add_parser("assignment", help="make student notebooks or grade submissions",
                       description="Course assignments from the reference notebooks "
                                   "(docs/teaching.md).")
    asub = p.add_subparsers(dest="action", required=True, metavar="ACTION")
    pm = asub.add_parser("make", help="student notebooks: solutions stubbed, hidden cells removed")
    pm.add_argument("source", type=Path, help="folder of reference notebooks")
    pm.add_argument("--out", type=Path, required=True, help="output folder (not the source)")
    pg = asub.add_parser("grade", help="grade submitted notebooks or modules, equation by equation")
    pg.add_argument("submission", type=Path, nargs="*",
                    help=".ipynb notebooks or .py modules (none with --nbgrader)")
    pg.add_argument("--source", type=Path, default=None,
                    help="the reference notebooks (folder or file): runs their hidden tests and "
                         "expects every exercise they define")
    pg.add_argument("--gradebook", type=Path, default=None,
                    help="write a CSV with one row per student and one column per equation")
    pg.add_argument("--messages", type=Path, default=None,
                    help="write the messages here, one line each (default: next to --gradebook, "
                         "NAME_messages.csv)")
    pg.add_argument("--student", choices=("auto", "stem", "folder"), default="auto",
                    help="name students by file name (stem) or folder; auto: stem when all "
                         "submissions share one folder")
    pg.add_argument("--report", type=Path, default=None,
                    help="one submission's report as CSV or JSON")
    pg.add_argument("--timeout", type=float, default=120.0,
                    help="seconds allowed per call of a function and per cell (default 120)")
    pg.add_argument("--points", default=None,
                    help="points: 'dC=6,dC.hidden=2' or a JSON file (default 3 per check, 1 per "
                         "hidden tests)")
    pg.add_argument("--seed", type=_nonneg_int, default=None,
                    help="seed of the graded cases without a secret (default 2011, public)")
    pg.add_argument("--secret-file", type=Path, default=None,
                    help="file holding the course secret: every graded input (random cases, "
                         "edge cases, hidden tests) is drawn from it")
    pg.add_argument("--secret", default=None,
                    help="the course secret itself (prefer --secret-file: shell history)")
    pg.add_argument("--python-guards-only", action="store_true",
                    help="grade without bubblewrap, with Python-level guards only (a student can "
                         "undo them); recorded in the gradebook and the report")
    pg.add_argument("--nbgrader", type=Path, default=None, metavar="COURSE_DIR",
                    help="grade an nbgrader course's submitted/<student>/<assignment>/ and write "
                         "the scores into its gradebook (with --assignment)")
    pg.add_argument("--assignment", default=None,
                    help="the nbgrader assignment to grade (with --nbgrader)")


def build_parser() -> argparse.ArgumentParser:
    """The ``hkrl-edu`` parser: one function above adds each sub-command, in ``--help``'s order."""
    parser = argparse.ArgumentParser(
        prog="hkrl-edu",
        description="Homeokinetic Reinforcement Learning (Smith & Herrmann 2011), equation by "
                    "equation: experiments, figures and teaching material.")
    sub = parser.add_subparsers(dest="command", required=True, metavar="COMMAND")
    _add_equations(sub)
    _add_pendulum(sub)
    _add_hexapod(sub)
    _add_quickstart(sub)
    _add_video(sub)
    _add_assignment(sub)
    return parser


def _interrupt(signum, frame):
    raise KeyboardInterrupt(f"signal {signum}")


def _stop_on_signals() -> dict | None:
    """SIGTERM (``kill``) and SIGINT stop a run as Ctrl-C does: at once, keeping its checkpoints.

    A process started in the background by a non-interactive shell inherits SIGINT ignored, and
    Python's default SIGTERM ends it without cleanup; both are mapped to KeyboardInterrupt here.
    """
    import signal
    import threading

    if threading.current_thread() is not threading.main_thread():
        return None  # handlers can only be set from the main thread (e.g. tests in threads)
    old = {sig: signal.getsignal(sig) for sig in (signal.SIGTERM, signal.SIGINT)}
    signal.signal(signal.SIGTERM, _interrupt)
    signal.signal(signal.SIGINT, signal.default_int_handler)
    return old


def main(argv: list[str] | None = None) -> int:
    import signal

    parser = build_parser()
    args = parser.parse_args(argv)
    saved = _stop_on_signals() if args.command in _EXPERIMENTS else None
    try:
        return _main(args)
    finally:
        for sig, handler in (saved or {}).items():
            signal.signal(sig, handler)


def _main(args) -> int:
    try:
        return _dispatch(args) or 0
    except ValueError as exc:
        print(f"hkrl-edu {args.command}: error: {exc}", file=sys.stderr)
        return 2
    except BrokenPipeError:  # output piped into e.g. `head`, which closed early
        import os

        os.dup2(os.open(os.devnull, os.O_WRONLY), sys.stdout.fileno())
        return 0
    except OSError as exc:  # a folder under a file, no permission, a full disk: one line, no trace
        import errno

        what = exc.strerror or type(exc).__name__
        if exc.errno == errno.ENOSPC:
            what += " (the disk is full: free space, then continue with --resume)"
        where = f": {exc.filename}" if exc.filename else ""
        print(f"hkrl-edu {args.command}: error: {what}{where}", file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        print("\ninterrupted; continue with --resume", file=sys.stderr)
        return 130


def _dispatch(args) -> int | None:
    if args.command == "equations":
        from hkrl_edu import equations

        if args.update_map:
            print(f"wrote {equations.write_map()}")
            return 0
        print(equations.table(markdown=args.markdown))
        return 0
    if args.command in _EXPERIMENTS:
        return _EXPERIMENTS[args.command](args)
    if args.command == "video":
        return cli_video(args)
    if args.command == "assignment":
        from hkrl_edu.grading import cli_grade, cli_make

        _check_assignment_paths(args)
        return cli_make(args) if args.action == "make" else cli_grade(args)
    raise AssertionError(args.command)  # pragma: no cover


# ----------------------------------------------------------------------------------------------
# the experiment handlers
# ----------------------------------------------------------------------------------------------
def _controllers(arg: str) -> tuple:
    from hkrl_edu.agents import CONTROLLERS

    return CONTROLLERS if arg == "both" else (arg,)


def _config(cls, args, count_name: str, **extra):
    """The scale's preset, with the options given on the command line and --set on top."""
    from hkrl_edu.experiments import config_from_overrides, field_help

    if "help" in args.set:
        print(field_help(cls))
        raise SystemExit(0)
    base = cls.at_scale(args.scale).to_dict()
    base.update(seed=args.seed, controllers=_controllers(args.controller), **extra)
    for name in (count_name, "trials"):
        if getattr(args, name) is not None:
            base[name] = getattr(args, name)
    return config_from_overrides(cls, base, args.set)


def cli_pendulum(args) -> int:
    from hkrl_edu.experiments import PendulumConfig, run_pendulum

    cfg = _config(PendulumConfig, args, "experiments")
    summary = run_pendulum(cfg, args.out, workers=args.workers, resume=args.resume,
                           force=args.force, progress=not args.no_progress)
    _print_summary("pendulum", summary, "t_up (s)")
    print(f"wrote {args.out}/pendulum.csv, pendulum.png, pendulum.json")
    return 0


def _print_summary(task: str, summary: dict, unit: str) -> None:
    from hkrl_edu.experiments.stats import fmt_interval

    def trials(w: str) -> str:
        lo, _, hi = w.partition("-")
        return f"trial {lo}" if lo == hi else f"trials {w}"

    if task == "pendulum":
        print("t_up: the seconds of a trial the pendulum spends within 45 degrees of upright; "
              "a success is t_up > 10 s.")
    else:
        print("speed: the thorax's displacement over the last second, averaged over the trial "
              "(m/s).")
    print("Each value is the mean over runs of the trials' mean, +- the half-width of its "
          "Student-t 95 % interval (n/a for one run).")
    for c, res in summary.items():
        cells = ", ".join(f"{trials(w)}: {fmt_interval(v['mean'], v['ci95'])}"
                          for w, v in res["windows"].items())
        print(f"{task} {c}: mean {unit} {cells}")
        if "trials_to_10_successes" in res:
            t = res["trials_to_10_successes"]
            if t["reached"]:
                print(f"  trials to ten successes: median {t['median']} "
                      f"[{t['min']}-{t['max']}], {t['reached']}/{t['experiments']} reached")
            else:
                print(f"  trials to ten successes: median n/a, 0/{t['experiments']} reached")
        if "test" in res:
            for w, tst in res["test"].items():
                mw, ratio = tst["mann_whitney"], tst["ratio_of_means"]
                print(f"  {trials(w)}: Mann-Whitney hk > rl U = {mw['U']:.1f}, p = {mw['p']:.4f} "
                      f"(n = {mw['n_hk']} + {mw['n_rl']}); ratio of means {ratio['ratio']:.2f} "
                      f"[{ratio['ci95'][0]:.2f}, {ratio['ci95'][1]:.2f}]; "
                      f"{tst['hk_above_best_rl']}/{tst['n_hk']} hk runs above the best rl run")


def cli_hexapod(args) -> int:
    from hkrl_edu.experiments import HexapodConfig, run_hexapod

    cfg = _config(HexapodConfig, args, "runs", no_restart=args.no_restart)
    summary = run_hexapod(cfg, args.out, workers=args.workers, resume=args.resume,
                          force=args.force, progress=not args.no_progress)
    _print_summary("hexapod", summary, "speed (m/s)")
    print(f"wrote {args.out}/hexapod.csv, hexapod.png, hexapod.json")
    return 0


def _free_pendulum_gif(out, **kw):
    from hkrl_edu.pendulum import video

    return video(out, **kw)


def _tripod_gif(out, **kw):
    from hkrl_edu.experiments.video import HEXAPOD_GIF
    from hkrl_edu.hexapod import video

    return video(out, fps=HEXAPOD_GIF["fps"], colours=HEXAPOD_GIF["colours"], **kw)


def _learned_pendulum_gif(checkpoint, out, **kw):
    from hkrl_edu.experiments.video import pendulum_video

    return pendulum_video(checkpoint, out, **kw)


def _learned_hexapod_gif(checkpoint, out, **kw):
    from hkrl_edu.experiments.video import hexapod_video

    return hexapod_video(checkpoint, out, **kw)


#: ``hkrl-edu video TASK``, per task: the option that picks a checkpoint's row, the GIF without
#: --checkpoint (the free swing, the scripted tripod gait) and the GIF of a checkpoint's row.
_VIDEOS = {
    "pendulum": ("experiment", _free_pendulum_gif, _learned_pendulum_gif),
    "hexapod": ("run", _tripod_gif, _learned_hexapod_gif),
}


def _check_writable_file(option: str, path: Path) -> None:
    """Refuse, before any work, an output file that cannot be written: a folder, a path under a
    file, or a folder without write permission."""
    if path.is_dir():
        raise ValueError(f"{option} {path} is a folder; give a file name such as {path / 'out.gif'}")
    _check_writable_folder(option, path.parent if str(path.parent) else Path("."), shown=path)
    if path.exists() and not os.access(path, os.W_OK):
        raise ValueError(f"{option} {path} exists and is not writable")


def _check_writable_folder(option: str, path: Path, shown: Path | None = None) -> None:
    """Refuse an output folder under a file, or whose nearest existing folder is not writable;
    the message names ``shown`` (by default ``path``: a file's check passes its own name)."""
    shown = path if shown is None else shown
    for p in [path, *path.parents]:
        if p.exists():
            if not p.is_dir():
                raise ValueError(f"{option} {shown}: {p} is a file, not a folder")
            if not os.access(p, os.W_OK):
                raise ValueError(f"{option} {shown}: the folder {p} is not writable")
            return


def _check_assignment_paths(args) -> None:
    """Refuse, before any work, a ``--source`` that holds no notebook and an output (``make
    --out``, ``grade --gradebook/--messages/--report``) that cannot be written."""
    if args.action == "make":
        _check_writable_folder("--out", Path(args.out))
        return
    src = args.source
    if src is not None and not (src.is_dir() or (src.is_file() and src.suffix == ".ipynb")):
        what = "does not exist" if not src.exists() else "is not a notebook (.ipynb)"
        raise ValueError(f"--source {src} {what}: give the reference notebooks, a folder or one "
                         ".ipynb file")
    for option in ("gradebook", "messages", "report"):
        if getattr(args, option) is not None:
            _check_writable_file(f"--{option}", Path(getattr(args, option)))


def cli_video(args) -> int:
    """``hkrl-edu video``: a checkpoint's learned behaviour, or the free / scripted motion."""
    row, scripted, learned = _VIDEOS[args.task]
    for other, (other_row, _, _) in _VIDEOS.items():
        if other != args.task and getattr(args, other_row) is not None:
            raise ValueError(f"--{other_row} applies to the {other}, not to the {args.task} "
                             f"(use --{row})")
    kw = {} if args.seconds is None else {"seconds": args.seconds}
    _check_writable_file("--out", Path(args.out))
    if args.checkpoint is not None and not Path(args.checkpoint).is_file():
        raise ValueError(f"--checkpoint must be an existing file, got {args.checkpoint}")
    if args.checkpoint is None:
        given = [f"--{n}" for n in ("run", "experiment", "policy") if getattr(args, n) is not None]
        if given:
            raise ValueError(f"{', '.join(given)}: only with --checkpoint")
        path = scripted(args.out, seed=args.seed or 0, **kw)
    else:
        kw[row] = getattr(args, row)
        path = learned(args.checkpoint, args.out, policy=args.policy or "training", seed=args.seed,
                       **kw)
    from PIL import Image

    with Image.open(path) as gif:
        what = gif.info.get("comment", b"").decode().replace("\n", "; ")
        frames = gif.n_frames
    print(f"wrote {path} ({path.stat().st_size / 1e6:.2f} MB, {frames} frames)"
          + (f": {what}" if what else ""))
    return 0


def cli_quickstart(args) -> int:
    import time

    from hkrl_edu.experiments import (
        HexapodConfig,
        PendulumConfig,
        load_csv,
        run_hexapod,
        run_pendulum,
    )
    from hkrl_edu.experiments.stats import CLASSROOM_WINDOW

    out = Path(args.out)
    t0 = time.time()
    resume, force = getattr(args, "resume", False), getattr(args, "force", False)
    if out.exists() and any(out.iterdir()) and not (resume or force):
        raise ValueError(f"--out {out} already holds results; pass --resume to continue them or "
                         "--force to overwrite them")
    cfg = PendulumConfig.at_scale("classroom", seed=args.seed)
    print(f"Fig. 2 (classroom scale): pendulum swing-up, {cfg.experiments} experiments x "
          f"{cfg.trials} trials per controller")
    summary = run_pendulum(cfg, out / "pendulum", workers=args.workers, resume=resume,
                           force=force, progress=not args.no_progress)
    _print_summary("pendulum", summary, "t_up (s)")
    hcfg = HexapodConfig.at_scale("classroom", seed=args.seed)
    runs = f"{hcfg.runs} run{'' if hcfg.runs == 1 else 's'}"
    print(f"Fig. 4 (classroom scale): hexapod walking, {runs} x {hcfg.trials} trials of "
          f"{hcfg.trial_duration:g} s per controller")
    hsummary = run_hexapod(hcfg, out / "hexapod", workers=args.workers, resume=resume,
                           force=force, progress=not args.no_progress,
                           plot_window=CLASSROOM_WINDOW)
    _print_summary("hexapod", hsummary, "speed (m/s)")
    for line in _full_scale_lines(out, load_csv(out / "hexapod" / "hexapod.csv"), hcfg):
        print(line)
    print(f"quickstart done in {time.time() - t0:.0f} s; figures in {out}")
    return 0


def _full_scale_lines(out: Path, speeds: dict, cfg) -> list[str]:
    """What the quickstart says of its hexapod run (``speeds``, per trial, made with ``cfg``)
    against the committed full-scale Fig. 4 runs, from the data shipped with the package
    (:mod:`hkrl_edu.experiments.full_scale`), wrapped for the terminal."""
    import textwrap

    from hkrl_edu.experiments import full_scale

    data = full_scale.load()

    def wrap(text: str, indent: str = "  ") -> list[str]:
        return textwrap.wrap(text, 98, initial_indent=indent, subsequent_indent=indent)

    lines = wrap(full_scale.first_trials_note(speeds, cfg, data))
    lines += ["  The committed full-scale Fig. 4 runs (shipped with hkrl_edu, not recomputed):"]
    for paragraph in full_scale.report(data):
        lines += wrap(paragraph, "    ")
    lines += ["  Their figures:"]
    for line in full_scale.copy_figures(out, data):
        lines += textwrap.wrap(line, 98, initial_indent="    ", subsequent_indent="      ")
    return lines


_EXPERIMENTS = {"pendulum": cli_pendulum, "hexapod": cli_hexapod, "quickstart": cli_quickstart}


if __name__ == "__main__":  # pragma: no cover
    raise SystemExit(main())
