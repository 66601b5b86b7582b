"""A tiny array shim so that the physics is written once and runs on NumPy or PyTensor.

The physics modules never import numpy or pytensor for arithmetic; they call ``xp.sin``,
``xp.where`` and so on, where ``xp`` comes from :func:`namespace`. NumPy is the default; when any
argument is a PyTensor variable the PyTensor namespace is used, so the same function builds a
symbolic graph that the calibration's NUTS sampler can differentiate.

The one operation that is not elementwise algebra is the root of the induced-velocity equation
(Eq. 1-2). :func:`solve_root` finds it numerically with NumPy; on PyTensor it evaluates the same
NumPy solve inside an Op (no gradient) and takes one Newton step in the graph from that root,
which leaves the value unchanged and gives exactly the implicit-function-theorem gradient
``d phi / d p = -(dg/dp) / (dg/dphi)``.
"""

from __future__ import annotations

import types

import numpy as np

__all__ = [
    "namespace",
    "is_symbolic",
    "is_backend_value",
    "solve_root",
    "NUMPY",
    "ConvergenceError",
]


class ConvergenceError(RuntimeError):
    """A bracketed root solve did not reach its tolerance."""


NUMPY = types.SimpleNamespace(
    name="numpy",
    sin=np.sin,
    cos=np.cos,
    sqrt=np.sqrt,
    abs=np.abs,
    sign=np.sign,
    arctan=np.arctan,
    arctan2=np.arctan2,
    arcsin=np.arcsin,
    max=np.max,
    amax=lambda x, axis, keepdims=False: np.max(x, axis=axis, keepdims=keepdims),
    clip=np.clip,
    where=np.where,
    sum=lambda x, axis=None, keepdims=False: np.sum(x, axis=axis, keepdims=keepdims),
    stack=lambda xs, axis=0: np.stack(xs, axis=axis),
    flatnonzero=np.flatnonzero,
    floor=np.floor,
    linspace=np.linspace,
    take_along_axis=np.take_along_axis,
    to_int=lambda x: x.astype(np.int64),
    pi=np.pi,
)


def _pytensor_namespace():
    import pytensor.tensor as pt

    return types.SimpleNamespace(
        name="pytensor",
        sin=pt.sin,
        cos=pt.cos,
        sqrt=pt.sqrt,
        abs=pt.abs,
        sign=pt.sign,
        arctan=pt.arctan,
        arctan2=pt.arctan2,
        arcsin=pt.arcsin,
        max=pt.max,
        amax=lambda x, axis, keepdims=False: pt.max(x, axis=axis, keepdims=keepdims),
        clip=pt.clip,
        floor=pt.floor,
        where=pt.switch,
        sum=lambda x, axis=None, keepdims=False: pt.sum(x, axis=axis, keepdims=keepdims),
        stack=lambda xs, axis=0: pt.stack(xs, axis=axis),
        pi=np.pi,
    )


def _torch_namespace():
    import torch

    def where(cond, a, b):
        if not isinstance(a, torch.Tensor) and not isinstance(b, torch.Tensor):
            a = torch.as_tensor(a, dtype=torch.float64)
        return torch.where(cond, a, b)

    return types.SimpleNamespace(
        name="torch",
        sin=torch.sin,
        cos=torch.cos,
        sqrt=torch.sqrt,
        abs=torch.abs,
        sign=torch.sign,
        arctan=torch.atan,
        arctan2=torch.atan2,
        arcsin=torch.asin,
        max=torch.max,
        amax=lambda x, axis, keepdims=False: torch.amax(x, dim=axis, keepdim=keepdims),
        clip=torch.clamp,
        where=where,
        sum=lambda x, axis=None, keepdims=False: (
            torch.sum(x) if axis is None else torch.sum(x, dim=axis, keepdim=keepdims)
        ),
        stack=lambda xs, axis=0: torch.stack(list(xs), dim=axis),
        flatnonzero=lambda m: torch.nonzero(m.reshape(-1)).reshape(-1),
        floor=torch.floor,
        linspace=lambda a, b, n: torch.linspace(a, b, n, dtype=torch.float64),
        take_along_axis=lambda a, i, axis: torch.gather(a, axis, i),
        to_int=lambda x: x.long(),
        pi=np.pi,
    )


def _kind(x) -> str:
    module = type(x).__module__
    if module.startswith("pytensor"):
        return "pytensor"
    if module.startswith("torch"):
        return "torch"
    return "numpy"


def is_symbolic(x) -> bool:
    """True for a PyTensor variable (without importing pytensor when it is not loaded)."""
    return _kind(x) == "pytensor"


def is_backend_value(x) -> bool:
    """True for a PyTensor variable or a torch tensor (values a sampler or autograd traces)."""
    return _kind(x) != "numpy"


def namespace(*values):
    """The array namespace for ``values``: PyTensor if any is symbolic, else torch if any is a
    torch tensor, else NumPy. Mixing torch and PyTensor is an error."""
    kinds = {_kind(v) for v in values}
    if {"pytensor", "torch"} <= kinds:
        raise TypeError("cannot mix PyTensor variables and torch tensors in one expression")
    if "pytensor" in kinds:
        return _pytensor_namespace()
    if "torch" in kinds:
        return _torch_namespace()
    return NUMPY


def _newton_bisect(residual, lo, hi, x0, params, tol, max_iter):
    """Safeguarded Newton (``rtsafe``) on ``[lo, hi]`` with ``residual(lo) > 0 > residual(hi)``.

    Elementwise and vectorised over NumPy arrays or torch tensors; ``residual(x, *params)``
    returns ``(g, dg/dx)``. A Newton step that leaves the bracket or does not halve the previous
    step is replaced by bisection, so every element converges; only unconverged elements are
    evaluated again.
    """
    xp = namespace(x0, *params)
    x = x0.reshape(-1) + 0.0
    n = x.shape[0]
    full = [
        p.reshape(-1) if getattr(p, "ndim", 0) and p.reshape(-1).shape[0] == n else p
        for p in (_broadcast(p, x0, xp) for p in params)
    ]
    lo_a, hi_a = x * 0.0 + lo, x * 0.0 + hi
    step_old = x * 0.0 + (hi - lo)
    idx = None
    for _ in range(max_iter):
        sub = full if idx is None else [p[idx] if _is_full(p, n) else p for p in full]
        xs = x if idx is None else x[idx]
        los = lo_a if idx is None else lo_a[idx]
        his = hi_a if idx is None else hi_a[idx]
        dxo = step_old if idx is None else step_old[idx]
        g, dg = residual(xs, *sub)
        pos = g > 0
        los = xp.where(pos, xs, los)
        his = xp.where(pos, his, xs)
        newton = xs - g / xp.where(dg == 0, 1e-300, dg)
        ok = (newton >= los) & (newton <= his) & (xp.abs(2.0 * g) < xp.abs(dxo * dg))
        xn = xp.where(ok, newton, 0.5 * (los + his))
        xn = xp.where(g == 0, xs, xn)
        dx = xp.abs(xn - xs)
        if idx is None:
            x, lo_a, hi_a, step_old = xn, los, his, dx
            idx = xp.flatnonzero(dx >= tol)
        else:
            x[idx], lo_a[idx], hi_a[idx], step_old[idx] = xn, los, his, dx
            idx = idx[dx >= tol]
        if idx.shape[0] == 0:
            return x.reshape(x0.shape)
    raise ConvergenceError(
        f"root solve did not converge to {tol:g} in {max_iter} iterations for "
        f"{int(idx.shape[0])} of {n} elements"
    )


def _broadcast(p, like, xp):
    shape = getattr(p, "shape", ())
    if len(shape) == 0 or tuple(shape) == tuple(like.shape):
        return p
    if xp.name == "torch":
        return p.expand(like.shape).contiguous() if hasattr(p, "expand") else p
    return np.broadcast_to(p, like.shape)


def _is_full(p, n):
    return getattr(p, "ndim", 0) > 0 and p.shape[0] == n


def solve_root(residual, lo, hi, solver, params):
    """Root of ``residual(x, *params)[0] = 0`` per element, on NumPy, torch or PyTensor.

    ``solver(*params)`` finds the root numerically on NumPy arrays or torch tensors without
    gradients; ``residual`` (written against the shim) returns ``(g, dg/dx)``. For PyTensor the
    solver runs inside an Op with no gradient and one Newton step in the graph gives the value
    and the implicit-function gradient; torch tensors that require gradients get the same
    treatment through autograd. ``lo``, ``hi`` bound the root (for the Op's bookkeeping).
    """
    xp = namespace(*params)
    if xp.name == "torch" and any(getattr(p, "requires_grad", False) for p in params):
        import torch

        with torch.no_grad():
            x = solver(*[p.detach() if isinstance(p, torch.Tensor) else p for p in params])
        g, dg = residual(x, *params)
        return x - g / dg
    if xp.name != "pytensor":
        return solver(*params)
    import pytensor.gradient
    import pytensor.tensor as pt

    params = [pt.as_tensor_variable(p) for p in params]
    x = pytensor.gradient.disconnected_grad(_RootOp(solver, float(lo), float(hi))(*params))
    g, dg = residual(x, *params)
    return x - g / dg


def _make_root_op_class():
    import pytensor.tensor as pt
    from pytensor.graph.basic import Apply
    from pytensor.graph.op import Op

    class RootOp(Op):
        """Numerical root of a NumPy solver as a PyTensor Op (value only; see solve_root)."""

        __props__ = ("solver", "lo", "hi")

        def __init__(self, solver, lo, hi):
            self.solver, self.lo, self.hi = solver, lo, hi

        def make_node(self, *params):
            ndim = max(p.ndim for p in params)
            out = pt.tensor(dtype="float64", shape=(None,) * ndim)
            return Apply(self, list(params), [out])

        def perform(self, node, inputs, outputs):
            shape = np.broadcast_shapes(*[np.shape(p) for p in inputs])
            arrays = [np.asarray(p, dtype=float) for p in inputs]
            outputs[0][0] = np.array(np.broadcast_to(self.solver(*arrays), shape), dtype=float)

    return RootOp


def _RootOp(*args):
    global _ROOT_OP_CLASS
    if _ROOT_OP_CLASS is None:
        _ROOT_OP_CLASS = _make_root_op_class()
    return _ROOT_OP_CLASS(*args)


_ROOT_OP_CLASS = None
