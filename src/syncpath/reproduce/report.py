"""Writers of ``report.md`` and ``reproduce.json`` (``syncpath reproduce``).

``reproduce.json`` holds everything: per experiment its scenarios (with the full settings
as run), design choices, definitions, our numbers, the thesis's numbers, the comparison
tables and one paragraph per difference. ``report.md`` renders the same content as prose
and tables, with the figures embedded by relative links, one section per experiment.
Both are deterministic for a given run except the ``timing_s`` block of the JSON (wall
times), which the report does not show.
"""

from __future__ import annotations

import json
import math
from collections.abc import Mapping
from pathlib import Path
from typing import Any

import numpy as np

__all__ = ["JSON_NAME", "REPORT_NAME", "jsonable", "render_markdown", "write_json",
           "write_report"]

REPORT_NAME = "report.md"
JSON_NAME = "reproduce.json"


def jsonable(value: Any) -> Any:
    """``value`` with tuples as lists, NumPy scalars and arrays as Python values, and
    non-finite floats as ``None`` (JSON has neither NaN nor infinity)."""
    if isinstance(value, Mapping):
        return {str(k): jsonable(v) for k, v in value.items()}
    if isinstance(value, np.ndarray):
        return jsonable(value.tolist())
    if isinstance(value, list | tuple):
        return [jsonable(v) for v in value]
    if isinstance(value, np.generic):
        value = value.item()
    if isinstance(value, float) and not math.isfinite(value):
        return None
    return value


def write_json(path: Path, data: Mapping[str, Any]) -> dict[str, Any]:
    """Write ``data`` as indented JSON; returns what was written (as parsed back)."""
    clean = jsonable(data)
    Path(path).write_text(json.dumps(clean, indent=2, allow_nan=False) + "\n",
                          encoding="utf-8")
    return clean


def _cell(x: Any) -> str:
    text = " ".join(str(x).split())
    return text.replace("|", "\\|") if text else " "


def _table(columns: list[str], rows: list[list[Any]]) -> list[str]:
    out = ["| " + " | ".join(_cell(c) for c in columns) + " |",
           "|" + "|".join("---" for _ in columns) + "|"]
    out += ["| " + " | ".join(_cell(c) for c in row) + " |" for row in rows]
    return out


def _anchor(title: str) -> str:
    """The anchor GitHub gives a heading: lower case, characters other than letters, digits,
    ``_``, ``-`` and spaces removed, spaces turned into ``-``."""
    keep = "".join(ch for ch in title.strip().lower() if ch.isalnum() or ch in " -_")
    return keep.replace(" ", "-")


def _changed(rec: Mapping[str, Any]) -> str:
    ov = rec.get("overrides") or {}
    if not ov:
        return "none (as bundled)"
    return "; ".join(f"{k} = {json.dumps(jsonable(v))}" for k, v in ov.items())


def _section(k: int, e: Mapping[str, Any]) -> list[str]:
    title = f"{k}. {e['title']} (thesis {e['thesis_section']})"
    out = [f"## {title}", "", e["summary"], ""]
    if e.get("scenarios"):
        out += ["### Scenarios", "",
                "Bundled scenarios are in `src/syncpath/scenario/bundled/`; the full settings of "
                "every run, as simulated, are in `reproduce.json` (`scenarios[].settings`).", ""]
        out += _table(["run", "scenario", "based on (bundled)", "changed settings"],
                      [[r["label"], f"`{r['name']}`", f"`{r['based_on']}`", _changed(r)]
                       for r in e["scenarios"]])
        out.append("")
    if e.get("design_choices"):
        out += ["### Design choices", "",
                "What the thesis does not fix, and why it was chosen so.", ""]
        out += _table(["choice", "value", "reason"],
                      [[d["choice"], d["value"], d["reason"]] for d in e["design_choices"]])
        out.append("")
    if e.get("definitions"):
        out += ["### Definitions", ""]
        out += [f"- **{d['term']}**: {d['meaning']}." for d in e["definitions"]]
        out.append("")
    if e.get("tables"):
        out += ["### Results", "",
                "Columns marked *thesis* hold the thesis's numbers as printed, or quote its "
                "text where it states no number ('not stated' where it says nothing); all "
                "others were computed by this run.", ""]
        for tb in e["tables"]:
            out += [f"**{tb['title']}**", ""]
            out += _table(tb["columns"], tb["rows"])
            out.append("")
            if tb.get("note"):
                out += [f"*{tb['note']}*", ""]
    if e.get("differences"):
        out += ["### Differences from the thesis, explained", ""]
        out += [f"- **{d['topic'][0].upper() + d['topic'][1:]}.** {d['explanation']}"
                for d in e["differences"]]
        out.append("")
    if e.get("figures"):
        out += ["### Figures", ""]
        for f in e["figures"]:
            alt = f["caption"].split(". ")[0].rstrip(".")
            out += [f"![{alt}]({f['file']})", "", f"*{f['caption']}*", ""]
    if e.get("warnings"):
        out += ["### Warnings of the scenario checks", ""]
        out += [f"- {w}" for w in e["warnings"]]
        out.append("")
    return out


def render_markdown(data: Mapping[str, Any]) -> str:
    """The text of report.md for the content of reproduce.json."""
    exps = list(data["experiments"].values())
    out = ["# Reproduction of the thesis's chapters 5 and 6 and of Figure 4.2", ""]
    if data.get("quick"):
        out += ["> **Quick run.** Horizons are shortened to "
                f"{data['horizon_factor']:g} of the full ones, so settling times and "
                "steady-state errors are not those of a full run, and some events (wraps, "
                "chart switches) may not occur. Run `syncpath reproduce` without `--quick` "
                "for the real numbers.", ""]
    out += [
        f"Generated by `syncpath reproduce` (syncpath {data['syncpath_version']}). Every number "
        "in this report was computed by this run, except those in columns or entries marked "
        "*thesis*, which were typed in from the thesis (`syncpath.reproduce.thesis_values`, "
        "which also says where in the thesis each is printed). "
        "Nothing was tuned to match the thesis: the stated design is simulated and compared "
        "(MATH_NOTES.md 8). Where the thesis leaves something open (initial conditions, "
        "gains, inertias, horizons, definitions), the choice and its reason are listed. The "
        f"same content in machine-readable form is in [`{JSON_NAME}`]({JSON_NAME}); "
        "see also `docs/reproduce.md`, `docs/thesis-errata.md` and `docs/plants.md`.",
        "",
        "## Contents",
        "",
    ]
    for k, e in enumerate(exps, start=1):
        title = f"{k}. {e['title']} (thesis {e['thesis_section']})"
        out.append(f"{k}. [{e['title']}](#{_anchor(title)}) (thesis {e['thesis_section']})")
    out.append("")
    for k, e in enumerate(exps, start=1):
        out += _section(k, e)
    env = data.get("environment", {})
    if env:
        out += ["## Environment", ""]
        out += [f"- {k}: {v}" for k, v in env.items()]
        out.append("")
    return "\n".join(out).rstrip() + "\n"


def write_report(out_dir: Path, data: Mapping[str, Any]) -> dict[str, Any]:
    """Write ``report.md`` and ``reproduce.json`` into ``out_dir``.

    Returns
    -------
    dict
        The content of reproduce.json (``data`` made JSON-ready by :func:`jsonable`).
    """
    out_dir = Path(out_dir)
    clean = write_json(out_dir / JSON_NAME, data)
    (out_dir / REPORT_NAME).write_text(render_markdown(clean), encoding="utf-8")
    return clean
