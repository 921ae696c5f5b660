"""What a peer adapter is: the :class:`PeerAdapter` Protocol, its one version function and its per-state decorator.

A peer adapter (``phasescrew.peers.<name>``) is a module that follows the implementation protocol
(:mod:`.implementation`) with a few more facts of its own, the :class:`PeerAdapter` Protocol (mypy checks every
adapter module against it, :mod:`phasescrew.peers.adapters`):

* ``PEER``: its row name; ``PACKAGE``: the PyPI distribution it measures; ``peer_version()``: that
  distribution's installed version (:func:`peer_version`, the one way it is read: an ImportError naming the
  package when a module it needs is missing);
* ``prepare(chain)``: the peer's model of the chain, once per robot (a state object with the ``chain``);
* its quantity functions, each written for **one state** (the peers' APIs take one state at a time) and
  made the protocol's batched function by :func:`per_state`: the loop over the states, the shape checks of
  the inputs and the stacking of the outputs are written once, here;
* its declared conventions, read as every implementation's (:class:`~.implementation.Declared`):
  ``DTYPE``, ``KNOWN_BEHAVIOURS``, ``formats``, the ``derivative_*`` declarations, ``READING``.
"""

from __future__ import annotations

import functools
import importlib
import importlib.util
from collections.abc import Callable
from typing import TYPE_CHECKING, Any, Protocol, cast

import numpy as np

from .quantities import BY_NAME

if TYPE_CHECKING:
    from ..model.record import Chain

__all__ = ["PeerAdapter", "PeerState", "PerState", "peer_version", "require", "per_state", "as_states",
           "stack_states"]


class PeerState(Protocol):
    """What :func:`per_state` needs of an adapter's state: the chain it was prepared for."""

    chain: Chain


class PerState(Protocol):
    """What :func:`per_state` makes of an adapter's function of one state: the batched function, with the function
    of one state as ``.one``."""

    one: Callable[..., Any]

    def __call__(self, state: Any, *arrays: Any) -> np.ndarray: ...


class PeerAdapter(Protocol):
    """A peer adapter module, for type checkers (module docstring)."""

    PEER: str
    PACKAGE: str
    batched: bool

    def peer_version(self) -> str: ...
    def prepare(self, chain: Chain, /) -> Any: ...


def require(module: str, package: str) -> Any:
    """Import ``module`` of the PyPI ``package``; an ImportError says which package to install."""
    try:
        return importlib.import_module(module)
    except ImportError as exc:
        raise ImportError(f"{module} is not importable ({exc}); install the PyPI package {package!r}") from exc


def peer_version(package: str, *needs: str | tuple[str, str], find_only: bool = False, hint: str = "") -> str:
    """The installed version of the PyPI distribution ``package`` (what a report names), once every module of
    ``needs`` is there: ``"module"`` (a module of ``package``) or ``("module", "its package")``.

    The modules are imported (:func:`require`), or with ``find_only`` only found (the engines whose import
    takes seconds or compiles kernels: JAX, Warp, Genesis); a missing one is an ImportError naming the package
    to install (``hint`` added to the sentence).
    """
    for need in needs:
        module, owner = (need, package) if isinstance(need, str) else need
        if not find_only:
            require(module, owner)
        elif importlib.util.find_spec(module) is None:
            raise ImportError(f"{module} is not importable; install the PyPI package {owner!r}{hint}")
    from importlib import metadata             # 10 ms of email and zipfile modules: only when a peer is declared
    try:
        return metadata.version(package)
    except metadata.PackageNotFoundError as exc:
        raise ImportError(f"the PyPI package {package!r} is not installed; install it{hint}") from exc


def as_states(x: Any, size: int, what: str = "q") -> np.ndarray:
    """``x`` as a float ``(B, size)`` array (a single state ``(size,)`` becomes ``(1, size)``)."""
    a = np.asarray(x, dtype=float)
    if a.ndim == 1:
        a = a[None, :]
    if a.ndim != 2 or a.shape[1] != size:
        raise ValueError(f"{what} must have shape (B, {size}), got {np.shape(x)}")
    return a


def stack_states(fn: Callable[..., Any], *arrays: np.ndarray, shape: tuple[int, ...]) -> np.ndarray:
    """``fn(x_b, y_b, ...)`` for every state ``b`` of the ``(B, n)`` arrays, stacked to ``(B,) + shape``: the one
    loop over the states of the peers' per-state APIs."""
    B = arrays[0].shape[0]
    out = np.empty((B,) + tuple(shape))
    for b in range(B):
        out[b] = np.reshape(fn(*(a[b] for a in arrays)), shape)
    return out


def per_state(function: Callable[..., Any]) -> PerState:
    """The protocol's batched quantity function of an adapter's function of one state.

    ``function(state, *arrays)`` is named after a registry quantity (``mass_matrix``, ``dtau_dq``, ...) and
    takes that quantity's arguments (:data:`~.quantities.ARGUMENTS`) for one state, ``q`` ``(nq,)`` and the
    others ``(nv,)`` of ``state.chain``; it returns one state's value (anything that reshapes to the
    registry's shape). The result takes ``(B, n)`` arrays (or one state ``(n,)``), checks their sizes and
    returns ``(B,) + shape`` float64 (:func:`stack_states`). The function of one state stays reachable as
    ``.one`` (an adapter composing its quantities calls it).
    """
    spec = BY_NAME[function.__name__]

    @functools.wraps(function)
    def batched(state: PeerState, *arrays: Any) -> np.ndarray:
        chain = state.chain
        given = [as_states(x, chain.nq if a == "q" else chain.nv, a) for a, x in zip(spec.arguments, arrays)]
        shape = spec.result_shape(1, chain.dof)[1:]
        return stack_states(lambda *one: function(state, *one), *given, shape=shape)

    batched.one = function  # type: ignore[attr-defined]
    return cast(PerState, batched)
