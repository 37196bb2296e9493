"""Limits on the expressions of scenario files, so that checking any file stays fast.

An expression (at most :data:`~syncpath.geometry.expressions.MAX_LENGTH` characters) is
parsed into a SymPy graph, turned into a tape (:mod:`.tape`: one operation per node of the
graph, whatever the derivative order) and evaluated by the compiled tape interpreter on a
grid before anything specific to it is compiled. Its callback is then generated code when
its symbolic derivatives are small (:mod:`.symbolic`, bounded by
:data:`~syncpath.geometry.symbolic.MAX_SYMBOLIC_NODES`) and the tape otherwise. The work of
every step is linear in the number of operations of the tape, which is bounded here: each
evaluation of a curve runs its whole tape, so a tape of :data:`MAX_TAPE_OPS` operations
makes a simulation about that many times slower than a circle (8 operations) but keeps
``syncpath check`` within seconds.
"""

from __future__ import annotations

__all__ = [
    "MAX_CONSTRAINT_OPS",
    "MAX_CURVE_OPS",
    "MAX_IMPLICIT_OPS",
    "MAX_TAPE_OPS",
    "N_CONSTRAINT_CHECK",
    "N_FINITE_CHECK",
    "N_IMPLICIT_CHECK",
]

#: Operations of any tape: 10,000 characters of expression make at most about 5,000
#: nodes, integer powers up to 2^62 at most 124 products each.
MAX_TAPE_OPS = 20_000
#: Operations of the tape of an expression curve (all components together).
MAX_CURVE_OPS = MAX_TAPE_OPS
#: Operations of the tape of an implicit function.
MAX_IMPLICIT_OPS = MAX_TAPE_OPS
#: Operations of the tape of a position constraint.
MAX_CONSTRAINT_OPS = MAX_TAPE_OPS
#: Points of the grid on which an expression curve and its derivatives must be finite
#: before it is compiled.
N_FINITE_CHECK = 4096
#: Points of the curve at which an implicit function is checked (zero, gradient).
N_IMPLICIT_CHECK = 256
#: Points of [0, L1] at which a constraint and its first two derivatives must be finite.
N_CONSTRAINT_CHECK = 4097
