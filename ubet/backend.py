"""A tiny array shim so that the physics is written once and runs on NumPy, torch, JAX or
PyTensor.

The physics modules never import numpy or pytensor for arithmetic; they call ``xp.sin``,
``xp.where`` and so on, where ``xp`` comes from :func:`namespace`. NumPy is the default; when any
argument is a PyTensor variable the PyTensor namespace is used, so the same function builds a
symbolic graph that the calibration's NUTS sampler can differentiate. On JAX arrays (or the
tracers of ``jax.jit``) the JAX namespace is used, so that XLA compiles the whole model into
fused loops; there nothing may depend on the data's values at trace time, so the root solve
keeps its arrays' shapes (:func:`_newton_bisect`) and its checks are recorded with
``jax.experimental.checkify`` and raised after the compiled call (:func:`run_checked`).

The one operation that is not elementwise algebra is the root of the induced-velocity equation
(Eq. 1-2). :func:`solve_root` finds it numerically with NumPy; on PyTensor it evaluates the same
NumPy solve inside an Op (no gradient) and takes one Newton step in the graph from that root,
which leaves the value unchanged and gives exactly the implicit-function-theorem gradient
``d phi / d p = -(dg/dp) / (dg/dphi)``.
"""

from __future__ import annotations

import functools
import types

import numpy as np

__all__ = [
    "namespace",
    "is_symbolic",
    "is_backend_value",
    "solve_root",
    "NUMPY",
    "ConvergenceError",
    "jax_modules",
    "single_threaded_xla",
    "run_checked",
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
    check=lambda ok, error, message, *values: _check_now(ok, error, message, values),
    pi=np.pi,
)


def _check_now(ok, error, message, values):
    """Raise ``error(message.format(*values))`` unless ``ok`` (NumPy and torch: at once)."""
    if not bool(ok):
        raise error(message.format(*(float(v) for v in values)))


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
        check=NUMPY.check,
        pi=np.pi,
    )


def single_threaded_xla():
    """Eigen's kernels (matrix products, e.g. the dense mass matrix's) single-threaded in XLA's
    CPU backend (``--xla_cpu_multi_thread_eigen=false``; by default multi-threaded), so that
    each chain is one thread, as a PyMC chain is one process, and the JAX forward model one
    thread like the NumPy one: threads that split one small kernel between busy cores are the
    oversubscription cliff of the speed issue. Only effective before jax starts its backend, so
    it is set before jax is imported; a value the user gave is kept."""
    import os

    flags = os.environ.get("XLA_FLAGS", "")
    if "xla_cpu_multi_thread_eigen" not in flags:
        os.environ["XLA_FLAGS"] = f"{flags} --xla_cpu_multi_thread_eigen=false".strip()


def jax_modules():
    """``(jax, jax.numpy)`` set up for the physics: the XLA thread flag of
    :func:`single_threaded_xla` (when jax was not imported yet) and float64 arrays
    (``jax_enable_x64``; the physics is checked to 1e-12, which float32 cannot meet). The one
    place where jax is configured; ImportError when jax is not installed."""
    import sys

    if "jax" not in sys.modules:
        single_threaded_xla()
    import jax
    import jax.numpy as jnp

    if not jax.config.jax_enable_x64:
        jax.config.update("jax_enable_x64", True)
    return jax, jnp


#: the error classes of the checks recorded under jax, by name (see run_checked)
_CHECKED_ERRORS: dict[str, type] = {}


def _jax_check(ok, error, message, *values):
    """Record a check in the traced function (``checkify``): raised by :func:`run_checked`."""
    from jax.experimental import checkify

    _CHECKED_ERRORS[error.__name__] = error
    checkify.check(ok, f"{error.__name__}: {message}", *values)


def run_checked(fn, *args):
    """Call ``fn``, a ``jax.jit`` of ``checkify.checkify(f)``, and raise the error of the first
    failed :func:`namespace` ``check`` in ``f`` (as the class it named, e.g.
    :class:`ConvergenceError`), or return ``f``'s value."""
    err, out = fn(*args)
    message = err.get()
    if message is not None:
        name, _, text = message.partition(": ")
        error = _CHECKED_ERRORS.get(name, RuntimeError)
        raise error(text.split(" (`check` failed)")[0].strip())
    return out


@functools.cache
def _jax_namespace():
    jax, jnp = jax_modules()

    def take_along_axis(a, i, axis):
        return jnp.take_along_axis(jnp.broadcast_to(a, i.shape[:-1] + a.shape[-1:]), i, axis)

    def once(fn):
        """``fn`` computed once per element and stored. XLA's CPU fusion otherwise recomputes a
        costly function inside every fused loop that uses its value (the forward model's 3 sines
        and 3 cosines became 76 and 38, 2.5x the NumPy time), and it drops
        ``optimization_barrier`` before fusing; the branches of a ``cond`` on a value it cannot
        know at compile time are not fused into their users. Both branches are ``fn``, so the
        predicate (the first element equals itself: False only for NaN) does not matter."""

        def stored(*args):
            first = jnp.ravel(args[0])[0]
            return jax.lax.cond(first == first, fn, fn, *args)

        return stored

    return types.SimpleNamespace(
        name="jax",
        sin=once(jnp.sin),
        cos=once(jnp.cos),
        sqrt=once(jnp.sqrt),
        abs=jnp.abs,
        sign=jnp.sign,
        arctan=once(jnp.arctan),
        arctan2=once(jnp.arctan2),
        arcsin=once(jnp.arcsin),
        max=jnp.max,
        amax=lambda x, axis, keepdims=False: jnp.max(x, axis=axis, keepdims=keepdims),
        clip=jnp.clip,
        where=jnp.where,
        sum=lambda x, axis=None, keepdims=False: jnp.sum(x, axis=axis, keepdims=keepdims),
        stack=lambda xs, axis=0: jnp.stack(list(xs), axis=axis),
        floor=jnp.floor,
        linspace=jnp.linspace,
        take_along_axis=take_along_axis,
        to_int=lambda x: x.astype(jnp.int64),
        check=_jax_check,
        while_loop=jax.lax.while_loop,
        pi=np.pi,
    )


def _kind(x) -> str:
    module = type(x).__module__
    if module.startswith("pytensor"):
        return "pytensor"
    if module.startswith("torch"):
        return "torch"
    if module.startswith(("jax", "jaxlib")):
        return "jax"
    return "numpy"


def is_symbolic(x) -> bool:
    """True for a PyTensor variable (without importing pytensor when it is not loaded)."""
    return _kind(x) == "pytensor"


def is_backend_value(x) -> bool:
    """True for a PyTensor variable, a torch tensor or a JAX array (values a sampler, autograd
    or ``jax.jit`` traces)."""
    return _kind(x) != "numpy"


def namespace(*values):
    """The array namespace for ``values``: PyTensor if any is symbolic, else torch if any is a
    torch tensor, else JAX if any is a JAX array or tracer, else NumPy. Mixing PyTensor, torch
    and JAX is an error."""
    kinds = {_kind(v) for v in values} - {"numpy"}
    if len(kinds) > 1:
        raise TypeError(f"cannot mix {' and '.join(sorted(kinds))} values in one expression")
    if "pytensor" in kinds:
        return _pytensor_namespace()
    if "torch" in kinds:
        return _torch_namespace()
    if "jax" in kinds:
        return _jax_namespace()
    return NUMPY


def _newton_bisect(residual, lo, hi, x0, params, tol, max_iter, label="root solve", active=None):
    """Safeguarded Newton (``rtsafe``) on ``[lo, hi]`` with ``residual(lo) > 0 > residual(hi)``.

    Elementwise and vectorised over NumPy arrays, torch tensors or JAX arrays;
    ``residual(x, *params)`` returns ``(g, dg/dx)``. A Newton step that leaves the bracket or
    does not halve the previous step is replaced by bisection, so every element converges. On
    NumPy and torch only unconverged elements are evaluated again; on JAX (whose compiled
    arrays keep their shapes) every element is stepped until all have converged
    (:func:`_newton_bisect_all`; ``active``, JAX only: the elements to solve, the others keep
    ``x0``). Raises :class:`ConvergenceError` when an element's last step
    is not below ``tol`` after ``max_iter`` steps.
    """
    xp = namespace(x0, *params)
    if xp.name == "jax":
        return _newton_bisect_all(residual, lo, hi, x0, params, tol, max_iter, label, xp, active)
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
        xn, los, his, dx = _rtsafe_step(residual, xs, los, his, dxo, sub, xp)
        if idx is None:
            x, lo_a, hi_a, step_old = xn, los, his, dx
            idx = xp.flatnonzero(dx >= tol)
        else:
            x[idx], lo_a[idx], hi_a[idx], step_old[idx] = xn, los, his, dx
            idx = idx[dx >= tol]
        if idx.shape[0] == 0:
            return x.reshape(x0.shape)
    raise ConvergenceError(
        f"{label} did not converge to {tol:g} in {max_iter} iterations for "
        f"{int(idx.shape[0])} of {n} elements"
    )


def _rtsafe_step(residual, x, lo, hi, step_old, params, xp):
    """One step of :func:`_newton_bisect`: the new iterate, bracket and step size."""
    g, dg = residual(x, *params)
    pos = g > 0
    lo = xp.where(pos, x, lo)
    hi = xp.where(pos, hi, x)
    newton = x - g / xp.where(dg == 0, 1e-300, dg)
    ok = (newton >= lo) & (newton <= hi) & (xp.abs(2.0 * g) < xp.abs(step_old * dg))
    xn = xp.where(ok, newton, 0.5 * (lo + hi))
    xn = xp.where(g == 0, x, xn)
    return xn, lo, hi, xp.abs(xn - x)


#: on JAX, the share of the elements that are gathered and solved apart once no more than it
#: are left unconverged (a smaller share costs fewer evaluations per step on the stragglers)
FEW_UNCONVERGED = 1 / 16


def _newton_bisect_all(residual, lo, hi, x0, params, tol, max_iter, label, xp, active=None):
    """:func:`_newton_bisect` on JAX, whose compiled arrays keep their shapes: an element keeps
    its values once its step was below ``tol`` (as NumPy drops it from the unconverged ones).
    Every element is stepped while more than :data:`FEW_UNCONVERGED` of them are unconverged;
    then the unconverged ones (at most that many, a fixed size) are gathered, stepped until all
    have converged or ``max_iter`` steps were taken in all, and put back. The check that all
    converged is raised after the compiled call (:func:`run_checked`). NaN steps count as not
    converged. ``active``: the elements to solve (the others keep ``x0``); all by default."""
    jax, jnp = jax_modules()
    x = x0
    for p in params:  # every element of the broadcast parameters
        x = x + 0.0 * p if getattr(p, "ndim", 0) else x
    shape, n = x.shape, int(np.prod(x.shape))
    full = [jnp.broadcast_to(p, shape).reshape(-1) if getattr(p, "ndim", 0) else p for p in params]
    x = x.reshape(-1)
    width = x * 0.0 + (hi - lo)
    if active is not None:  # a step of 0 leaves an element as it is
        width = xp.where(active.reshape(-1), width, 0.0)

    def step(params):
        def advance(carry):
            i, *old = carry
            new = _rtsafe_step(residual, *old[:3], old[3], params, xp)
            going = ~(old[3] < tol)
            return (i + 1, *(xp.where(going, a, b) for a, b in zip(new, old)))

        return advance

    def left(dx):
        return xp.sum(~(dx < tol))

    few = max(1, int(n * FEW_UNCONVERGED))
    # (steps taken, x, bracket, last step: the bracket's width before the first)
    carry = (0, x, x * 0.0 + lo, x * 0.0 + hi, width)
    carry = xp.while_loop(lambda c: (c[0] < max_iter) & (left(c[4]) > few), step(full), carry)
    i, x, lo_a, hi_a, dx = carry
    idx = jnp.nonzero(~(dx < tol), size=few, fill_value=n)[0]  # n: no element (padding)

    def gather(a):
        return a.at[idx].get(mode="fill", fill_value=0.0)

    sub = [gather(p) if getattr(p, "ndim", 0) else p for p in full]
    part = (i, gather(x), gather(lo_a), gather(hi_a), xp.where(idx < n, gather(dx), 0.0))
    part = xp.while_loop(lambda c: (c[0] < max_iter) & ~(xp.max(c[4]) < tol), step(sub), part)
    x, dx = (a.at[idx].set(b, mode="drop") for a, b in ((x, part[1]), (dx, part[4])))
    xp.check(
        left(dx) == 0,
        ConvergenceError,
        f"{label} did not converge to {tol:g} in {max_iter} iterations for "
        "{} of " + f"{n} elements",
        left(dx),
    )
    return x.reshape(shape)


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
