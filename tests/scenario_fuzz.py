"""Mutations of the bundled scenarios for property-based tests (hypothesis strategies).

:func:`mutated_scenarios` draws a bundled scenario and applies one to three mutations at
random places of its table: a wrong type, an out-of-range or non-finite number, a number
scaled by a power of ten (extreme but well formed), a missing or unknown key, a deeply
nested or huge value, an odd string or key, an odd expression. :func:`to_toml` writes the
result as a TOML file (iteratively, so that values nested thousands deep can be written).
"""

from __future__ import annotations

import copy
import json
import math
import re
from collections.abc import Iterator
from dataclasses import dataclass
from typing import Any

from hypothesis import strategies as st

from syncpath.scenario import bundled

BASES: tuple[str, ...] = tuple(bundled.names())

Path = tuple[str | int, ...]

# --------------------------------------------------------------------------- TOML writer


def _key(k: str) -> str:
    return k if re.fullmatch(r"[A-Za-z0-9_-]+", k) else json.dumps(k)


def _scalar(v: Any) -> str:
    if isinstance(v, bool):
        return "true" if v else "false"
    if isinstance(v, int):
        return str(v)
    if isinstance(v, float):
        if math.isnan(v):
            return "nan"
        if math.isinf(v):
            return "inf" if v > 0 else "-inf"
        return repr(v)
    if isinstance(v, str):
        return json.dumps(v)
    raise TypeError(f"not a TOML value: {v!r}")


def toml_value(v: Any) -> str:
    """A TOML inline value (arrays and inline tables), written without recursion."""
    out: list[str] = []
    stack: list[Any] = [v]
    while stack:
        item = stack.pop()
        if isinstance(item, _Text):
            out.append(item.text)
        elif isinstance(item, list | tuple) and all(
                isinstance(x, bool | int | float | str) for x in item):
            out.append("[" + ", ".join(_scalar(x) for x in item) + "]")
        elif isinstance(item, list | tuple):
            stack.append(_Text("]"))
            for i, x in reversed(list(enumerate(item))):
                stack.append(x)
                if i:
                    stack.append(_Text(", "))
            stack.append(_Text("["))
        elif isinstance(item, dict):
            stack.append(_Text(" }"))
            for i, (k, x) in reversed(list(enumerate(item.items()))):
                stack.append(x)
                stack.append(_Text(("" if i == 0 else ", ") + f"{_key(str(k))} = "))
            stack.append(_Text("{ "))
        else:
            out.append(_scalar(item))
    return "".join(out)


class _Text:
    __slots__ = ("text",)

    def __init__(self, text: str) -> None:
        self.text = text


def to_toml(d: dict[str, Any]) -> str:
    """A scenario dict as TOML: top-level scalars, then ``[table]`` and ``[agents.NAME]``."""
    lines = [f"{_key(k)} = {toml_value(v)}" for k, v in d.items() if not isinstance(v, dict)]
    for k, v in d.items():
        if not isinstance(v, dict):
            continue
        if k == "agents" and v and all(isinstance(x, dict) for x in v.values()):
            for name, tab in v.items():
                lines.append(f"\n[agents.{_key(str(name))}]")
                lines += [f"{_key(str(kk))} = {toml_value(vv)}" for kk, vv in tab.items()]
        else:
            lines.append(f"\n[{_key(k)}]")
            lines += [f"{_key(str(kk))} = {toml_value(vv)}" for kk, vv in v.items()]
    return "\n".join(lines) + "\n"


# --------------------------------------------------------------------------- the table


def paths(d: Any, prefix: Path = ()) -> Iterator[Path]:
    """Every place in a nested dict/list (shallow values only: not inside deep values)."""
    stack: list[tuple[Any, Path]] = [(d, prefix)]
    while stack:
        node, p = stack.pop()
        if len(p) > 6:
            continue
        if isinstance(node, dict):
            for k, v in node.items():
                yield (*p, k)
                stack.append((v, (*p, k)))
        elif isinstance(node, list) and len(node) <= 16:
            for i, v in enumerate(node):
                yield (*p, i)
                stack.append((v, (*p, i)))


def get(d: Any, path: Path) -> Any:
    for part in path:
        d = d[part]
    return d


def parent(d: Any, path: Path) -> tuple[Any, str | int]:
    return get(d, path[:-1]), path[-1]


def deep_list(depth: int) -> list[Any]:
    """[[[...[0]...]]] nested ``depth`` deep, built without recursion."""
    v: list[Any] = [0]
    for _ in range(depth - 1):
        v = [v]
    return v


def deep_table(depth: int) -> dict[str, Any]:
    v: dict[str, Any] = {"a": 1}
    for _ in range(depth - 1):
        v = {"a": v}
    return v


EXTREME_NUMBERS = [0, 0.0, -0.0, 1, -1, 1e-300, -1e-300, 5e-324, 1e-16, 1e-9, 1e9, 1e15,
                   1e300, -1e300, 1e308, -1e308, 1.7976931348623157e308, 2**53 + 1, 2**63 - 1,
                   -(2**63), 3.0e-13, 2 * math.pi, math.pi / 2, math.nan, math.inf, -math.inf]
ODD_STRINGS = ["", " ", "\t", "x", "é", "日本", "\u200b", "line\nbreak", "nan", "inf", "1e999",
               "0x10", "true", "none", "default", "x" * 5000, "\\", '"', "'", "null"]
ODD_KEYS = ["", " ", "x", "nmae", "t_final ", "Type", "é", "a.b", "[x]", "1", "-", "agents",
            "type", "sync", "t", "__class__", "curve", "model", "k" * 300]

# expressions: variables per context, functions of the language
FUNCS = ["sin", "cos", "tan", "exp", "log", "sqrt", "abs", "sinh", "cosh", "tanh", "atan"]
ODD_EXPRESSIONS = [
    "{x}^99999999", "cos({x})**99999999", "1/({x}-{x})", "0*{x}", "{x}/0", "log(0*{x})",
    "(-1)^{x}", "sqrt(-1-{x}^2)", "exp(exp(exp({x})))", "exp(1000)", "1e308*{x}*10",
    "{x}^-1", "abs({x})^0.5", "tan({x})", "log(-{x})", "9^9^9", "1e-320*{x}", "({x})^(1/3)",
    "atan(1/{x})", "{x}^{x}^{x}", "cosh(1e3*{x})", "1/cos({x})", "0^0", "e^pi^e",
]


def _expression_grammar(var: str) -> st.SearchStrategy[str]:
    atoms = st.sampled_from([var, var, "pi", "e", "0", "1", "2.5", "1e-300", "1e300",
                             "99999999", "0.5"])

    def extend(sub: st.SearchStrategy[str]) -> st.SearchStrategy[str]:
        return st.one_of(
            st.tuples(st.sampled_from(FUNCS), sub).map(lambda a: f"{a[0]}({a[1]})"),
            st.tuples(sub, st.sampled_from(["+", "-", "*", "/", "^"]), sub).map(
                lambda a: f"({a[0]}){a[1]}({a[2]})"),
        )

    return st.recursive(atoms, extend, max_leaves=10)


@st.composite
def odd_expression(draw: st.DrawFn, var: str, original: str | None) -> str:
    """An expression in ``var``: odd, huge, deep, or the original one made odd."""
    kind = draw(st.sampled_from(["template", "grammar", "nested", "long", "wrap", "wrap"]))
    if kind == "template":
        return draw(st.sampled_from(ODD_EXPRESSIONS)).format(x=var)
    if kind == "grammar":
        return draw(_expression_grammar(var))
    if kind == "nested":
        f = draw(st.sampled_from(FUNCS))
        n = draw(st.sampled_from([5, 20, 100, 190, 300]))
        return f"{f}(" * n + var + ")" * n
    if kind == "long":
        n = draw(st.sampled_from([100, 1000, 2000]))
        f = draw(st.sampled_from(FUNCS))
        op = draw(st.sampled_from(["+", "*", "-", "/"]))
        return op.join(f"0.01*{f}({k}*{var})" for k in range(1, n))[:10_500]
    base = original or var
    f = draw(st.sampled_from(FUNCS))
    how = draw(st.sampled_from(["outer", "scale", "add"]))
    if how == "outer":
        return f"{f}({base})"
    if how == "scale":
        k = draw(st.integers(-12, 12))
        return f"1e{k}*({base})"
    return f"({base}) + 1e-3*{f}({var})"


def _context(path: Path) -> str | None:
    """The variable of an expression at ``path`` (None if not an expression)."""
    if not path:
        return None
    if path[-1] == "constraint":
        return "s"
    if path[-1] == "implicit":
        return "x"
    if len(path) >= 2 and path[-2] == "components":
        return "t"
    return None


KINDS = ["delete", "unknown_key", "wrong_type", "extreme", "nonfinite", "scale", "scale",
         "scale", "deep", "huge", "odd_string", "list_length", "expression", "expression",
         "swap_table"]


@st.composite
def mutation(draw: st.DrawFn, d: dict[str, Any]) -> str:
    """Apply one mutation to ``d`` in place; returns its description."""
    places = list(paths(d))
    kind = draw(st.sampled_from(KINDS))
    if kind == "expression":
        exprs = [p for p in places if _context(p) and isinstance(get(d, p), str)]
        if exprs:
            p = draw(st.sampled_from(exprs))
            obj, k = parent(d, p)
            obj[k] = draw(odd_expression(_context(p), get(d, p)))
            return f"expression at {p}: {obj[k][:60]!r}"
        # an implicit form or a constraint where there was none
        tables = [p for p in places if p and p[-1] == "curve" and isinstance(get(d, p), dict)]
        if tables:
            p = draw(st.sampled_from(tables))
            get(d, p)["implicit"] = draw(odd_expression("x", "x^2 + y^2 - 1"))
            return f"implicit at {p}"
        kind = "scale"
    if kind == "scale":
        nums = [p for p in places if isinstance(get(d, p), int | float)
                and not isinstance(get(d, p), bool)]
        if nums:
            p = draw(st.sampled_from(nums))
            obj, k = parent(d, p)
            try:
                x = float(obj[k] or 1.0)
            except OverflowError:  # an integer of 400 digits from an earlier mutation
                x = 1e308 if obj[k] > 0 else -1e308
            obj[k] = x * 10.0 ** draw(st.integers(-12, 12))
            return f"scale {p} -> {obj[k]!r}"
        kind = "extreme"
    if kind == "delete":
        p = draw(st.sampled_from(places))
        obj, k = parent(d, p)
        if isinstance(obj, dict):
            del obj[k]
        else:
            obj.pop(k)
        return f"delete {p}"
    if kind == "unknown_key":
        tables = [(), *(p for p in places if isinstance(get(d, p), dict))]
        p = draw(st.sampled_from(tables))
        key = draw(st.one_of(st.sampled_from(ODD_KEYS), st.text(min_size=0, max_size=8)))
        get(d, p)[key] = draw(st.one_of(st.integers(-5, 5), st.text(max_size=5),
                                        st.just({"type": "circle", "radius": 1.0})))
        return f"unknown key {key!r} in {p}"
    if kind == "swap_table":
        p = draw(st.sampled_from([p for p in places if len(p) == 1]))
        d[p[0]] = draw(st.sampled_from([[], "x", 5, [{"a": 1}], {}, {"agents": {}}]))
        return f"replace table {p}"
    # the remaining kinds replace one value
    p = draw(st.sampled_from(places))
    obj, k = parent(d, p)
    old = obj[k]
    if kind == "wrong_type":
        obj[k] = draw(st.one_of(
            st.text(max_size=12), st.booleans(), st.integers(-10**6, 10**6), st.floats(),
            st.lists(st.integers(-3, 3), max_size=5), st.just([]), st.just({}),
            st.dictionaries(st.text(max_size=4), st.integers(), max_size=2),
            st.lists(st.floats(allow_nan=True), min_size=2, max_size=4)))
    elif kind == "extreme":
        x = draw(st.sampled_from(EXTREME_NUMBERS))
        if isinstance(old, list) and old and all(isinstance(v, int | float) for v in old):
            i = draw(st.integers(0, len(old) - 1))
            obj[k] = list(old)
            obj[k][i] = x
        else:
            obj[k] = x
    elif kind == "nonfinite":
        x = draw(st.sampled_from([math.nan, math.inf, -math.inf]))
        obj[k] = [x] * len(old) if isinstance(old, list) else x
    elif kind == "deep":
        depth = draw(st.sampled_from([30, 200, 1000, 5000]))
        obj[k] = deep_list(depth) if draw(st.booleans()) else deep_table(depth)
    elif kind == "huge":  # a copy: later mutations must not edit the strategy's values
        obj[k] = copy.deepcopy(draw(st.sampled_from([
            [0.5] * 20_000, "x" * 100_000, {f"k{i}": i for i in range(2000)},
            10**400, -(10**400), [[0.1, 0.2]] * 5_000])))
    elif kind == "odd_string":
        obj[k] = draw(st.sampled_from(ODD_STRINGS))
    elif kind == "list_length":
        if isinstance(old, list):
            obj[k] = old[:-1] if draw(st.booleans()) and old else [*old, old[-1] if old else 0]
        else:
            obj[k] = [old]
    return f"{kind} at {p}"


@st.composite
def mutated_scenarios(draw: st.DrawFn, max_mutations: int = 3) -> tuple[str, dict, list[str]]:
    """(bundled name, mutated scenario dict, descriptions of the mutations)."""
    base = draw(st.sampled_from(BASES))
    d = copy.deepcopy(bundled.read(base))
    log = []
    for _ in range(draw(st.integers(1, max_mutations))):
        if not list(paths(d)):
            break
        log.append(draw(mutation(d)))
    return base, d, log


# --------------------------------------------------------------------------- running cases


@dataclass
class Outcome:
    """What one command did: exit status, stderr, wall time (s) and the outputs it left."""

    argv: list[str]
    code: int
    stdout: str
    stderr: str
    seconds: float
    wrote_trajectory: bool = False

    def problems(self) -> list[str]:
        """How this outcome breaks the contract (empty when it keeps it).

        ``check`` exits 0 or 2; ``run`` also 1, but only for a valid input whose run
        failed, which writes trajectory.csv (exit 1 without it is an internal error). Every
        failure prints exactly one ``error:`` line; nothing prints a traceback.
        """
        out = []
        allowed = (0, 1, 2) if self.argv[0] == "run" else (0, 2)
        if self.code not in allowed:
            out.append(f"exit status {self.code}")
        errors = [ln for ln in self.stderr.splitlines() if ln.startswith("error:")]
        if len(errors) > 1:
            out.append(f"{len(errors)} error lines")
        if self.code != 0 and len(errors) != 1:
            out.append("failed without an error line")
        if "Traceback" in self.stderr or "Exception ignored" in self.stderr:
            out.append("traceback")
        if self.code == 1 and not self.wrote_trajectory:
            out.append("exit 1 without trajectory.csv (an internal error)")
        if self.code == 1 and errors and "internal error" in errors[0]:
            out.append("internal error")
        return out


def run_cli(argv: list[str]) -> Outcome:
    """``syncpath.cli.main(argv)`` in this process, stdout and stderr captured at the file
    descriptors too (compiled code writes there directly)."""
    import io
    import os
    import sys
    import tempfile
    import time
    from contextlib import redirect_stderr, redirect_stdout

    from syncpath.cli import main

    py_out, py_err = io.StringIO(), io.StringIO()
    with tempfile.TemporaryFile(mode="w+b") as fd_out, tempfile.TemporaryFile(mode="w+b") as fd_err:
        sys.stdout.flush()
        sys.stderr.flush()
        saved = os.dup(1), os.dup(2)
        os.dup2(fd_out.fileno(), 1)
        os.dup2(fd_err.fileno(), 2)
        t0 = time.perf_counter()
        try:
            with redirect_stdout(py_out), redirect_stderr(py_err):
                code = main(argv)
        except SystemExit as exc:  # argparse
            code = exc.code if isinstance(exc.code, int) else 2
        finally:
            seconds = time.perf_counter() - t0
            os.dup2(saved[0], 1)
            os.dup2(saved[1], 2)
            os.close(saved[0])
            os.close(saved[1])
        fd_out.seek(0)
        fd_err.seek(0)
        raw_out = fd_out.read().decode(errors="replace")
        raw_err = fd_err.read().decode(errors="replace")
    return Outcome(argv, int(code), py_out.getvalue() + raw_out, py_err.getvalue() + raw_err,
                   seconds)


#: Wall-clock budget (s) and step budget of a fuzzed run that sets neither: the
#: simulator's own safeguards (``[simulation] max_wall_time``, ``max_steps``) for runs
#: that are valid but slow (stiff, say). The wall clock is only read between chunks of
#: compiled integration, so the step budget is what bounds a chunk that crawls.
RUN_WALL_TIME = 20.0
RUN_MAX_STEPS = 1_000_000


def fuzz_case(directory: Any, case: tuple[str, dict, list[str]], command: str,
              index: int) -> Outcome:
    """Write a mutated scenario into ``directory`` and run ``check`` or ``run --t-final 2``."""
    from pathlib import Path

    d = case[1]
    root = Path(directory)
    path = root / f"case{index}.toml"
    if command == "run":
        sim = d.get("simulation")
        if isinstance(sim, dict):
            sim.setdefault("max_wall_time", RUN_WALL_TIME)
            sim.setdefault("max_steps", RUN_MAX_STEPS)
    try:
        text = to_toml(d)
    except (TypeError, RecursionError):  # the mutation made something TOML cannot hold
        text = "name = 1\n"
    path.write_text(text, encoding="utf-8")
    if command == "check":
        return run_cli(["check", str(path)])
    out = root / f"out{index}"
    outcome = run_cli(["run", str(path), "--out", str(out), "--t-final", "2"])
    outcome.wrote_trajectory = (out / "trajectory.csv").exists()
    return outcome


def fuzz(n_check: int, n_run: int, directory: Any, progress: bool = False,
         seed: int | None = None) -> dict[str, Any]:
    """Run ``n_check`` mutated scenarios through ``check`` and ``n_run`` through ``run``.

    Hypothesis draws them derandomized (the same cases on every machine and run), or from
    ``seed`` (so that several processes can share a long run), without shrinking or an
    example database, so the counts are exactly those asked for. Returns
    counts per exit status, the longest case and every contract violation found.
    """
    from hypothesis import HealthCheck, Phase, given, settings
    from hypothesis import seed as fixed_seed

    report: dict[str, Any] = {}
    for command, n in (("check", n_check), ("run", n_run)):
        stats: dict[str, Any] = {"cases": 0, "exit": {}, "max_seconds": 0.0,
                                 "total_seconds": 0.0, "slowest": None, "problems": []}
        report[command] = stats
        if n <= 0:
            continue

        def make(command: str = command, stats: dict[str, Any] = stats, n: int = n) -> Any:
            @settings(max_examples=n, derandomize=seed is None, database=None, deadline=None,
                      phases=[Phase.generate], suppress_health_check=list(HealthCheck))
            @given(case=mutated_scenarios())
            @fixed_seed(0 if seed is None else seed)
            def one(case: tuple[str, dict, list[str]]) -> None:
                k = stats["cases"]
                stats["cases"] += 1
                o = fuzz_case(directory, case, command, k)
                stats["exit"][o.code] = stats["exit"].get(o.code, 0) + 1
                stats["total_seconds"] += o.seconds
                if o.seconds > stats["max_seconds"]:
                    stats["max_seconds"] = o.seconds
                    stats["slowest"] = (case[0], case[2])
                if progress and stats["cases"] % 50 == 0:
                    import sys

                    print(f"{command}: {stats['cases']} cases, exits {stats['exit']}, "
                          f"{len(stats['problems'])} problems, max {stats['max_seconds']:.1f} s",
                          file=sys.stderr, flush=True)
                bad = o.problems()
                if bad:
                    stats["problems"].append({"base": case[0], "mutations": case[2],
                                              "problems": bad, "stderr": o.stderr[-2000:]})
                    if progress:
                        import sys

                        print(f"problem: {stats['problems'][-1]}", file=sys.stderr, flush=True)

            return one

        make()()
    return report


if __name__ == "__main__":  # the acceptance figures: python tests/scenario_fuzz.py 2000 200
    import sys
    import tempfile

    n_check = int(sys.argv[1]) if len(sys.argv) > 1 else 2000
    n_run = int(sys.argv[2]) if len(sys.argv) > 2 else 200
    seed_arg = int(sys.argv[3]) if len(sys.argv) > 3 else None
    with tempfile.TemporaryDirectory() as tmp:
        result = fuzz(n_check, n_run, tmp, progress=True, seed=seed_arg)
    print(json.dumps(result, indent=1, default=str))
