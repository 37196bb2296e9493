"""Safe parsing of the small expression language used in scenario files.

Expressions (curve components, implicit functions, synchronization constraints) come
from user files, so they are never handed to ``eval`` or to ``sympy.sympify`` (which
evaluates Python). The text is parsed into a Python syntax tree with :func:`ast.parse`
(which only parses), every node is checked against a whitelist, and a SymPy expression
is built from the checked tree by hand.

The language
------------
* numbers (integer or decimal, optional exponent), ``+ - * / ^ **``, parentheses;
* the constants ``pi`` and ``e``;
* the functions ``sin cos tan exp log sqrt abs sinh cosh tanh atan`` (one argument each);
* the variable names the caller allows (``t`` for curves, ``x``/``y`` for implicit
  functions, ``s``/``L1``/``L2`` for constraints).

``^`` is exponentiation, as in mathematical notation, not Python's exclusive or.
"""

from __future__ import annotations

import ast
import math
import sys
from collections.abc import Iterable, Mapping

import sympy as sp

from ..errors import SpecError

__all__ = ["FUNCTIONS", "ExpressionError", "parse_expression"]

#: Functions of the language and the SymPy functions they build.
FUNCTIONS: dict[str, sp.Function] = {
    "sin": sp.sin,
    "cos": sp.cos,
    "tan": sp.tan,
    "exp": sp.exp,
    "log": sp.log,
    "sqrt": sp.sqrt,
    "abs": sp.Abs,
    "sinh": sp.sinh,
    "cosh": sp.cosh,
    "tanh": sp.tanh,
    "atan": sp.atan,
}

CONSTANTS: dict[str, sp.Expr] = {"pi": sp.pi, "e": sp.E}

#: The functions in floating point, for constant arguments.
_FLOAT_FUNCTIONS = {
    "sin": math.sin, "cos": math.cos, "tan": math.tan, "exp": math.exp, "log": math.log,
    "sqrt": math.sqrt, "abs": abs, "sinh": math.sinh, "cosh": math.cosh, "tanh": math.tanh,
    "atan": math.atan,
}

MAX_LENGTH = 10_000

#: The largest finite float64; a constant beyond it cannot be computed with.
_FLOAT_MAX = sys.float_info.max
_OVERFLOW = "overflows float64 (|x| > 1.8e308)"

_BINOPS = {
    ast.Add: lambda a, b: a + b,
    ast.Sub: lambda a, b: a - b,
    ast.Mult: lambda a, b: a * b,
    ast.Div: lambda a, b: a / b,
    ast.Pow: lambda a, b: a**b,
}


class ExpressionError(SpecError):
    """An expression is not in the language; the message says where and why."""


def _quote(text: str, limit: int = 80) -> str:
    """``repr`` of an expression for messages, cut after ``limit`` characters."""
    return repr(text) if len(text) <= limit else repr(text[: limit - 3] + "...")


def _cut(text: str, limit: int = 60) -> str:
    """``text`` cut after ``limit`` characters, for messages."""
    return text if len(text) <= limit else text[: limit - 3] + "..."


def _describe(node: ast.AST) -> str:
    try:
        return _quote(ast.unparse(node))
    except Exception:  # pragma: no cover - unparse handles every parsed node
        return type(node).__name__


def _overflows(x: sp.Expr) -> bool:
    """True for a number beyond the float64 range (SymPy keeps any exponent: 1e308*1e308
    is the Float 1e616, which the tape would turn into inf)."""
    try:
        return not math.isfinite(float(x))
    except (OverflowError, TypeError, ValueError):
        return True


def _big(x: sp.Expr) -> str:
    """A number beyond float64 for messages (``1.00e+616``)."""
    try:
        return str(sp.Float(x, 3))
    except (TypeError, ValueError):  # pragma: no cover - the language has real numbers only
        return sp.sstr(x)[:40]


def parse_expression(
    text: str,
    variables: Iterable[str],
    *,
    where: str = "expression",
    symbols: Mapping[str, sp.Symbol] | None = None,
    constants: Mapping[str, float] | None = None,
) -> sp.Expr:
    """Parse ``text`` into a SymPy expression without evaluating any Python.

    Parameters
    ----------
    text : str
        The expression, e.g. ``"0.4*cos(t) + 0.07"``.
    variables : iterable of str
        Names allowed as free variables (e.g. ``["t"]``).
    where : str
        Name of the setting the text came from; it starts every error message.
    symbols : mapping, optional
        SymPy symbols to use for the variables (created as real symbols otherwise).
    constants : mapping, optional
        Values of some of the variables (e.g. the curve lengths ``L1``, ``L2`` of a
        constraint): they enter as numbers, so that functions of them are evaluated in
        floating point like every other constant.

    Returns
    -------
    sympy.Expr
        The expression, built only from numbers, the allowed variables, ``pi``, ``e``
        and the functions of :data:`FUNCTIONS`.

    Raises
    ------
    ExpressionError
        If the text is not a string, is empty or too long, does not parse, or uses
        anything outside the language (attribute access, subscripts, unknown names,
        keyword arguments, strings, comparisons, ...).
    """
    if not isinstance(text, str):
        raise ExpressionError(f"{where}: expected an expression string, got {type(text).__name__}")
    if not text.strip():
        raise ExpressionError(f"{where}: expected an expression, got an empty string")
    if len(text) > MAX_LENGTH:
        raise ExpressionError(f"{where}: expression longer than {MAX_LENGTH} characters")
    allowed = list(variables)
    clash = [v for v in allowed if v in FUNCTIONS or v in CONSTANTS]
    if clash:  # pragma: no cover - programming error, not user input
        raise ValueError(f"variable names {clash} clash with the language")
    syms: dict[str, sp.Expr] = dict(symbols or {})
    for v in allowed:
        syms.setdefault(v, sp.Symbol(v, real=True))
    for name, value in (constants or {}).items():
        syms[name] = sp.Float(float(value))

    source = text.replace("^", "**").strip()
    try:
        tree = ast.parse(source, mode="eval")
    except SyntaxError as exc:
        col = f" at column {exc.offset}" if exc.offset else ""
        raise ExpressionError(f"{where}: cannot parse {_quote(text)}{col}: {exc.msg}") from None
    except (RecursionError, MemoryError, ValueError):
        raise ExpressionError(f"{where}: cannot parse {_quote(text)}: nested too deeply") from None

    def _fold(name: str, arg: sp.Expr, node: ast.AST) -> sp.Expr:
        try:
            value = _FLOAT_FUNCTIONS[name](float(arg))
        except OverflowError:
            raise ExpressionError(f"{where}: {_quote(written(node))} cannot be evaluated: it "
                                  f"{_OVERFLOW}") from None
        except (ValueError, TypeError, ZeroDivisionError):
            raise ExpressionError(f"{where}: {_quote(written(node))} cannot be evaluated: "
                                  f"outside the domain of {name}") from None
        if not math.isfinite(value):
            raise ExpressionError(f"{where}: {_quote(written(node))} is not a finite real number")
        return sp.Float(value)

    def written(node: ast.AST) -> str:
        """The text of ``node`` as the user wrote it (``^`` for powers, as written)."""
        seg = ast.get_source_segment(source, node)
        if seg is None:  # pragma: no cover - every parsed node has a position
            return ast.unparse(node)
        return seg.replace("**", "^") if "**" not in text else seg

    def finite_numbers(expr: sp.Expr, node: ast.AST) -> sp.Expr:
        """``expr`` of a sum or product ``node``, unless its constant part is beyond
        float64 (SymPy folds 1e308*1e308 into the Float 1e616)."""
        if expr.is_number:
            if _overflows(expr):
                raise ExpressionError(f"{where}: the constant {_cut(written(node))} = "
                                      f"{_big(expr)} {_OVERFLOW}")
            return expr
        for a in expr.args if isinstance(expr, sp.Add | sp.Mul) else ():
            if a.is_number and _overflows(a):
                what = "term" if isinstance(expr, sp.Add) else "factor"
                raise ExpressionError(f"{where}: the constant {what} {_big(a)} of "
                                      f"{_quote(written(node), 60)} {_OVERFLOW}")
        return expr

    def build(node: ast.AST) -> sp.Expr:
        if isinstance(node, ast.Constant):
            value = node.value
            if isinstance(value, bool) or not isinstance(value, int | float):
                raise ExpressionError(
                    f"{where}: only numbers are allowed as constants, got {_describe(node)}"
                )
            if abs(value) > _FLOAT_MAX:  # 3e400 parses as inf, 10...0 as a huge int
                raise ExpressionError(f"{where}: the constant {_cut(written(node))} {_OVERFLOW}")
            return sp.Integer(value) if isinstance(value, int) else sp.Float(repr(value))
        if isinstance(node, ast.Name):
            if node.id in syms:
                return syms[node.id]
            if node.id in CONSTANTS:
                return CONSTANTS[node.id]
            if node.id in FUNCTIONS:
                raise ExpressionError(
                    f"{where}: function {node.id!r} must be called, e.g. {node.id}(...)"
                )
            names = ", ".join(allowed) or "none"
            raise ExpressionError(
                f"{where}: unknown name {node.id!r} in {_quote(text)}; allowed variables: {names}; "
                f"constants: pi, e"
            )
        if isinstance(node, ast.BinOp) and isinstance(node.op, ast.Add | ast.Sub):
            # a chain a + b - c + ...: one n-ary sum (SymPy builds a chain of binary sums in
            # quadratic time) and no recursion along the chain
            terms = []
            chain = node
            while isinstance(node, ast.BinOp) and isinstance(node.op, ast.Add | ast.Sub):
                right = build(node.right)
                terms.append(-right if isinstance(node.op, ast.Sub) else right)
                node = node.left
            terms.append(build(node))
            return finite_numbers(sp.Add(*reversed(terms)), chain)
        if isinstance(node, ast.BinOp) and isinstance(node.op, ast.Mult | ast.Div):
            factors = []
            chain = node
            while isinstance(node, ast.BinOp) and isinstance(node.op, ast.Mult | ast.Div):
                right = build(node.right)
                factors.append(sp.Pow(right, -1) if isinstance(node.op, ast.Div) else right)
                node = node.left
            factors.append(build(node))
            return finite_numbers(sp.Mul(*reversed(factors)), chain)
        if isinstance(node, ast.BinOp):
            op = _BINOPS.get(type(node.op))
            if op is None:
                raise ExpressionError(f"{where}: operator not allowed in {_describe(node)}")
            left, right = build(node.left), build(node.right)
            if isinstance(node.op, ast.Pow) and left.is_number and right.is_number:
                # evaluate constant powers in floating point: an exact integer power such
                # as 9^9^9 would otherwise take SymPy unbounded time and memory
                try:
                    value = float(left) ** float(right)
                except OverflowError:
                    raise ExpressionError(f"{where}: {_quote(written(node))} cannot be "
                                          f"evaluated: it {_OVERFLOW}") from None
                except (ZeroDivisionError, TypeError):
                    raise ExpressionError(f"{where}: {_quote(written(node))} cannot be "
                                          "evaluated: 0 to a negative power") from None
                if isinstance(value, complex) or not math.isfinite(value):
                    raise ExpressionError(
                        f"{where}: {_quote(written(node))} is not a finite real number")
                return sp.Float(value)
            return op(left, right)
        if isinstance(node, ast.UnaryOp):
            if isinstance(node.op, ast.USub):
                return -build(node.operand)
            if isinstance(node.op, ast.UAdd):
                return build(node.operand)
            raise ExpressionError(f"{where}: operator not allowed in {_describe(node)}")
        if isinstance(node, ast.Call):
            if not isinstance(node.func, ast.Name) or node.func.id not in FUNCTIONS:
                raise ExpressionError(
                    f"{where}: call of {_describe(node.func)} not allowed; functions: "
                    + " ".join(FUNCTIONS)
                )
            if node.keywords or len(node.args) != 1 or isinstance(node.args[0], ast.Starred):
                raise ExpressionError(
                    f"{where}: {node.func.id}() takes exactly one argument, got {_describe(node)}"
                )
            arg = build(node.args[0])
            if arg.is_number:
                # a function of a constant, in floating point: SymPy would evaluate e.g.
                # sin(exp(99999999)) with as many digits as the argument has (unbounded)
                return _fold(node.func.id, arg, node)
            return FUNCTIONS[node.func.id](arg)
        kind = type(node).__name__.lower()
        raise ExpressionError(f"{where}: {kind} not allowed in an expression: {_describe(node)}")

    try:
        expr = build(tree.body)
    except RecursionError:
        raise ExpressionError(f"{where}: cannot parse {_quote(text)}: nested too deeply") from None
    except (ZeroDivisionError, OverflowError) as exc:
        raise ExpressionError(f"{where}: {_quote(text)} cannot be evaluated: {exc}") from None
    if expr.has(sp.zoo, sp.nan, sp.oo, -sp.oo):
        raise ExpressionError(f"{where}: {_quote(text)} is not finite (division by zero?)")
    return expr
