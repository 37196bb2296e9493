"""Euler-Lagrange models from a Lagrangian: symbolic derivation and generated code.

:func:`derive_lagrangian_terms` derives ``M, C, G, J, Jdot`` (and ``dM/dt``, the energies)
from ``L = T - V`` with SymPy; :func:`_generate_module_source` prints them, after
common-subexpression elimination, into a Python module around the kernel templates of
:mod:`.el_kernels`; :func:`_compile_lagrangian` writes that module to the codegen cache
(keyed by a hash of the model) and imports it, so that a second process skips both the
derivation and numba's compilation.
"""

from __future__ import annotations

import hashlib
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from pathlib import Path
from types import SimpleNamespace
from typing import Any

import sympy as sp
from sympy.printing.pycode import PythonCodePrinter

from ..codegen import codegen_dir, import_file, write_generated
from .el_kernels import _CALLBACK_SOURCE, _CHOLESKY_SOURCE, _WRAPPER_SOURCE, _Kernels, _sized

__all__ = ["LagrangianTerms", "derive_lagrangian_terms"]

# --------------------------------------------------------------------------------------------
# Symbolic derivation
# --------------------------------------------------------------------------------------------


@dataclass(frozen=True)
class LagrangianTerms:
    """Symbolic terms derived from a Lagrangian (all SymPy matrices).

    Attributes
    ----------
    q, dq : tuple of sympy.Symbol
        Coordinates and velocities.
    M : Matrix (N, N)
        Inertia matrix, Hessian of ``L`` in ``dq``.
    C : Matrix (N, N)
        Coriolis matrix, ``C[k, j] = sum_i Gamma_{ijk} dq_i`` with Christoffel symbols
        ``Gamma_{ijk} = 1/2 (dM_kj/dq_i + dM_ki/dq_j - dM_ij/dq_k)``.
    G : Matrix (N, 1)
        ``dV/dq``.
    B : Matrix (N, m)
    h : Matrix (p, 1)
    J : Matrix (p, N)
    Jdot : Matrix (p, N)
    Mdot : Matrix (N, N)
        ``sum_i dM/dq_i dq_i``.
    T, V : sympy.Expr
        Kinetic and potential energy.
    """

    q: tuple[sp.Symbol, ...]
    dq: tuple[sp.Symbol, ...]
    M: sp.Matrix
    C: sp.Matrix
    G: sp.Matrix
    B: sp.Matrix
    h: sp.Matrix
    J: sp.Matrix
    Jdot: sp.Matrix
    Mdot: sp.Matrix
    T: sp.Expr
    V: sp.Expr


def _is_zero(expr: sp.Expr) -> bool:
    expr = sp.sympify(expr)
    if expr == 0:
        return True
    return sp.simplify(expr) == 0


def derive_lagrangian_terms(
    q: Sequence[sp.Symbol],
    dq: Sequence[sp.Symbol],
    lagrangian: sp.Expr,
    output: Sequence[sp.Expr] | sp.Matrix,
    B: sp.Matrix | Sequence[Sequence[sp.Expr]] | None = None,
    param_symbols: Sequence[sp.Symbol] = (),
) -> LagrangianTerms:
    """Derive ``M, C, G, J, Jdot`` from ``L = T - V`` (see :class:`LagrangianTerms`).

    Raises
    ------
    ValueError
        If the sizes disagree, a free symbol is neither a coordinate, a velocity nor a
        parameter, ``L`` is not quadratic in ``dq`` (no terms linear in ``dq``), or the output
        or ``B`` depend on ``dq``.
    """
    q = tuple(q)
    dq = tuple(dq)
    N = len(q)
    if len(dq) != N or N == 0:
        raise ValueError(f"expected q and dq of equal, nonzero length, got {len(q)} and {N}")
    L = sp.sympify(lagrangian)
    h = sp.Matrix(output)
    h = h.reshape(h.shape[0] * h.shape[1], 1)
    Bm = sp.eye(N) if B is None else sp.Matrix(B)
    if Bm.shape[0] != N:
        raise ValueError(f"expected B with {N} rows, got shape {Bm.shape}")
    allowed = set(q) | set(dq) | set(param_symbols)
    for label, expr in (("lagrangian", L), ("output", h), ("B", Bm)):
        unknown = expr.free_symbols - allowed
        if unknown:
            names = ", ".join(sorted(str(s) for s in unknown))
            raise ValueError(
                f"{label} has free symbols that are neither coordinates nor params: {names}"
            )
    for label, expr in (("output", h), ("B", Bm)):
        if expr.free_symbols & set(dq):
            raise ValueError(f"{label} must depend on q only, not on dq")

    M = sp.hessian(L, dq)
    if M.free_symbols & set(dq):
        M = sp.simplify(M)
        if M.free_symbols & set(dq):
            raise ValueError("the Lagrangian is not quadratic in dq (its Hessian depends on dq)")
    at_rest = dict.fromkeys(dq, 0)
    for d in dq:
        if not _is_zero(sp.diff(L, d).subs(at_rest)):
            raise ValueError(
                f"the Lagrangian has terms linear in {d}; only L = 1/2 dq^T M dq - V is supported"
            )
    V = -L.subs(at_rest)
    dqv = sp.Matrix(dq)
    T = (dqv.T * M * dqv)[0, 0] / 2
    G = sp.Matrix([sp.diff(V, qi) for qi in q])
    dM = [M.diff(qi) for qi in q]
    C = sp.zeros(N, N)
    for k in range(N):
        for j in range(N):
            C[k, j] = sum((dM[i][k, j] + dM[j][k, i] - dM[k][i, j]) * dq[i] / 2 for i in range(N))
    Mdot = sp.zeros(N, N)
    for i in range(N):
        Mdot += dM[i] * dq[i]
    J = h.jacobian(q)
    Jdot = sp.zeros(*J.shape)
    for i in range(N):
        Jdot += J.diff(q[i]) * dq[i]
    return LagrangianTerms(q, dq, M, C, G, Bm, h, J, Jdot, Mdot, T, V)


# --------------------------------------------------------------------------------------------
# Code generation
# --------------------------------------------------------------------------------------------

_CODEGEN_VERSION = "1"


class _Printer(PythonCodePrinter):
    """Python printer with full-precision floats and qualified ``math`` functions."""

    def __init__(self) -> None:
        super().__init__({"fully_qualified_modules": True, "strict": True})

    def _print_Float(self, expr: sp.Float) -> str:
        return repr(float(expr))


def _emit_function(
    name: str,
    args: str,
    targets: Sequence[tuple[str, sp.Expr]],
    xsyms: Sequence[sp.Symbol],
    psyms: Sequence[sp.Symbol],
) -> str:
    printer = _Printer()
    exprs = [sp.sympify(e) for _, e in targets]
    used = set().union(*(e.free_symbols for e in exprs)) if exprs else set()
    replacements, reduced = sp.cse(exprs, symbols=sp.numbered_symbols("_c"), order="none")
    lines = [f"@njit(cache=CACHE)\ndef {name}({args}):"]
    for i, s in enumerate(xsyms):
        if s in used:
            lines.append(f"    {s} = x[{i}]")
    for i, s in enumerate(psyms):
        if s in used:
            lines.append(f"    {s} = p[{i}]")
    for sym, expr in replacements:
        lines.append(f"    {sym} = {printer.doprint(expr)}")
    for (target, _), expr in zip(targets, reduced, strict=True):
        lines.append(f"    {target} = {printer.doprint(sp.sympify(expr))}")
    if len(lines) == 1:
        lines.append("    pass")
    return "\n".join(lines) + "\n"


def _generate_module_source(
    terms: LagrangianTerms, param_symbols: Sequence[sp.Symbol], cache: bool
) -> str:
    N = len(terms.q)
    m = terms.B.shape[1]
    P = terms.h.shape[0]
    xsyms = [sp.Symbol(f"_x{i}") for i in range(2 * N)]
    psyms = [sp.Symbol(f"_p{i}") for i in range(len(param_symbols))]
    sub = dict(zip((*terms.q, *terms.dq), xsyms, strict=True))
    sub.update(zip(param_symbols, psyms, strict=True))

    def r(expr: sp.Expr) -> sp.Expr:
        return sp.sympify(expr).xreplace(sub)

    def mat(name: str, A: sp.Matrix) -> list[tuple[str, sp.Expr]]:
        rows, cols = A.shape
        return [(f"{name}[{i}, {j}]", r(A[i, j])) for i in range(rows) for j in range(cols)]

    def vec(name: str, v: sp.Matrix) -> list[tuple[str, sp.Expr]]:
        return [(f"{name}[{i}]", r(v[i])) for i in range(v.shape[0])]

    dqv = sp.Matrix(terms.dq)
    Cdq = terms.C * dqv
    Jdq = terms.Jdot * dqv
    parts = [
        "# Generated by syncpath.plants.euler_lagrange; do not edit.\n",
        "import math\n\nimport numpy as np\nfrom numba import njit\n\n"
        "from syncpath.scratch import local1, local2\n",
        _emit_function(
            "fill_dyn",
            "x, p, M, Cdq, G, B",
            mat("M", terms.M) + vec("Cdq", Cdq) + vec("G", terms.G) + mat("B", terms.B),
            xsyms,
            psyms,
        ),
        _emit_function(
            "fill_out",
            "x, p, h, J, Jdq",
            vec("h", terms.h) + mat("J", terms.J) + vec("Jdq", Jdq),
            xsyms,
            psyms,
        ),
        _emit_function(
            "fill_terms",
            "x, p, M, C, G, B, h, J, Jd",
            mat("M", terms.M)
            + mat("C", terms.C)
            + vec("G", terms.G)
            + mat("B", terms.B)
            + vec("h", terms.h)
            + mat("J", terms.J)
            + mat("Jd", terms.Jdot),
            xsyms,
            psyms,
        ),
        _emit_function("fill_mdot", "x, p, Md", mat("Md", terms.Mdot), xsyms, psyms),
        _emit_function(
            "energy", "x, p, e", [("e[0]", r(terms.T)), ("e[1]", r(terms.V))], xsyms, psyms
        ),
        _CHOLESKY_SOURCE,
        _WRAPPER_SOURCE,
        _CALLBACK_SOURCE,
    ]
    return _sized("\n\n".join(parts), N, m, P, cache, n_params=len(psyms))


@dataclass(frozen=True)
class _CompiledModel:
    kernels: _Kernels
    n_dof: int
    n_inputs: int
    n_outputs: int
    terms: Callable[[], LagrangianTerms]
    source_path: Path | None


_MEMO: dict[str, _CompiledModel] = {}


def _model_key(
    q: Sequence[sp.Symbol],
    dq: Sequence[sp.Symbol],
    lagrangian: sp.Expr,
    output: Any,
    B: Any,
    param_symbols: Sequence[sp.Symbol],
) -> str:
    digest = hashlib.sha256()
    for item in (
        _CODEGEN_VERSION,
        sp.__version__,
        Path(__file__).read_text(encoding="utf-8"),
        sp.srepr(tuple(q)),
        sp.srepr(tuple(dq)),
        sp.srepr(sp.sympify(lagrangian)),
        sp.srepr(sp.Matrix(output)),
        "None" if B is None else sp.srepr(sp.Matrix(B)),
        sp.srepr(tuple(param_symbols)),
    ):
        digest.update(item.encode())
        digest.update(b"\0")
    return digest.hexdigest()[:24]


def _compile_lagrangian(
    q: Sequence[sp.Symbol],
    dq: Sequence[sp.Symbol],
    lagrangian: sp.Expr,
    output: Any,
    B: Any,
    param_symbols: Sequence[sp.Symbol],
) -> _CompiledModel:
    key = _model_key(q, dq, lagrangian, output, B, param_symbols)
    if key in _MEMO:
        return _MEMO[key]

    def terms() -> LagrangianTerms:
        return derive_lagrangian_terms(q, dq, lagrangian, output, B, param_symbols)

    derived: LagrangianTerms | None = None
    directory = codegen_dir()
    path: Path | None = None
    namespace: Any
    if directory is not None:
        path = directory / f"el_{key}.py"
        try:
            if not path.exists():
                derived = terms()
                write_generated(directory, path.name,
                                _generate_module_source(derived, param_symbols, cache=True))
            namespace = import_file(path, f"syncpath_codegen_el_{key}")
        except (OSError, SyntaxError, ImportError):
            # unwritable cache or a damaged file: fall back to in-memory code (no disk cache)
            path = None
    if path is None:
        derived = derived or terms()
        source = _generate_module_source(derived, param_symbols, cache=False)
        ns: dict[str, Any] = {}
        code = compile(source, f"<syncpath generated {key}>", "exec")
        exec(code, ns)  # safe: generated from SymPy expressions, no user strings
        namespace = SimpleNamespace(**ns)
    kernels = _Kernels(
        callbacks=(namespace.output_jet_cb, namespace.config_jet_cb, namespace.dynamics_cb),
        output_jet=namespace.output_jet,
        config_jet=namespace.config_jet,
        dynamics=namespace.dynamics,
        output=namespace.output,
        fill_terms=namespace.fill_terms,
        fill_mdot=namespace.fill_mdot,
        energy=namespace.energy,
    )
    N = len(tuple(q))
    Bm = sp.eye(N) if B is None else sp.Matrix(B)
    cached_terms = derived

    def get_terms() -> LagrangianTerms:
        nonlocal cached_terms
        if cached_terms is None:
            cached_terms = terms()
        return cached_terms

    model = _CompiledModel(
        kernels=kernels,
        n_dof=N,
        n_inputs=Bm.shape[1],
        n_outputs=len(sp.Matrix(output)),
        terms=get_terms,
        source_path=path,
    )
    _MEMO[key] = model
    return model
