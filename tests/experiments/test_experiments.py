"""The learners (agents.py) and the experiment protocol (experiments.py, the CLI)."""

import json
import sys
import types
from pathlib import Path

import numpy as np
import pytest

from hkrl_edu import equations
from hkrl_edu.actor_critic import ActorCriticParams
from hkrl_edu.cli import main
from hkrl_edu.experiments import (
    HexapodConfig,
    PendulumConfig,
    hexapod_job,
    load_csv,
    occupancy_entropy,
    pendulum_job,
    prepare_out,
    run_hexapod,
    run_pendulum,
)
from hkrl_edu.experiments.runner import _check_resume_config
from hkrl_edu.hk_params import HomeokineticParams

TINY = dict(experiments=3, trials=4, batch_size=2, trial_duration=2.0, checkpoint_steps=50)


def _tiny(**kw):
    return PendulumConfig(**{**TINY, **kw})


# --- the learners call the registered equations -----------------------------------------------
@pytest.fixture
def traced(monkeypatch):
    """Replace every registered equation function, wherever the package holds it, by a recorder."""
    called = set()
    for label, eq in equations.EQUATIONS.items():
        def wrapper(*a, _f=eq.func, _l=label, **k):
            called.add(_l)
            return _f(*a, **k)
        for name, mod in list(sys.modules.items()):
            if name.startswith("hkrl_edu") and isinstance(mod, types.ModuleType):
                for attr, val in list(vars(mod).items()):
                    if val is eq.func:
                        monkeypatch.setattr(mod, attr, wrapper)
    return called


@pytest.mark.parametrize("controller, expected", [
    ("rl", {"1", "2", "3", "11", "12", "sigma", "noise"}),
    # Eq. (5) is Eq. (1) with the probe n = K(x): the learner makes both commands with Eq. (1)
    ("hk", {"1", "2", "3", "11", "12", "sigma", "6", "7", "9", "dC", "dC0", "dD"}),
])
def test_learners_compose_the_registered_equations(traced, controller, expected):
    cfg = PendulumConfig()
    learner = cfg.learner(controller, 3)
    obs = np.array([[3.0, 0.0], [-2.5, 0.5], [1.0, -1.0]])
    learner.start_trial()
    u = learner.step(obs, np.zeros(3), learn=False)
    for k in range(5):
        obs = obs + 0.05 * np.c_[np.ones(3), -u]
        u = learner.step(obs, np.cos(obs[:, 0]))
    assert expected <= traced, f"not called: {expected - traced}"
    if controller == "rl":
        assert "dC" not in traced and "6" not in traced
    else:
        assert "noise" not in traced


def test_hk_learner_probe_changes_c_and_actor_learns():
    cfg = PendulumConfig()
    learner = cfg.learner("hk", 2)
    obs = np.array([[3.0, 0.0], [-2.0, 1.0]])
    learner.start_trial()
    C0 = learner.hk.C.copy()
    u = learner.step(obs, np.zeros(2), learn=False)
    for k in range(50):
        obs = obs + 0.02 * np.c_[obs[:, 1], 5 * u - 9.8 * np.sin(obs[:, 0])]
        u = learner.step(obs, np.cos(obs[:, 0]))
    assert not np.allclose(learner.hk.C, C0)
    assert np.any(learner.ac.w_A != 0) and np.any(learner.ac.w_V != 0)


# --- the pendulum runner ----------------------------------------------------------------------
def test_pendulum_run_files_and_workers_do_not_change_results(tmp_path):
    cfg = _tiny()
    s1 = run_pendulum(cfg, tmp_path / "w1", workers=1, progress=False)
    run_pendulum(cfg, tmp_path / "w2", workers=2, progress=False)
    csv1 = (tmp_path / "w1" / "pendulum.csv").read_text()
    assert csv1 == (tmp_path / "w2" / "pendulum.csv").read_text()
    lines = csv1.strip().splitlines()
    assert lines[0] == "controller,experiment,trial,t_up"
    assert len(lines) == 1 + 2 * 3 * 4
    rows = [ln.split(",") for ln in lines[1:]]
    assert {r[0] for r in rows} == {"rl", "hk"}
    assert all(0.0 <= float(r[3]) <= 2.0 for r in rows)
    assert (tmp_path / "w1" / "pendulum.png").stat().st_size > 1000
    meta = json.loads((tmp_path / "w1" / "pendulum.json").read_text())
    assert meta["config"]["trials"] == 4 and meta["seed"] == 0 and meta["wall_time_s"] > 0
    assert set(s1) == {"rl", "hk"}


def test_pendulum_same_seed_same_numbers_other_seed_differs(tmp_path):
    cfg = _tiny(controllers=("rl",))
    run_pendulum(cfg, tmp_path / "a", progress=False)
    run_pendulum(cfg, tmp_path / "b", progress=False)
    run_pendulum(_tiny(controllers=("rl",), seed=1), tmp_path / "c", progress=False)
    a = (tmp_path / "a" / "pendulum.csv").read_text()
    assert a == (tmp_path / "b" / "pendulum.csv").read_text()
    assert a != (tmp_path / "c" / "pendulum.csv").read_text()


@pytest.mark.parametrize("controller", ["rl", "hk"])
def test_pendulum_resume_equals_uninterrupted(tmp_path, controller):
    cfg = _tiny(controllers=(controller,), experiments=2, batch_size=2)
    full = tmp_path / "full"
    run_pendulum(cfg, full, progress=False)
    part = tmp_path / "part"
    prepare_out(part, False, False, "pendulum")
    with pytest.raises(KeyboardInterrupt):
        pendulum_job(cfg, controller, 0, 2, str(part), False, stop_after_steps=150)
    # a row or two written after the checkpoint are dropped on resume; the run goes on from there
    with open(part / "parts" / f"{controller}_0-1.csv", "a") as fh:
        fh.write(f"{controller},0,99,1.23\n")
    run_pendulum(cfg, part, resume=True, progress=False)
    assert (part / "pendulum.csv").read_text() == (full / "pendulum.csv").read_text()


def test_existing_results_are_not_overwritten(tmp_path):
    cfg = _tiny(controllers=("rl",), experiments=1, trials=1)
    run_pendulum(cfg, tmp_path / "r", progress=False)
    with pytest.raises(ValueError, match="--resume"):
        run_pendulum(cfg, tmp_path / "r", progress=False)
    with pytest.raises(ValueError, match=r"configuration differs.*\['seed'\]"):
        run_pendulum(_tiny(controllers=("rl",), experiments=1, trials=1, seed=1), tmp_path / "r",
                     resume=True, progress=False)
    run_pendulum(cfg, tmp_path / "r", force=True, progress=False)
    (tmp_path / "file").write_text("x")
    with pytest.raises(ValueError, match="is a file"):
        run_pendulum(cfg, tmp_path / "file", progress=False)


def test_config_rejects_bad_values():
    for kw, name in [({"experiments": 0}, "experiments"), ({"trials": -1}, "trials"),
                     ({"controllers": ("xx",)}, "controllers"), ({"trial_duration": 0.0}, "trial_duration"),
                     ({"batch_size": 0}, "batch_size")]:
        with pytest.raises(ValueError, match=name):
            PendulumConfig(**kw)
    with pytest.raises(ValueError, match="runs"):
        HexapodConfig(runs=0)
    with pytest.raises(ValueError, match="hk must be a HomeokineticParams"):
        PendulumConfig(hk={"eps_C": 0.1})
    with pytest.raises(ValueError, match="ac.dt must be 1 / "):
        HexapodConfig(ac=ActorCriticParams(dt=0.03))


# --- the CLI ----------------------------------------------------------------------------------
def test_cli_pendulum_small_run(tmp_path, capsys):
    out = tmp_path / "cli"
    rc = main(["pendulum", "--experiments", "2", "--trials", "3", "--out", str(out),
               "--no-progress", "--set", "trial_duration=1.0", "--workers", "2"])
    assert rc == 0
    assert len((out / "pendulum.csv").read_text().strip().splitlines()) == 1 + 2 * 2 * 3
    assert "trials to ten successes" in capsys.readouterr().out
    # the same folder again without --resume or --force is refused with a clear message
    assert main(["pendulum", "--experiments", "2", "--trials", "3", "--out", str(out),
                 "--no-progress", "--set", "trial_duration=1.0"]) == 2
    assert "--resume" in capsys.readouterr().err


@pytest.mark.parametrize("argv, message", [
    (["pendulum", "--controller", "xx"], "invalid choice"),
    (["pendulum", "--experiments", "0"], ">= 1"),
    (["hexapod", "--trials", "-3"], ">= 1"),
])
def test_cli_rejects_bad_arguments(argv, message, capsys):
    with pytest.raises(SystemExit) as exc:
        main(argv)
    assert exc.value.code == 2
    assert message in capsys.readouterr().err


def test_cli_set_rejects_unknown_field(tmp_path, capsys):
    rc = main(["pendulum", "--out", str(tmp_path / "x"), "--set", "nonsense=1"])
    assert rc == 2 and "unknown field" in capsys.readouterr().err


def test_cli_equations_lists_registry(capsys):
    assert main(["equations"]) == 0
    out = capsys.readouterr().out
    for label in ("1", "2", "3", "4", "11", "12", "s", "sigma", "noise"):
        assert f"\n{label} " in "\n" + out
    assert "hkrl_edu.actor_critic.actor_update" in out


# --- the hexapod runner -----------------------------------------------------------------------
HEX_TINY = dict(runs=1, trials=3, trial_duration=1.0, checkpoint_trials=1)


def test_hexapod_run_resume_and_workers(tmp_path):
    cfg = HexapodConfig(**HEX_TINY)
    run_hexapod(cfg, tmp_path / "w1", workers=1, progress=False)
    run_hexapod(cfg, tmp_path / "w2", workers=2, progress=False)
    a = (tmp_path / "w1" / "hexapod.csv").read_text()
    assert a == (tmp_path / "w2" / "hexapod.csv").read_text()
    lines = a.strip().splitlines()
    assert lines[0] == "controller,run,trial,mean_speed" and len(lines) == 1 + 2 * 3
    assert all(0 <= float(ln.split(",")[3]) < 2.0 for ln in lines[1:])
    assert (tmp_path / "w1" / "hexapod.png").exists()
    meta = json.loads((tmp_path / "w1" / "hexapod.json").read_text())
    assert set(meta["occupancy_entropy_bits"]) == {"rl", "hk"}
    # resume after an interruption at a trial boundary gives the same CSV
    part = tmp_path / "part"
    prepare_out(part, False, False, "hexapod")
    for controller, stop in (("hk", 1), ("rl", 2)):
        with pytest.raises(KeyboardInterrupt):
            hexapod_job(cfg, controller, 0, 1, str(part), False, stop_after_trials=stop)
    run_hexapod(cfg, part, resume=True, progress=False)
    assert (part / "hexapod.csv").read_text() == a


def test_occupancy_entropy_known_values():
    assert occupancy_entropy([1, 1, 1, 1]) == pytest.approx(2.0)
    assert occupancy_entropy([5, 0, 0, 0]) == pytest.approx(0.0)
    np.testing.assert_allclose(occupancy_entropy([[1, 1], [2, 0]]), [1.0, 0.0])


def test_load_csv_shapes(tmp_path):
    p = tmp_path / "x.csv"
    p.write_text("controller,experiment,trial,t_up\nrl,0,1,1.0\nrl,0,2,2.0\nrl,1,1,3.0\nrl,1,2,4.0\n")
    d = load_csv(p)
    np.testing.assert_array_equal(d["rl"], [[1.0, 2.0], [3.0, 4.0]])


# --- executors: a Dask local cluster gives the same CSV as local processes ----------------------
@pytest.mark.parametrize("task", ["pendulum", "hexapod"])
def test_dask_local_cluster_executor_gives_same_csv(tmp_path, task):
    distributed = pytest.importorskip("distributed")
    if task == "pendulum":
        run, cfg = run_pendulum, _tiny(experiments=3, trials=3)
    else:
        run, cfg = run_hexapod, HexapodConfig(**{**HEX_TINY, "trials": 2})
    run(cfg, tmp_path / "local", workers=2, progress=False)
    with distributed.LocalCluster(n_workers=2, threads_per_worker=1, processes=True,
                                  dashboard_address=None) as cluster, \
            distributed.Client(cluster) as client:
        run(cfg, tmp_path / "dask", executor=client.get_executor(), progress=False)
    assert ((tmp_path / "dask" / f"{task}.csv").read_text()
            == (tmp_path / "local" / f"{task}.csv").read_text())


# --- learning sanity ----------------------------------------------------------------------------
def test_rl_learns_the_swing_up_at_classroom_scale(tmp_path):
    """Seeded: the noise-probed learner's t_up over trials 41-50 clearly exceeds trials 1-10."""
    cfg = PendulumConfig(experiments=3, trials=50, batch_size=3, controllers=("rl",))
    run_pendulum(cfg, tmp_path / "r", progress=False)
    t_up = load_csv(tmp_path / "r" / "pendulum.csv")["rl"]
    early, late = t_up[:, :10].mean(), t_up[:, 40:].mean()
    assert late > early + 5.0, (early, late)


@pytest.mark.slow
def test_both_learners_at_classroom_scale(tmp_path):
    """10 experiments x 100 trials: rl's trials 81-100 far above its first 20; hk stays finite and
    below rl (the paper's ordering)."""
    cfg = PendulumConfig(experiments=10, trials=100, batch_size=10)
    run_pendulum(cfg, tmp_path / "r", workers=2, progress=False)
    d = load_csv(tmp_path / "r" / "pendulum.csv")
    assert d["rl"][:, 80:].mean() > d["rl"][:, :20].mean() + 8.0
    assert np.isfinite(d["hk"]).all() and d["hk"][:, 80:].mean() < d["rl"][:, 80:].mean()


def test_resume_accepts_a_field_added_later_at_its_default(tmp_path):
    """A run started before a config field existed resumes when that field keeps its default."""
    old = PendulumConfig().to_dict()
    del old["hk"]["timing"]
    (tmp_path / "pendulum.config.json").write_text(json.dumps(old, sort_keys=True))
    _check_resume_config(tmp_path, "pendulum", PendulumConfig())
    with pytest.raises(ValueError, match="hk.timing"):
        _check_resume_config(tmp_path, "pendulum", PendulumConfig(hk=HomeokineticParams(timing="paper", eps_C=0.01)))
    with pytest.raises(ValueError, match="hk.eps_C"):
        _check_resume_config(tmp_path, "pendulum", PendulumConfig(hk=HomeokineticParams(eps_C=0.5)))


def test_resume_reads_the_flat_keys_of_earlier_folders(tmp_path):
    """A folder's flat config (before ac and hk were nested) is the same configuration: each flat
    key maps to its nested field (control_hz to ac.dt; robust lambda_R = 1e-3 to None)."""
    from hkrl_edu.experiments.config import FLAT_KEYS

    flat = {"V0": 0.0, "V1": 0.3, "batch_size": 5, "c_init": 1.0, "checkpoint_trials": 5,
            "control_hz": 50, "controllers": ["rl", "hk"], "eps_C": 0.1, "eps_D": 0.1,
            "eta_A": 5.0, "eta_C": 1.0 / 12, "hk_mode": "robust", "hk_sensor_noise": 0.05,
            "hk_timing": "lpz", "kappa": None, "knee_c": 0.02, "lambda_R": 0.001,
            "model_input": "y", "n_grid": 15, "no_restart": False, "omega_max": 1.25 * np.pi,
            "physics_hz": 200, "runs": 10, "seed": 0, "sigma0": 0.5, "tau": 1.0, "tau_n": 0.1,
            "trial_duration": 20.0, "trials": 300, "width_factor": 1.0}
    assert HexapodConfig.from_dict(flat) == HexapodConfig(runs=10, trials=300, physics_hz=200)
    assert HexapodConfig.from_dict({**flat, "hk_mode": "exact"}).hk.lambda_R is None
    assert HexapodConfig.from_dict({**flat, "lambda_R": 0.002}).hk.lambda_R == 0.002
    assert HexapodConfig.from_dict({**flat, "control_hz": 100}).ac.dt == 0.01
    assert set(FLAT_KEYS.values()) <= {f"{k}.{f}" for k in ("ac", "hk")
                                       for f in HexapodConfig().to_dict()[k]}
    (tmp_path / "hexapod.config.json").write_text(json.dumps(flat))
    cfg = HexapodConfig(runs=10, trials=300, physics_hz=200)
    _check_resume_config(tmp_path, "hexapod", cfg)  # the same run
    with pytest.raises(ValueError, match="physics_hz"):
        _check_resume_config(tmp_path, "hexapod", HexapodConfig(runs=10, trials=300))
    with pytest.raises(ValueError, match="trials"):  # fewer trials than the run has: refused
        _check_resume_config(tmp_path, "hexapod", HexapodConfig(runs=10, trials=200, physics_hz=200))
    # more trials: the run goes on to them, and the folder's config says so from then on
    _check_resume_config(tmp_path, "hexapod", HexapodConfig(runs=10, trials=4000, physics_hz=200))
    assert HexapodConfig.from_dict(json.loads((tmp_path / "hexapod.config.json").read_text())) \
        == HexapodConfig(runs=10, trials=4000, physics_hz=200)


def _long_job(cfg, name, index, size, out):
    """A job that would run for a minute; it records its process and how it ended."""
    import os
    import time as _time

    from hkrl_edu.experiments.runner import _check_stop

    folder = __import__("pathlib").Path(out)
    (folder / f"{name}_{index}.pid").write_text(str(os.getpid()))
    try:
        for _ in range(1200):
            _check_stop()
            _time.sleep(0.05)
    except KeyboardInterrupt:
        (folder / f"{name}_{index}.stopped").write_text("stopped")
        raise
    return "finished"


@pytest.mark.parametrize("workers", [1, 2])
def test_interrupted_run_stops_its_jobs_promptly(tmp_path, workers):
    # Ctrl-C in the main process must end the running jobs (thread: at its next check; process
    # pool: the workers) instead of waiting for them, and must not start the queued ones
    import os

    from hkrl_edu.experiments import run_jobs

    jobs = [(None, "job", i, 1, str(tmp_path)) for i in range(workers + 2)]

    def poll():
        if len(list(tmp_path.glob("*.pid"))) >= workers:
            raise KeyboardInterrupt

    with pytest.raises(KeyboardInterrupt):
        run_jobs(_long_job, jobs, tmp_path, 10, workers=workers, progress=False, on_poll=poll)
    pids = [int(p.read_text()) for p in tmp_path.glob("*.pid")]
    assert len(pids) == workers  # the queued jobs never started
    if workers == 1:
        assert (tmp_path / "job_0.stopped").exists()  # the thread job saw the stop request
    else:
        for pid in pids:  # the pool's workers are gone
            with pytest.raises(ProcessLookupError):
                os.kill(pid, 0)


def _append_rows(_cfg, name, index, size, out):
    with open(Path(out) / "parts" / f"{name}_{index}-{index}.csv", "a") as fh:
        fh.write("r\nr\n")


def test_progress_bar_starts_at_the_rows_already_written(tmp_path, capsys):
    # on --resume the bar starts at the trials done before, so its rate and ETA are this session's
    from hkrl_edu.experiments import run_jobs

    (tmp_path / "parts").mkdir()
    (tmp_path / "parts" / "job_0-0.csv").write_text("header\nr\nr\nr\n")
    run_jobs(_append_rows, [(None, "job", 0, 1, str(tmp_path))], tmp_path, 5, workers=1,
             desc="t")
    err = capsys.readouterr().err
    assert "3/5" in err.split("\r")[1]  # the first state drawn
    assert "5/5" in err


def test_hexapod_summary_is_a_student_t_interval_over_runs():
    from hkrl_edu.experiments import summarise_hexapod

    arr = np.repeat(np.array([[1.0], [2.0], [3.0]]), 600, axis=1)
    arr[:, 400:] += 10.0  # the last window only
    s = summarise_hexapod({"rl": arr})["rl"]["windows"]
    assert list(s) == ["1-200", "101-300", "401-600"]
    cell = s["1-200"]
    assert cell["per_run"] == [1.0, 2.0, 3.0] and cell["mean"] == 2.0
    # s = 1 over runs; t_{0.975, 2} = 4.302653 (tables), not 1.96
    assert cell["ci95"] == pytest.approx(4.302653 / np.sqrt(3), rel=1e-6)
    assert s["401-600"]["mean"] == 12.0
    assert summarise_hexapod({"rl": arr[:1]})["rl"]["windows"]["1-200"]["ci95"] is None  # n/a


def test_metadata_records_the_machines_of_a_resumed_run():
    # results are bitwise reproducible on one CPU only, so each session's machine is recorded and a
    # change of CPU or numpy SIMD level on --resume is warned about
    import warnings

    from hkrl_edu.experiments import fig4 as ex

    here = ex.machine_info()
    assert here["cpu"] and isinstance(here["numpy_simd"], list)
    assert ex._machines_used({}) == [dict(here, platform=ex.platform.platform())]
    same = {"machines": [dict(here, platform="another kernel")]}
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        assert ex._machines_used(same) == same["machines"]  # same CPU: no warning, no new entry
    other = {"machines": [{"cpu": "Some Xeon", "numpy_simd": ["AVX512F"], "platform": "p"}]}
    with pytest.warns(RuntimeWarning, match="another machine.*Some Xeon"):
        used = ex._machines_used(other)
    assert [m["cpu"] for m in used] == ["Some Xeon", here["cpu"]]
    # the same CPU with fewer SIMD extensions before: the warning names the ones to switch off
    if len(here["numpy_simd"]) > 1:
        fewer = {"machines": [dict(here, numpy_simd=here["numpy_simd"][:1], platform="p")]}
        extra = " ".join(here["numpy_simd"][1:])
        with pytest.warns(RuntimeWarning, match=f'NPY_DISABLE_CPU_FEATURES="{extra}"'):
            ex._machines_used(fewer)
    with pytest.warns(RuntimeWarning) as seen:
        ex._machines_used(other)
    assert "NPY_DISABLE_CPU_FEATURES" not in str(seen[0].message)  # another CPU: no such hint


# --- batch invariance: an experiment's numbers do not depend on the batch it shares ------------
# theta_limit just above pi makes over-rotations (and so trial ends) frequent and different in
# every row: trial boundaries fall at different steps, where rows used to interfere
STAGGERED = dict(experiments=8, trials=3, trial_duration=2.0, theta_limit=4.0, checkpoint_steps=40)


@pytest.mark.parametrize("controller", ["rl", "hk"])
def test_pendulum_batch_size_does_not_change_results(tmp_path, controller):
    csvs = {}
    for bs in (1, 3, 8):
        cfg = PendulumConfig(controllers=(controller,), batch_size=bs, **STAGGERED)
        run_pendulum(cfg, tmp_path / f"b{bs}", progress=False)
        csvs[bs] = (tmp_path / f"b{bs}" / "pendulum.csv").read_text()
    rows = [ln.split(",") for ln in csvs[8].strip().splitlines()[1:]]
    assert len(rows) == 8 * 3
    # the boundaries really are staggered: some trials were cut short by an over-rotation penalty
    assert len({r[3] for r in rows}) > 3
    assert csvs[1] == csvs[3] == csvs[8]


def test_pendulum_trial_boundary_touches_only_its_row():
    # row 0 starts a new trial, row 1 does not: row 1's command must equal the command it gets in
    # a step without any trial boundary
    cfg = PendulumConfig()
    a, b = cfg.learner("hk", 2), cfg.learner("hk", 2)
    obs = np.array([[3.0, 0.0], [-2.0, 1.0]])
    for ln in (a, b):
        ln.start_trial()
        ln.step(obs, np.zeros(2), learn=False)
    for _ in range(3):
        obs = obs + 0.02 * np.array([[0.1, 0.2], [0.3, -0.1]])
        ua = a.step(obs, np.cos(obs[:, 0]))
        ub = b.step(obs, np.cos(obs[:, 0]))
    obs = obs + 0.02
    new = np.array([True, False])
    ua = a.step(obs, np.cos(obs[:, 0]), new_trial=new, obs_new=np.array([[1.0, 0.0], obs[1]]))
    ub = b.step(obs, np.cos(obs[:, 0]))
    assert ua[1] == ub[1]
    assert a.ac.V_prev[1] == b.ac.V_prev[1]
    np.testing.assert_array_equal(a.hk.x_prev[1], b.hk.x_prev[1])
    assert ua[0] != ub[0]


def test_pendulum_resume_with_another_batch_size(tmp_path):
    # batch_size is a speed knob: a run started with batches of 4 continues in batches of 3
    base = dict(controllers=("rl",), **STAGGERED)
    full = tmp_path / "full"
    run_pendulum(PendulumConfig(batch_size=8, **base), full, progress=False)
    part = tmp_path / "part"
    cfg4 = PendulumConfig(batch_size=4, **base)
    prepare_out(part, False, False, "pendulum")
    _check_resume_config(part, "pendulum", cfg4)
    for start in (0, 4):
        with pytest.raises(KeyboardInterrupt):
            pendulum_job(cfg4, "rl", start, 4, str(part), False, stop_after_steps=80 + 40 * start)
    run_pendulum(PendulumConfig(batch_size=3, **base), part, resume=True, progress=False)
    assert (part / "pendulum.csv").read_text() == (full / "pendulum.csv").read_text()


def test_row_streams_do_not_depend_on_the_block_size():
    from hkrl_edu._streams import RowStreams

    seeds = [np.random.SeedSequence(7, spawn_key=(i,)) for i in range(3)]
    a, b = RowStreams(seeds, 4, block=5), RowStreams(seeds, 4, block=1000)
    for k in range(12):
        rows = None if k % 3 else np.array([True, False, True])
        np.testing.assert_array_equal(a.draw(rows), b.draw(rows))
    # row 1 drew 4 fewer times than rows 0 and 2, and its numbers are its own generator's
    ref = np.random.default_rng(seeds[1]).standard_normal((8, 4))
    np.testing.assert_array_equal(b.buf[1, :8], ref)


def test_hexapod_batched_runs_equal_runs_alone(tmp_path):
    # runs {0, 1, 2} in one batched learner (three PyBullet clients) equal each run alone, bitwise
    base = dict(runs=3, trials=2, trial_duration=1.0, checkpoint_trials=1)
    run_hexapod(HexapodConfig(batch_size=3, **base), tmp_path / "b3", progress=False)
    run_hexapod(HexapodConfig(batch_size=1, **base), tmp_path / "b1", progress=False)
    a = (tmp_path / "b3" / "hexapod.csv").read_text()
    assert a == (tmp_path / "b1" / "hexapod.csv").read_text()
    assert len(a.strip().splitlines()) == 1 + 2 * 3 * 2


def test_hexapod_no_restart_runs_windows_and_refuses_resume(tmp_path):
    cfg = HexapodConfig(runs=2, trials=2, trial_duration=1.0, checkpoint_trials=1, no_restart=True,
                        controllers=("rl",))
    run_hexapod(cfg, tmp_path / "a", progress=False)
    lines = (tmp_path / "a" / "hexapod.csv").read_text().strip().splitlines()
    assert len(lines) == 1 + 2 * 2
    with pytest.raises(ValueError, match="no-restart"):
        run_hexapod(cfg, tmp_path / "a", resume=True, progress=False)


def test_scales_are_named_presets_of_the_config_dataclasses(capsys):
    from hkrl_edu.experiments.fig2 import SCALES as P
    from hkrl_edu.experiments.fig4 import SCALES as H

    # the paper's scale is the dataclass defaults, which are the paper's protocol
    assert PendulumConfig.at_scale("paper") == PendulumConfig()
    assert (PendulumConfig().experiments, PendulumConfig().trials) == (50, 400)
    assert (HexapodConfig().runs, HexapodConfig().trials, HexapodConfig().physics_hz) == (3, 4000, 400)
    c = PendulumConfig.at_scale("classroom", seed=4)
    assert (c.experiments, c.trials, c.seed) == (10, 60, 4) and P["classroom"]["experiments"] == 10
    h = HexapodConfig.at_scale("classroom")
    # the classroom study's protocol (docs/results.md, plan section 4): 1 run x 300 trials of 10 s
    assert (h.runs, h.trials, h.trial_duration) == (H["classroom"]["runs"], 300, 10.0) == (1, 300, 10.0)
    with pytest.raises(ValueError, match="scale must be one of"):
        HexapodConfig.at_scale("huge")
    # the CLI's help reads its defaults from the presets
    with pytest.raises(SystemExit):
        main(["pendulum", "--help"])
    assert "paper (50 experiments x 400 trials" in capsys.readouterr().out


def test_cli_single_run_prints_no_interval(tmp_path, capsys):
    assert main(["hexapod", "--runs", "1", "--trials", "1", "--controller", "rl", "--no-progress",
                 "--out", str(tmp_path / "h"), "--set", "trial_duration=0.5"]) == 0
    out = capsys.readouterr().out
    assert "(n/a)" in out and "+- 0.000" not in out and "None" not in out


def test_resume_ignores_a_csv_line_cut_short_by_an_interruption(tmp_path):
    cfg = _tiny(controllers=("rl",), experiments=2, batch_size=2)
    full = tmp_path / "full"
    run_pendulum(cfg, full, progress=False)
    part = tmp_path / "part"
    prepare_out(part, False, False, "pendulum")
    with pytest.raises(KeyboardInterrupt):
        pendulum_job(cfg, "rl", 0, 2, str(part), False, stop_after_steps=150)
    with open(part / "parts" / "rl_0-1.csv", "a") as fh:
        fh.write("rl,1,")  # the process was killed in the middle of a line
    run_pendulum(cfg, part, resume=True, progress=False)
    assert (part / "pendulum.csv").read_text() == (full / "pendulum.csv").read_text()


def test_fig4_figure_of_a_short_run_has_data_in_every_panel():
    import matplotlib.pyplot as plt

    from hkrl_edu.plotting import plot_hexapod

    data = {"rl": np.full((2, 6), 0.03), "hk": np.linspace(0.005, 0.02, 12).reshape(2, 6)}
    fig = plot_hexapod(data)
    for ax in fig.axes:
        assert ax.get_xlabel() and ax.get_ylabel()
        assert any(len(line.get_xdata()) >= 2 for line in ax.get_lines()), ax.get_ylabel()
    assert "over 3 trials" in fig.axes[1].get_ylabel()
    plt.close(fig)


def test_kill_stops_a_run_like_ctrl_c_and_resume_completes_it(tmp_path):
    # a run started in the background by a script has SIGINT ignored; `kill` (SIGTERM) must still
    # stop it through its checkpoints, and --resume must end with the uninterrupted CSV
    import signal
    import subprocess
    import time as _time

    args = ["--experiments", "2", "--trials", "40", "--controller", "rl", "--no-progress",
            "--set", "trial_duration=2.0", "--set", "checkpoint_steps=20"]
    assert main(["pendulum", *args, "--out", str(tmp_path / "full")]) == 0
    out = tmp_path / "part"
    proc = subprocess.Popen([sys.executable, "-m", "hkrl_edu", "pendulum", *args, "--out", str(out)],
                            preexec_fn=lambda: signal.signal(signal.SIGINT, signal.SIG_IGN),
                            stderr=subprocess.PIPE, text=True)
    deadline = _time.time() + 60
    while not list((out / "parts").glob("*.ckpt")) and _time.time() < deadline:
        _time.sleep(0.05)
    proc.send_signal(signal.SIGTERM)
    _, err = proc.communicate(timeout=60)
    assert proc.returncode == 130, err  # the run (4000 steps) outlasts its first checkpoint (20)
    assert "continue with --resume" in err
    assert not (out / "pendulum.csv").exists()
    assert main(["pendulum", *args, "--out", str(out), "--resume"]) == 0
    assert (out / "pendulum.csv").read_text() == (tmp_path / "full" / "pendulum.csv").read_text()


def test_hexapod_jobs_start_the_slower_controller_first_batch_by_batch():
    cfg = HexapodConfig(runs=10, batch_size=5)
    assert cfg.jobs() == [("hk", 0, 5), ("rl", 0, 5), ("hk", 5, 5), ("rl", 5, 5)]
    assert HexapodConfig(runs=3, batch_size=5, controllers=("rl",)).jobs() == [("rl", 0, 3)]


def test_hexapod_resume_with_another_batch_size(tmp_path):
    base = dict(runs=3, trials=3, trial_duration=1.0, checkpoint_trials=1)
    run_hexapod(HexapodConfig(batch_size=3, **base), tmp_path / "full", progress=False)
    part = tmp_path / "part"
    cfg3 = HexapodConfig(batch_size=3, **base)
    prepare_out(part, False, False, "hexapod")
    _check_resume_config(part, "hexapod", cfg3)
    for controller, stop in (("hk", 1), ("rl", 2)):
        with pytest.raises(KeyboardInterrupt):
            hexapod_job(cfg3, controller, 0, 3, str(part), False, stop_after_trials=stop)
    run_hexapod(HexapodConfig(batch_size=2, **base), part, resume=True, progress=False)
    assert (part / "hexapod.csv").read_text() == (tmp_path / "full" / "hexapod.csv").read_text()


def test_kill_with_worker_processes_starts_no_queued_job(tmp_path):
    # with 2 worker processes and 4 jobs, a kill must end the two running jobs and start neither
    # of the queued ones (a worker that caught the signal in its job used to go on with the next)
    import signal
    import subprocess
    import time as _time

    out = tmp_path / "k"
    args = ["pendulum", "--experiments", "4", "--trials", "200", "--controller", "rl",
            "--workers", "2", "--no-progress", "--set", "batch_size=1", "--set",
            "trial_duration=2.0", "--set", "checkpoint_steps=20", "--out", str(out)]
    proc = subprocess.Popen([sys.executable, "-m", "hkrl_edu", *args], stderr=subprocess.PIPE,
                            text=True)
    deadline = _time.time() + 60
    while len(list((out / "parts").glob("*.ckpt"))) < 2 and _time.time() < deadline:
        _time.sleep(0.05)
    proc.send_signal(signal.SIGTERM)
    _, err = proc.communicate(timeout=120)
    assert proc.returncode == 130, err
    assert sorted(p.name for p in (out / "parts").glob("*.csv")) == ["rl_0-0.csv", "rl_1-1.csv"]


def test_hexapod_config_knee_c_is_the_envs_default_and_reaches_the_env():
    import inspect

    from hkrl_edu.hexapod import HexapodEnv

    default = inspect.signature(HexapodEnv).parameters["knee_c"].default
    assert HexapodConfig().knee_c == default  # so runs made before the field resume unchanged
    env = HexapodConfig(knee_c=0.01).env()
    try:
        assert env.knee_c == 0.01
    finally:
        env.close()
    with pytest.raises(ValueError, match="knee_c"):
        HexapodConfig(knee_c=0.05, physics_hz=100).env()  # beyond the measured limit at 100 Hz
