"""Symbolic derivatives of small expressions, for callbacks generated as code.

Expressions reach the simulator in one of two forms. A *small* expression (its symbolic
derivatives up to the order needed have at most :data:`MAX_SYMBOLIC_NODES` nodes in all)
is differentiated by SymPy and printed as Python code that numba compiles
(:mod:`syncpath.codegen`): the arithmetic of the derivatives is the one written out, as in
every earlier version, so results stay bit-for-bit what they were. Anything larger runs
on its tape (:mod:`.tape`), whose work is linear in the expression, whatever the order:
symbolic derivatives grow much faster (``sin`` nested 8 deep has tens of thousands of
nodes at order 5, and SymPy takes a minute to produce them), so they are built order by
order here and abandoned as soon as the budget is spent, which bounds the time SymPy
spends on any input.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from typing import Any

import sympy as sp

__all__ = ["MAX_SYMBOLIC_DEPTH", "MAX_SYMBOLIC_NODES", "bounded_size", "generated",
           "small_derivatives"]

#: Nodes of all symbolic derivatives of one callback (a curve's components up to order 5,
#: an implicit function's or a constraint's up to order 2) above which the tape is used.
#: The bundled limacons need about 600; 2,000 nodes of generated code compile in about a
#: second.
MAX_SYMBOLIC_NODES = 2_000
#: Levels of an expression tree above which the tape is used (SymPy's differentiation
#: recurses along the tree, about ten Python frames per level).
MAX_SYMBOLIC_DEPTH = 24


def bounded_size(expr: sp.Expr, cap: int) -> int:
    """Nodes of ``expr`` as a tree, counted up to ``cap + 1`` (the rest is not visited)."""
    n = 0
    stack = [expr]
    while stack:
        node = stack.pop()
        n += 1
        if n > cap:
            return n
        stack.extend(node.args)
    return n


def small_derivatives(exprs: Sequence[sp.Expr], variables: Sequence[sp.Symbol],
                      order: int, cap: int = MAX_SYMBOLIC_NODES) -> bool:
    """Whether every derivative of ``exprs`` up to ``order`` fits ``cap`` nodes in all.

    Parameters
    ----------
    exprs : sequence of sympy.Expr
    variables : sequence of sympy.Symbol
        Derivatives in every combination of these variables are counted.
    order : int
        Highest total order.
    cap : int
        Budget of nodes over all derivatives.

    Returns
    -------
    bool
        False as soon as the budget is spent (later orders are never built).
    """
    if any(not _shallow(e, MAX_SYMBOLIC_DEPTH) for e in exprs):
        return False  # SymPy differentiates recursively: deep trees exhaust the stack
    if sum(bounded_size(e, cap) for e in exprs) * (order + 1) > cap:
        return False  # every order is at least as large as the expression
    try:
        return _fits(exprs, variables, order, cap)
    except RecursionError:  # pragma: no cover - excluded by the depth bound
        return False


def _shallow(expr: sp.Expr, limit: int) -> bool:
    """Whether the tree of ``expr`` is at most ``limit`` levels deep (iterative)."""
    stack = [(expr, 1)]
    while stack:
        node, d = stack.pop()
        if d > limit:
            return False
        stack.extend((a, d + 1) for a in node.args)
    return True


def _fits(exprs: Sequence[sp.Expr], variables: Sequence[sp.Symbol], order: int,
          cap: int) -> bool:
    used = 0
    for e in exprs:
        level = [e]
        used += bounded_size(e, cap - used)
        if used > cap:
            return False
        for _ in range(order):
            nxt = []
            for d in level:
                for v in variables:
                    dd = sp.diff(d, v)
                    used += bounded_size(dd, cap - used)
                    if used > cap:
                        return False
                    nxt.append(dd)
            level = nxt
    return True


def generated(prefix: str, make_source: Callable[[], str]) -> Any | None:
    """The compiled module of ``make_source()``, or None when it cannot be generated.

    SymPy's derivatives may leave the language the printer knows (``abs`` gives ``sign``,
    whose derivative is a ``DiracDelta``), and numba may refuse the printed code: the
    caller then uses the tape, which has neither limitation.
    """
    from ..codegen import GeneratedCodeError, load_generated

    try:
        source = make_source()
    except Exception:  # printing failed: not expressible as generated code
        return None
    try:
        return load_generated(prefix, source)
    except GeneratedCodeError:
        return None
