"""The scenario keys a sweep sets: resolved against the scenario's schema, and applied.

A KEY (parsed by :mod:`.spec`) is a dotted path into the scenario file, e.g.
``agents.vehicle.initial_state.0``, ``sync.error_gains.1``, ``agents.arm.plant.m2``. It
addresses the file's own structure where the file sets the value (so ``transversal_gains.0``
of an arm written ``[K1, K2]`` sets K1 of both channels, as the file does) and the schema's
defaults where it does not (``sync.alpha`` of a file without it). ``sync.edges.K.FIELD``
is FIELD of edge K (the K-th ``[[sync.edges]]`` table); a law key the edge does not set has
[sync]'s value, as in the run (``sync.edges.0.alpha`` of an edge without ``alpha``), and is
set on that edge only. Every key must end at a number (or at an optional number that is
unset, such as ``sync.rate``); every problem is a :class:`~syncpath.errors.SpecError`
naming the ``--vary`` option and the key, with what exists there and a did-you-mean
(:func:`check_key`).

:func:`apply` makes the scenario of one run: a copy of the file's data with the run's
values set. The copy is validated by the normal schema on the worker, so an invalid
combination becomes an error row of the sweep, not a failure of the sweep. A key that no
value can make valid (e.g. ``sync.rate`` of a file without ``[sync]``: a ``[sync]`` table
holding only ``rate`` lacks ``type``) is refused up front by :func:`check_settable`, which
validates the base scenario with the key set to the value it already has.
"""

from __future__ import annotations

import copy
import re
import typing
from collections.abc import Mapping, Sequence
from typing import Any

from ..errors import SpecError

__all__ = ["apply", "check_key", "check_settable", "plain_tables", "scenario_data"]

_MISSING = object()


def plain_tables(value: Any) -> Any:
    """Tuples to lists, recursively (the shape of parsed TOML)."""
    if isinstance(value, Mapping):
        return {k: plain_tables(v) for k, v in value.items()}
    if isinstance(value, list | tuple):
        return [plain_tables(v) for v in value]
    return value


def scenario_data(source: Any) -> dict[str, Any]:
    """The file's data of a scenario (what the sweep modifies), validated once.

    Parameters
    ----------
    source : str, os.PathLike, Mapping or Scenario
        A TOML file, a bundled scenario name, a dict of the file's shape or a Scenario.

    Returns
    -------
    dict
        A deep copy of the data as written (a Scenario gives its explicitly set keys).
    """
    import os
    from pathlib import Path

    from ..scenario import bundled
    from ..scenario.schema import Scenario, load_scenario, read_toml

    load_scenario(source)  # every problem of the base scenario is reported as usual
    if isinstance(source, Scenario):
        return plain_tables(source.model_dump(exclude_unset=True, by_alias=True))  # "from"
    if isinstance(source, Mapping):
        return copy.deepcopy(plain_tables(dict(source)))
    path = Path(source)
    if path.is_file():
        return read_toml(path)
    if isinstance(source, str) and os.fspath(source) in bundled.names():
        return bundled.read(source)
    return read_toml(path)  # pragma: no cover - load_scenario has reported it


def _model_field(model: Any, name: str) -> Any:
    fields = type(model).model_fields
    return fields.get(name)


def _field_names(model: Any) -> dict[str, str]:
    """The keys of a table as the file spells them (aliases) -> the model's field names."""
    return {(info.alias or name): name for name, info in type(model).model_fields.items()}


def _tables_noun(tables: Sequence[Any]) -> str:
    """What a list of tables holds, in the plural (``edges`` or ``tables``)."""
    from ..scenario.schema.sync import EdgeTable

    return "edges" if isinstance(tables[0], EdgeTable) else "tables"


def _tables_listed(tables: Sequence[Any]) -> str:
    """The tables of a list in brief, for an error message (``0 a -> b, 1 b -> c``)."""
    from ..scenario.schema import show
    from ..scenario.schema.sync import EdgeTable

    if isinstance(tables[0], EdgeTable):
        return ", ".join(f"{k} {e.from_} -> {e.to}" for k, e in enumerate(tables))
    return show(plain_tables([t.model_dump(exclude_unset=True, by_alias=True) for t in tables]))


def _numeric_annotation(ann: Any) -> bool:
    if ann is float or ann is int:
        return True
    return any(_numeric_annotation(a) for a in typing.get_args(ann))


def _plant_names(agent: Any) -> dict[str, str] | None:
    from ..scenario.schema.agents import PLANT_PARAMS

    return PLANT_PARAMS.get(getattr(agent, "model", ""))


def check_key(scenario: Any, data: Mapping[str, Any], key: str, where: str = "--vary") -> None:
    """Require that ``key`` addresses a number of the scenario that a sweep can set.

    First the key must lead to a number (or an unset optional number) of the scenario, its
    defaults included; then :func:`check_settable` requires that setting it does not by
    itself make the scenario invalid.

    Parameters
    ----------
    scenario : Scenario
        The validated base scenario (its defaults fill what the file does not set).
    data : mapping
        The file's data (:func:`scenario_data`).
    key : str
        Normalized dotted key.
    where : str
        The option named in the error (``--vary``).

    Raises
    ------
    SpecError
        Naming the key, what exists at the point where it goes wrong, and a did-you-mean.
    """
    _check_path(scenario, data, key, where)
    check_settable(data, plain_tables(scenario.model_dump()), key, where)


def check_settable(data: Mapping[str, Any], base: Mapping[str, Any], key: str,
                   where: str = "--vary") -> None:
    """Require that the file can take ``key`` at all, whatever the varied values.

    The run's scenario is :func:`apply` of the values to ``data``; where the file lacks the
    table of the key, that makes a table holding the key only, which may be invalid for
    every value (``sync.rate`` of a file without ``[sync]``: the new table has no
    ``type``). So ``data`` is validated once with the key set to the value it has in
    ``base`` (a default where the file does not set it; for a key without a value there,
    such as an unset optional number or a plant parameter, only its tables are made): the
    base scenario is valid, so whatever fails does so for every value of the sweep. Only
    the schema runs (no curve, no build).

    Parameters
    ----------
    data : mapping
        The file's data (:func:`scenario_data`).
    base : mapping
        The validated base scenario as plain data (``model_dump``).
    key : str
        Normalized dotted key that :func:`check_key` has resolved.
    where : str
        The option named in the error (``--vary``).

    Raises
    ------
    SpecError
        Naming the key, the missing table (or the value it was set to) and the schema's
        error.
    """
    from ..scenario.schema import show, validate_scenario

    parts = key.split(".")
    base = _edge_defaults(base, [key])
    value = _lookup(base, parts)  # None: an unset optional number, set explicitly unset
    if value is not None and (isinstance(value, bool) or not isinstance(value, int | float)):
        value = _MISSING
    probe = copy.deepcopy(dict(data))
    created = _set(probe, base, parts, value)
    try:
        validate_scenario(probe)
    except SpecError as exc:
        detail = " ".join(str(exc).split())
        if created:
            table = created[0]
            rest = key[len(table) + 1:]
            raise SpecError(f"the scenario has no [{table}] table, so {key} cannot be varied "
                            f"(a [{table}] with only {rest} in it is invalid: {detail}); add "
                            f"a [{table}] table to the scenario first", f"{where} {key}"
                            ) from None
        how = ("setting it to any value" if value is None else
               f"setting it, even to its current value {show(value)},")
        raise SpecError(f"{key} cannot be varied in this scenario: {how} makes the scenario "
                        f"invalid ({detail})", f"{where} {key}") from None


def _check_path(scenario: Any, data: Mapping[str, Any], key: str, where: str) -> None:
    """The first part of :func:`check_key`: ``key`` leads to a number of the scenario."""
    from pydantic import BaseModel

    from ..scenario.schema import did_you_mean, show
    from ..scenario.schema.sync import EDGE_LAW_KEYS, EdgeTable

    parts = key.split(".")
    raw: Any = data
    model: Any = scenario
    done: list[str] = []
    agent: Any = None
    for i, part in enumerate(parts):
        here = ".".join(done) or "the scenario"
        last = i == len(parts) - 1
        if isinstance(model, BaseModel):
            names = _field_names(model)  # the file's spelling ("from", not "from_")
            fields = list(names)
            if part not in names:
                raise SpecError(f"unknown key {part!r} in {here}{did_you_mean(part, fields)} "
                                f"(keys there: {', '.join(fields)})", f"{where} {key}")
            nxt_model = getattr(model, names[part])
            if nxt_model is None and isinstance(model, EdgeTable) and part in EDGE_LAW_KEYS:
                # an edge without the key takes [sync]'s (a default of [sync] included)
                nxt_model = getattr(scenario.sync, part)
            if nxt_model is None and last:
                info = _model_field(model, names[part])
                if not _numeric_annotation(info.annotation):
                    raise SpecError(f"{key} is not a number (it is unset and takes "
                                    f"{info.description})", f"{where} {key}")
                return
            model = nxt_model
        elif isinstance(model, Mapping):
            names = list(model)
            if done == ["agents"]:
                if part not in model:
                    raise SpecError(f"unknown agent {part!r}{did_you_mean(part, names)} "
                                    f"(agents: {', '.join(names)})", f"{where} {key}")
                agent = model[part]
                model = model[part]
            elif done and done[-1] == "plant" and agent is not None:
                plant = _plant_names(agent) or {}
                if part not in plant:
                    raise SpecError(f"unknown {agent.model} plant parameter {part!r}"
                                    f"{did_you_mean(part, plant)} (parameters: "
                                    f"{', '.join(plant)})", f"{where} {key}")
                if not last:
                    raise SpecError(f"{'.'.join([*done, part])} is a number; {key} goes "
                                    "beyond it", f"{where} {key}")
                return
            else:  # pragma: no cover - no other mappings in the schema
                if part not in model:
                    raise SpecError(f"unknown key {part!r} in {here}{did_you_mean(part, names)}",
                                    f"{where} {key}")
                model = model[part]
        elif isinstance(model, list | tuple):
            seq = raw if isinstance(raw, list | tuple) else model
            tables = bool(model) and isinstance(model[0], BaseModel)
            if tables:
                seq = model  # a list of tables: the schema's, as for any table
            if not seq:
                raise SpecError(f"{here} is an empty list: it has no index {part!r}",
                                f"{where} {key}")
            what = _tables_noun(model) if tables else "values"
            if not re.fullmatch(r"\d+", part):
                raise SpecError(f"{here} is a list of {len(seq)} {what}: expected an index "
                                f"0..{len(seq) - 1} after it, got {part!r}", f"{where} {key}")
            k = int(part)
            if k >= len(seq) and tables:
                raise SpecError(f"index {k} is out of range: {here} has {len(seq)} {what} "
                                f"(indexes 0..{len(seq) - 1}: {_tables_listed(model)})",
                                f"{where} {key}")
            if k >= len(seq):
                raise SpecError(f"index {k} is out of range: {here} has {len(seq)} values "
                                f"{show(list(seq))} (indexes 0..{len(seq) - 1})",
                                f"{where} {key}")
            if tables:
                model = model[k]
                raw = raw[k] if isinstance(raw, list | tuple) and k < len(raw) else _MISSING
                done.append(part)
                continue
            if isinstance(raw, list | tuple):
                # the file's shape wins (e.g. an arm's [K1, K2] for both channels)
                nxt = raw[k]
                model = nxt
                raw = nxt
                done.append(part)
                continue
            model = model[k]
        else:
            raise SpecError(f"{here} is {show(model)}, not a table or a list; {key} goes "
                            "beyond it", f"{where} {key}")
        raw = raw.get(part, _MISSING) if isinstance(raw, Mapping) else _MISSING
        done.append(part)
    if isinstance(model, bool) or not isinstance(model, int | float):
        what = ("a table" if isinstance(model, BaseModel | Mapping) else
                f"a list {show(plain_tables(model))}" if isinstance(model, list | tuple) else
                show(model))
        hint = ""
        if isinstance(model, list | tuple) and model and isinstance(model[0], BaseModel):
            what = f"a list of {len(model)} {_tables_noun(model)}"
            hint = f"; vary a number of one of them, e.g. {key}.0.KEY"
        elif isinstance(model, list | tuple):
            hint = f"; vary one of its values, e.g. {key}.0"
        elif isinstance(model, BaseModel):
            hint = f" with keys {', '.join(_field_names(model))}"
        raise SpecError(f"{key} is {what}, not a number{hint}", f"{where} {key}")


def apply(data: Mapping[str, Any], base: Mapping[str, Any], values: Mapping[str, float]
          ) -> dict[str, Any]:
    """The data of one run: a copy of ``data`` with ``values`` set at their keys.

    Parameters
    ----------
    data : mapping
        The file's data of the base scenario.
    base : mapping
        The validated base scenario as plain data (``model_dump``), which supplies the
        lists the file does not write (defaults; for an edge, [sync]'s list where the edge
        has none); tables the file does not write are created with only the varied key, so
        that the run's scenario sets nothing else.
    values : mapping of str to float
        Normalized dotted key -> value.
    """
    out = copy.deepcopy(dict(data))
    base = _edge_defaults(base, values)
    for key, value in values.items():
        _set(out, base, key.split("."), value)
    return out


def _edge_defaults(base: Mapping[str, Any], keys: typing.Iterable[str]) -> Mapping[str, Any]:
    """``base`` with every edge's unset law keys taken from ``[sync]``, as the graph does.

    An edge without ``alpha`` (or ``error_gains``, ``gains``, ...) uses ``[sync]``'s
    (:func:`~syncpath.scenario.schema.sync.graph_spec`), so that is the value an edge key
    has where the file does not set it: the value :func:`check_settable` tries, and the
    list :func:`apply` copies into the edge before setting one of its values. Only the
    ``[sync]`` table and its edges are copied, and only for a key of an edge.

    Parameters
    ----------
    base : mapping
        The validated base scenario as plain data (``model_dump``).
    keys : iterable of str
        The normalized dotted keys to be set.

    Returns
    -------
    mapping
        ``base`` itself when no key is an edge's or there are no edges, else a copy.
    """
    from ..scenario.schema.sync import EDGE_LAW_KEYS

    sync = base.get("sync")
    if (not isinstance(sync, Mapping) or not isinstance(sync.get("edges"), list | tuple)
            or not any(k.startswith("sync.edges.") for k in keys)):
        return base
    edges = [{**e, **{k: sync.get(k) for k in EDGE_LAW_KEYS if e.get(k) is None}}
             for e in sync["edges"]]
    return {**base, "sync": {**sync, "edges": edges}}


def _set(out: dict[str, Any], base: Any, parts: list[str], value: Any) -> list[str]:
    """Set ``value`` at the key ``parts`` of ``out`` in place, making what is missing.

    A missing list is copied from ``base``, a missing table is made empty. With
    ``value`` ``_MISSING`` only the containers are made.

    Returns
    -------
    list of str
        The dotted keys of the tables made, outermost first.
    """
    node: Any = out
    ref: Any = base
    created: list[str] = []
    for i, part in enumerate(parts):
        k: Any = int(part) if isinstance(node, list) else part
        ref_next = _step(ref, k)
        if i == len(parts) - 1:
            if value is not _MISSING:
                node[k] = value
            break
        child = node[k] if (isinstance(node, list) or k in node) else _MISSING
        if child is _MISSING:
            if isinstance(ref_next, list | tuple):
                child = copy.deepcopy(plain_tables(ref_next))
            else:
                child = {}
                created.append(".".join(parts[:i + 1]))
            node[k] = child
        node, ref = child, ref_next
    return created


def _lookup(base: Any, parts: list[str]) -> Any:
    """The value at the key ``parts`` of ``base`` (``_MISSING`` where it has none)."""
    node = base
    for part in parts:
        try:
            node = node[int(part) if isinstance(node, list | tuple) else part]
        except (KeyError, IndexError, TypeError, ValueError):
            return _MISSING
    return node


def _step(ref: Any, k: Any) -> Any:
    try:
        return ref[k]
    except (KeyError, IndexError, TypeError):
        return None
