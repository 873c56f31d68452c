"""The experiments' configurations: the run fields both share, the learners' parameters nested.

:class:`RunConfig` holds what a run of either experiment needs besides its task: the scale, the
seed, the controllers, the NGnet grid (Eq. 2), the coloured noise's time constant, and the two
learners' parameter objects, ``ac`` (:class:`~hkrl_edu.actor_critic.ActorCriticParams`) and ``hk``
(:class:`~hkrl_edu.hk_params.HomeokineticParams`), which hold their own defaults and validate
themselves when they are made.  :class:`~hkrl_edu.experiments.fig2.PendulumConfig` and
:class:`~hkrl_edu.experiments.fig4.HexapodConfig` add their task's fields and set the defaults
that differ from the paper's pendulum values.

Beside them:

* :func:`config_from_overrides` -- the command line's ``--set FIELD=VALUE`` (``--set hk.eps_C=0.05``
  for a learner's field); :func:`field_help` -- the list ``--set help`` prints, with units and
  defaults, read from the ``#:`` comments of the classes;
* :meth:`RunConfig.from_dict` -- a configuration from its JSON, the nested form written since the
  learners' parameters were nested or the flat one of earlier results folders
  (:data:`FLAT_KEYS`), so that ``--resume`` and ``hkrl-edu video`` read both.
"""

from __future__ import annotations

import dataclasses
import inspect
import re
from dataclasses import dataclass, field
from typing import ClassVar

import numpy as np

from hkrl_edu.actor_critic import ActorCriticParams
from hkrl_edu.agents import CONTROLLERS
from hkrl_edu.hk_params import ROBUST_LAMBDA_R, HomeokineticParams

__all__ = ["RunConfig", "config_from_overrides", "field_help", "FLAT_KEYS"]

#: The flat keys of the configurations written before the learners' parameters were nested
#: (results folders' ``<task>.config.json``), and the nested field each one is now.  Two more
#: need a rule: ``control_hz`` (hexapod) is ``ac.dt = 1 / control_hz``, and ``lambda_R`` was used
#: only in robust mode, where its default 1e-3 is ``hk.lambda_R = None``'s value.
FLAT_KEYS = {
    "dt": "ac.dt", "tau": "ac.tau", "eta_A": "ac.eta_A", "eta_C": "ac.eta_C",
    "sigma0": "ac.sigma0", "V0": "ac.V0", "V1": "ac.V1", "kappa": "ac.kappa",
    "eps_C": "hk.eps_C", "eps_D": "hk.eps_D", "c_init": "hk.c_init", "hk_mode": "hk.mode",
    "model_input": "hk.model_input", "lambda_R": "hk.lambda_R",
    "hk_sensor_noise": "hk.sensor_noise", "hk_timing": "hk.timing",
}
_NESTED = {"ac": ActorCriticParams, "hk": HomeokineticParams}


def _check_controllers(controllers) -> tuple:
    controllers = tuple(controllers)
    for c in controllers:
        if c not in CONTROLLERS:
            raise ValueError(f"controllers must be drawn from {CONTROLLERS}, got {c!r}")
    if not controllers:
        raise ValueError("controllers must name at least one of 'rl', 'hk'")
    return controllers


@dataclass
class RunConfig:
    """The fields both experiments share; the task configs set their own defaults.

    ``SCALES`` are the named presets of a config class: ``"paper"`` is empty (the defaults are the
    paper's protocol), the others override fields.  The CLI's ``--scale``, the quickstart, the
    notebooks and the tests build their configs with :meth:`at_scale`.
    """

    # -- scale --
    trials: int = 1                #: trials per experiment or run
    seed: int = 0                  #: root seed of every stream of the run
    controllers: tuple = CONTROLLERS  #: which probes to run, "rl" and/or "hk"
    batch_size: int = 1            #: experiments or runs per job, one batched learner: speed only
    # -- task --
    trial_duration: float = 20.0   #: trial length (s)
    # -- the learners' NGnets (Eq. 2) and coloured noise --
    n_grid: int = 15               #: NGnet centres per dimension (15 x 15)
    omega_max: float = 2 * np.pi   #: NGnet omega range [-omega_max, omega_max] (rad/s)
    width_factor: float = 1.0      #: NGnet widths as a multiple of the grid spacing
    tau_n: float = 0.1             #: correlation time of the coloured noise, rl's probe (s)
    # -- the learners' parameters --
    ac: ActorCriticParams = field(default_factory=ActorCriticParams)  #: the actor-critic's
    hk: HomeokineticParams = field(default_factory=HomeokineticParams)  #: the homeokinetic probe's

    SCALES: ClassVar[dict] = {"paper": {}}

    def __post_init__(self):
        from hkrl_edu._validate import check_int, check_positive

        for name in ("trials", "batch_size"):
            check_int(name, getattr(self, name), lo=1)
        check_int("seed", self.seed, lo=0)
        check_int("n_grid", self.n_grid, lo=2)
        for name in ("trial_duration", "tau_n", "omega_max", "width_factor"):
            check_positive(name, getattr(self, name))
        self.controllers = _check_controllers(self.controllers)
        for name, cls in _NESTED.items():
            if not isinstance(getattr(self, name), cls):
                raise ValueError(f"{name} must be a {cls.__name__}, got {getattr(self, name)!r}")

    @classmethod
    def at_scale(cls, scale: str = "paper", **overrides):
        """The named preset ``scale``, with any field overridden."""
        if scale not in cls.SCALES:
            raise ValueError(f"scale must be one of {sorted(cls.SCALES)}, got {scale!r}")
        return cls(**{**cls.SCALES[scale], **overrides})

    @classmethod
    def from_dict(cls, d: dict, *, strict: bool = False):
        """The configuration a JSON dict describes: nested (``"ac"``, ``"hk"`` sub-dicts) or the
        flat keys of earlier results folders (:data:`FLAT_KEYS`).  Fields it does not name take
        their defaults (a field added since keeps the old behaviour); unknown keys raise with
        ``strict``, else are ignored (a field removed since)."""
        d = _nested(dict(d))
        known = {f.name for f in dataclasses.fields(cls)}
        unknown = sorted(set(d) - known)
        if unknown and strict:
            raise ValueError(f"unknown configuration fields {unknown}; fields are {sorted(known)}")
        kw = {k: v for k, v in d.items() if k in known}
        for name, pcls in _NESTED.items():
            kw[name] = pcls(**kw.get(name, {}))
        if "controllers" in kw:
            kw["controllers"] = tuple(kw["controllers"])
        return cls(**kw)

    def to_dict(self) -> dict:
        """The configuration as JSON-ready nested dicts (:meth:`from_dict` reads it back)."""
        return _jsonable(dataclasses.asdict(self))


def _nested(d: dict) -> dict:
    """Flat keys of an earlier configuration moved to their nested fields (a nested one as is)."""
    if not any(k in d for k in FLAT_KEYS) and "control_hz" not in d:
        return d
    base = {cls_name: dataclasses.asdict(cls()) for cls_name, cls in _NESTED.items()}
    sub = {name: dict(d.pop(name, None) or {}) for name in _NESTED}
    if "control_hz" in d:
        sub["ac"]["dt"] = 1.0 / d.pop("control_hz")
    for flat, dotted in FLAT_KEYS.items():
        if flat in d:
            name, key = dotted.split(".")
            sub[name][key] = d.pop(flat)
    mode = sub["hk"].get("mode", base["hk"]["mode"])
    if "lambda_R" in sub["hk"] and (mode != "robust" or sub["hk"]["lambda_R"] == ROBUST_LAMBDA_R):
        sub["hk"]["lambda_R"] = None  # what the flat configuration's learner used
    d.update(sub)
    return d


def _jsonable(obj):
    if isinstance(obj, dict):
        return {k: _jsonable(v) for k, v in obj.items()}
    if isinstance(obj, (list, tuple)):
        return [_jsonable(v) for v in obj]
    if isinstance(obj, (np.floating, np.integer)):
        return obj.item()
    return obj


# ==============================================================================================
# --set FIELD=VALUE and --set help
# ==============================================================================================
def _fields(cls) -> dict:
    """``{name: dataclasses.Field}`` of a config class, with ``ac.NAME`` and ``hk.NAME`` for the
    learners' parameters."""
    out = {}
    for f in dataclasses.fields(cls):
        if f.name in _NESTED:
            for g in dataclasses.fields(_NESTED[f.name]):
                out[f"{f.name}.{g.name}"] = g
        else:
            out[f.name] = f
    return out


def _parse(key: str, default, text: str):
    kind = type(default).__name__ if default is not None else "float or None"
    try:
        if text.lower() == "none":
            return None
        if isinstance(default, bool):
            if text.lower() not in ("1", "true", "yes", "0", "false", "no"):
                raise ValueError(text)
            return text.lower() in ("1", "true", "yes")
        if isinstance(default, int):
            return int(text)
        if isinstance(default, float) or default is None:
            return float(text)
        if isinstance(default, tuple):
            return tuple(t for t in text.split(",") if t)
        return text
    except ValueError:
        raise ValueError(f"--set {key}: expected a value of type {kind} (default {default!r}), "
                         f"got {text!r}") from None


def config_from_overrides(cls, base: dict, overrides: list[str]):
    """A config of class ``cls`` from keyword values ``base`` (nested or flat, as
    :meth:`RunConfig.from_dict` reads them) and ``FIELD=VALUE`` strings (the CLI's ``--set``;
    ``ac.NAME=VALUE`` and ``hk.NAME=VALUE`` set a learner's parameter)."""
    cfg = cls.from_dict(base, strict=True)
    fields = _fields(cls)
    top, nested = {}, {name: {} for name in _NESTED}
    for item in overrides:
        if "=" not in item:
            raise ValueError(f"--set expects FIELD=VALUE, got {item!r}")
        key, text = item.split("=", 1)
        if key not in fields:
            hint = f" (now {FLAT_KEYS[key]})" if key in FLAT_KEYS else ""
            raise ValueError(f"--set: unknown field {key!r}{hint}; fields are {sorted(fields)} "
                             "(--set help lists them)")
        current = dataclasses.asdict(cfg)
        default = (current[key.split(".")[0]][key.split(".")[1]] if "." in key
                   else current[key])
        if default is None:
            default = fields[key].default
        value = _parse(key, default, text)
        if "." in key:
            name, sub = key.split(".")
            nested[name][sub] = value
        else:
            top[key] = value
    for name, kw in nested.items():
        if kw:
            top[name] = dataclasses.replace(getattr(cfg, name), **kw)
    return dataclasses.replace(cfg, **top)


def _comments(cls) -> dict:
    """``{field: its #: comment}`` in the source of ``cls`` and its bases."""
    out = {}
    for klass in reversed(cls.__mro__):
        try:
            src = inspect.getsource(klass)
        except (OSError, TypeError):
            continue
        for m in re.finditer(r"^\s+(\w+):[^=\n]*=.*?#:\s*(.*)$", src, re.M):
            out[m.group(1)] = m.group(2).strip()
    return out


def field_help(cls) -> str:
    """The fields ``--set`` takes, one a line: name, default (units in the text), what it is."""
    cfg = cls()
    values = dataclasses.asdict(cfg)
    docs = _comments(cls)
    sub_docs = {name: _comments(pcls) for name, pcls in _NESTED.items()}
    lines = [f"--set FIELD=VALUE for {cls.__name__}: each field, its default, what it is (its "
             "unit in parentheses)"]
    for key in _fields(cls):
        if "." in key:
            name, sub = key.split(".")
            value, doc = values[name][sub], sub_docs[name].get(sub, "")
        else:
            value, doc = values[key], docs.get(key, "")
        if isinstance(value, float):
            value = f"{value:.6g}"
        lines.append(f"  {key} = {value}  {doc}".rstrip())
    return "\n".join(lines)
