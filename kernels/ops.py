"""Elementary functions that work on numpy values and inside Taichi kernels alike.

The physics formulas of tishock (equations of state, the contact Riemann state, the smoothing
kernel, yield scaling) are written once, as plain arithmetic over these functions, and used both
from host code (numpy arrays or floats: Hugoniot solvers, fits, tests) and from Taichi kernels,
where Taichi traces them at compile time. Branches are written with :func:`where`, never with a
Python ``if`` on a value, so the same text is valid in both worlds.

This module does not import Taichi: a value can be a Taichi expression only once Taichi was
imported (by the kernels, when a program starts it), so host code that uses the formulas (the
command line's help, the EoS fits, the exact solutions) runs without loading it.
"""

from __future__ import annotations

import sys
import warnings

import numpy as np

# Taichi warns when a kernel calls a plain Python function; here that is the design (the function
# is traced with Taichi expressions), so the warning says nothing useful.
warnings.filterwarnings("ignore", message=r".*Calling non-taichi function", category=SyntaxWarning)


def _taichi():
    """The Taichi module if it was imported, else None."""
    return sys.modules.get("taichi")


def _is_ti(*xs) -> bool:
    ti = _taichi()
    return ti is not None and any(isinstance(x, ti.lang.expr.Expr) for x in xs)


def where(cond, a, b):
    """cond ? a : b, elementwise (both sides are evaluated)."""
    if _is_ti(cond, a, b):
        return _taichi().select(cond, a, b)
    return np.where(cond, a, b)


def sqrt(x):
    return _taichi().sqrt(x) if _is_ti(x) else np.sqrt(x)


def exp(x):
    return _taichi().exp(x) if _is_ti(x) else np.exp(x)


def log(x):
    return _taichi().log(x) if _is_ti(x) else np.log(x)


def absolute(x):
    return _taichi().abs(x) if _is_ti(x) else np.abs(x)


def maximum(a, b):
    return _taichi().max(a, b) if _is_ti(a, b) else np.maximum(a, b)


def minimum(a, b):
    return _taichi().min(a, b) if _is_ti(a, b) else np.minimum(a, b)


def local(x):
    """x as a value of its own: inside a kernel, a new local variable holding x; on the host, x.

    Inside a kernel a formula's ``y = f(x)`` binds a Python name to a Taichi expression, not to a
    variable, so every later use of y copies y's whole expression tree into the kernel, and a
    chain of reuses grows the kernel's code geometrically; the compiler's common-subexpression
    pass merges the copies again, at a large cost in compile time. A formula wraps each
    intermediate it reuses in ``local`` so that it is computed once and read where it is used
    (docs/speed.md, "Compiling"). A tuple gets each of its items made local. On numpy values and
    floats it is the identity.
    """
    if isinstance(x, tuple):
        return tuple(local(v) for v in x)
    return _taichi().lang.impl.expr_init(x) if _is_ti(x) else x
