"""The bundled studies (``src/syncpath/sweep/bundled/*.toml``): sweeps shipped with figures.

A study file holds a name, a one-line description, the base scenario (``scenario = "NAME"``
for a bundled scenario, or an inline ``[scenario]`` table of the scenario file's shape) and
a ``[sweep]`` table::

    [sweep]
    vary = ["agents.vehicle.initial_state.0=0.46:0.74:29", ...]   # as on the command line
    random = 1000          # optional: uniform samples instead of the grid
    seed = 0               # optional
    figures = ["poles"]    # optional extra figures (syncpath.sweep.figures)

``syncpath sweeps`` lists them; ``syncpath sweep NAME`` runs one (:func:`run_bundled`).
"""

from __future__ import annotations

import tomllib
from functools import lru_cache
from importlib import resources
from typing import Any

from ..errors import SpecError

__all__ = ["describe", "names", "read", "run_bundled", "study"]

_STUDY_KEYS = ("name", "description", "scenario", "sweep")
_SWEEP_KEYS = ("vary", "random", "seed", "figures")


def _files():
    return resources.files("syncpath.sweep").joinpath("bundled")


@lru_cache(maxsize=1)
def names() -> tuple[str, ...]:
    """Names of the bundled studies, in alphabetical order."""
    return tuple(sorted(p.name[: -len(".toml")] for p in _files().iterdir()
                        if p.name.endswith(".toml")))


def read(name: str) -> dict[str, Any]:
    """The parsed TOML of a bundled study.

    Raises
    ------
    KeyError
        If there is no bundled study of that name.
    """
    if name not in names():
        raise KeyError(name)
    return tomllib.loads(_files().joinpath(f"{name}.toml").read_text(encoding="utf-8"))


def study(name: str) -> dict[str, Any]:
    """A bundled study as the keyword arguments of :func:`syncpath.sweep.api.sweep`.

    Returns
    -------
    dict
        ``scenario`` (a bundled name or a dict), ``vary`` (list of str), ``random``,
        ``seed``, ``extra_figures``, ``title``, ``description``.

    Raises
    ------
    SpecError
        For an unknown name (with did-you-mean) or a malformed study file.
    """
    from ..scenario.schema import did_you_mean

    try:
        data = read(name)
    except KeyError:
        raise SpecError(f"unknown bundled sweep {name!r}{did_you_mean(name, names())} "
                        f"(bundled: {', '.join(names())})") from None
    where = f"bundled sweep {name}"
    for k in data:
        if k not in _STUDY_KEYS:
            raise SpecError(f"unknown key {k!r}{did_you_mean(k, _STUDY_KEYS)}", where)
    sw = data.get("sweep", {})
    for k in sw:
        if k not in _SWEEP_KEYS:
            raise SpecError(f"unknown key {k!r}{did_you_mean(k, _SWEEP_KEYS)}", f"{where} sweep")
    if "scenario" not in data or not sw.get("vary"):
        raise SpecError("expected scenario and sweep.vary", where)
    return {"scenario": data["scenario"], "vary": list(sw["vary"]), "random": sw.get("random"),
            "seed": int(sw.get("seed", 0)), "extra_figures": tuple(sw.get("figures", ())),
            "title": data.get("name", name), "description": data.get("description", "")}


def describe() -> list[tuple[str, str]]:
    """``(name, one-line description)`` of every bundled study."""
    return [(n, str(read(n).get("description", ""))) for n in names()]


def run_bundled(name: str, **kwargs: Any) -> Any:
    """Run a bundled study; ``kwargs`` go to :func:`syncpath.sweep.api.sweep` (``out``,
    ``scheduler``, ``workers``, ``progress``, ...). Returns the table (a DataFrame)."""
    from .api import sweep

    s = study(name)
    s.pop("description")
    return sweep(s.pop("scenario"), s.pop("vary"), **s, **kwargs)
