"""The implementation protocol: what :func:`~phasescrew.validate` calls, and how it imports and calls it.

An implementation is one of

* a module or any object whose attributes carry some of the names of
  :data:`QUANTITIES`; each is called as phasescrew's own function of that
  name, ``name(chain, *states)``;
* the same with a ``prepare(chain)`` function: it is called once per robot
  and what it returns (a model built from ``chain.urdf_text``, a cache, ...)
  is passed to the functions in place of the chain, ``name(state, *states)``;
* a class: it is constructed once per robot as ``cls(chain)`` (or ``cls()``
  when its constructor takes no argument) and its methods are called
  ``instance.name(chain, *states)``.

The functions and their shapes (batched over ``B`` states)::

    mass_matrix(chain, q)                  -> (B, dof, dof)   M(q), eqs. 34-35
    gravity_torque(chain, q)               -> (B, dof)        g(q), eqs. 40-41
    coriolis_matrix(chain, q, v)           -> (B, dof, dof)   C with dM/dt = C + C^T
    inverse_dynamics(chain, q, v, a)       -> (B, dof)        tau, eq. 41
    bias_force(chain, q, v)                -> (B, dof)        C v + g (Pinocchio's nonLinearEffects)
    forward_dynamics(chain, q, v, tau)     -> (B, dof)        M^-1 (tau - C v - g) (Pinocchio's aba)
    kinetic_energy(chain, q, v)            -> (B,)            eq. 35
    potential_energy(chain, q)             -> (B,)            eq. 36, E_p = -sum m g.c (Pinocchio's zero)
    momentum(chain, q, v)                  -> (B, dof)        p = M v, eq. A4
    momentum_rate(chain, q, p, tau)        -> (B, dof)        eq. 48
    dH_dq(chain, q, p)                     -> (B, dof)        eq. 47
    dH_dp(chain, q, p)                     -> (B, dof)        eqs. 43, 46
    hamiltonian(chain, q, p)               -> (B,)            eq. 42
    space_jacobian(chain, q)               -> (B, 6, dof)     (w; v) columns at the world origin
    total_momentum(chain, q, v)            -> (B, 6)          sum_j P_j at the origin, (angular; linear)

The frame-level and centroidal functions (:mod:`phasescrew.engine.numpy.frames`, :mod:`phasescrew.engine.numpy.centroidal`;
frames are URDF link names, references ``"LOCAL"``, ``"WORLD"``, ``"LOCAL_WORLD_ALIGNED"``, kinds ``"spatial"``,
``"classical"``; each called once per frame of the run's frame set and stacked on axis 1, or once with the list of
names when the implementation sets ``frame_lists = True``)::

    frame_poses(chain, q, frames=names)                     -> (B, n_f, 4, 4) world poses of those frames
    frame_velocity(chain, q, v, frame, reference)           -> (B, 6)         the frame's twist
    frame_jacobian(chain, q, frame, reference)              -> (B, 6, dof)    rows (w; v)
    frame_jacobian_dot_v(chain, q, v, frame, reference)     -> (B, 6)         dJ/dt v
    frame_acceleration(chain, q, v, a, frame, reference, kind) -> (B, 6)      spatial or classical
    center_of_mass(chain, q) -> (B, 3); com_jacobian(chain, q) -> (B, 3, dof);
    centroidal_momentum_matrix(chain, q) -> (B, 6, dof); centroidal_momentum(chain, q, v) -> (B, 6);
    centroidal_momentum_rate(chain, q, v, a) -> (B, 6);
    centroidal_derivatives(chain, q, v, a) -> (dh_dq, dhdot_dq, dhdot_dv, dhdot_da), (B, 6, dof) each

(the facts of each come from :mod:`phasescrew.contract.quantities`). ``chain``
is a :class:`~phasescrew.Chain` (``chain.urdf_text`` and ``chain.joint_names``
are what another library needs to build its own model); every axis of size
``dof`` follows ``chain.joint_names``; continuous joints take an angle. An
implementation whose functions take one state at a time sets the attribute
``batched = False``; they are then called per state with ``(dof,)`` arrays.
Missing names are reported as skipped, and so is a quantity whose function
(or ``prepare``) raises ``NotImplementedError`` (the implementation cannot
represent this robot: the message is the reason); a function that raises
anything else, or returns the wrong shape, is an ``error`` with the message.

The momentum-side inputs are ``p = M_ref v`` with Pinocchio's ``M``, so that
``dH_dp`` is compared with ``M_ref^-1 p``, ``dH_dq`` with
``g - C(q, v_p)^T v_p`` and ``hamiltonian`` with ``E_k(q, v_p) + E_p(q)``,
all Pinocchio's at ``v_p = M_ref^-1 p``. The quantities that solve
``M v = p`` are bounded by about ``cond(M) eps`` for any implementation; each
report gives the largest ``cond(M)`` over its states.

:func:`load_implementation` **imports and runs the named code**: a module
named on the command line is executed with the user's rights, like any
``python -m``; name only code you trust.
"""

from __future__ import annotations

import functools
import importlib
import inspect
import os
import re
import sys
import tempfile
import types
from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from .._proc.signals import code_interrupts
from ..contract.implementation import Declared, Implementation, QuantityFunction
from ..contract.quantities import ALL_NAMES, ARGUMENTS, BY_NAME, HAMILTONIAN, NAMES
from ..errors import ImplementationError, SetupError

__all__ = ["QUANTITIES", "HAMILTONIAN", "ARGUMENTS", "Implementation", "Declared", "load_implementation",
           "implementation_label", "provided", "bind", "Bound", "call", "exception_text", "QuantityFunction"]

#: The API names compared, in report order.
QUANTITIES = NAMES


#: The package of the peers' adapters: a bare name among its ``PEERS`` names one (``"rtb"``: ``phasescrew.peers.rtb``).
PEER_PACKAGE = "phasescrew.peers"


def peer_names() -> tuple[str, ...]:
    """The peers' short names (``phasescrew.peers.PEERS``; importing that package imports no peer)."""
    return tuple(importlib.import_module(PEER_PACKAGE).PEERS)


def _import(spec: str, module_name: str, peers: tuple = ()):
    """Import ``module_name`` with the current folder on ``sys.path`` (as ``python -m`` would).

    ``peers``: the peers' short names, said in the error when a bare name is neither one nor a module.
    """
    if not module_name or module_name.startswith(".") or not all(p.isidentifier() for p in module_name.split(".")):
        raise ImplementationError(f"implementation {spec!r}: {module_name!r} is not an absolute module name "
                                  "(write package.module or package.module:attribute)")
    cwd = os.getcwd()
    if cwd not in sys.path and "" not in sys.path:
        sys.path.insert(0, cwd)
    try:
        return importlib.import_module(module_name)
    except ModuleNotFoundError as exc:
        missing = exc.name or module_name
        if module_name == missing or module_name.startswith(missing + "."):
            peer = (f"not a peer (the peers: {', '.join(peers)}) and " if peers and "." not in module_name else "")
            raise ImplementationError(
                f"implementation {spec!r}: {peer}no module named {missing!r} (looked in the current folder {cwd} and "
                "on sys.path: run from the folder that holds it, add that folder to PYTHONPATH, or pip install "
                "its package)") from None
        raise ImplementationError(f"implementation {spec!r}: importing {module_name!r} failed: "
                                  f"{exception_text(exc)}") from None
    except (Exception, SystemExit) as exc:  # noqa: BLE001 - its own code failed (or called sys.exit) while importing
        raise ImplementationError(f"implementation {spec!r}: importing {module_name!r} failed: "
                                  f"{exception_text(exc)}") from None


def provided(obj: Any) -> tuple[str, ...]:
    """The quantity names ``obj`` (a module, an object or a class) has as callables, in report order.

    Each quantity is the function of its registry name (a derivative too: ``dtau_dq(chain, q, v, a)``); a
    frame-level quantity is computed by its frame function (the registry's ``frame_call``:
    ``frame_jacobian_world`` is ``frame_jacobian(chain, q, frame, reference="WORLD")`` for each frame).
    """
    return tuple(k for k in ALL_NAMES if callable(getattr(obj, _function_name(k), None)))


def _function_name(name: str) -> str:
    """The function a quantity is computed by: its own name, or a frame-level quantity's frame function."""
    return (BY_NAME[name].frame_call or (name, ()))[0]


def _per_frame(function, name: str, options: tuple, lists: bool, context, *args, frames):
    """A frame-level quantity: ``function(context, *args, frame, **options)`` for each frame, stacked on axis 1 of the
    batch (axis 0 of one state); ``frame_poses`` is called once, ``function(context, q, frames=frames)``, and so is
    every frame function of an implementation that declares ``frame_lists = True`` (it takes a list of names and
    returns the frame axis itself, as phasescrew's engine)."""
    if name == "frame_poses":
        return function(context, *args, frames=list(frames))
    if lists:
        return np.asarray(function(context, *args, list(frames), **dict(options)), dtype=float)
    values = [np.asarray(function(context, *args, name, **dict(options)), dtype=float) for name in frames]
    batched = np.ndim(args[0]) > 1
    return np.stack(values, axis=1 if batched else 0)


def load_implementation(spec: str) -> Any:
    """Import ``"package.module"`` or ``"package.module:attribute"`` and check that it is an implementation.

    A class is returned as the class (:func:`bind` constructs it with each
    chain). Raises :class:`~phasescrew.errors.ImplementationError` with one
    line naming ``spec`` and the cause (not importable, no such attribute,
    not an implementation). A peer's short name (``"rtb"``, ``"drake"``, ...:
    :func:`peer_names`) is its adapter ``phasescrew.peers.<name>``, before any
    module of that name; a bare name that is neither says both. This imports
    and runs the named code.
    """
    module_name, _, attr = str(spec).partition(":")
    module_name = module_name.strip()
    peers = peer_names()
    if module_name in peers:
        module_name = f"{PEER_PACKAGE}.{module_name}"
    obj = _import(spec, module_name, peers)
    for part in filter(None, attr.split(".")):
        try:
            obj = getattr(obj, part)
        except AttributeError:
            raise ImplementationError(f"implementation {spec!r}: {module_name!r} has no attribute {attr!r}") from None
        except Exception as exc:  # noqa: BLE001 - a module __getattr__ or a property of its own that fails
            raise ImplementationError(f"implementation {spec!r}: reading {part!r} failed: "
                                      f"{exception_text(exc)}") from None
    try:
        names = provided(obj)
    except Exception as exc:  # noqa: BLE001 - reading its attributes runs its code (__getattr__, properties)
        raise ImplementationError(f"implementation {spec!r}: reading its functions failed: "
                                  f"{exception_text(exc)}") from None
    if not names:
        raise ImplementationError(f"implementation {spec!r}: not an implementation: it has none of the functions "
                                  f"{', '.join(QUANTITIES)}")
    return obj


def implementation_label(impl: Any) -> str:
    """The name of an implementation in reports: its module's name, or ``module.Class`` of a class or object."""
    if isinstance(impl, types.ModuleType):
        return impl.__name__
    if isinstance(impl, type):
        return f"{impl.__module__}.{impl.__qualname__}"
    cls = type(impl)
    return f"{cls.__module__}.{cls.__qualname__}"


@dataclass(frozen=True)
class Bound:
    """An implementation bound to one chain: ``functions[name](*states)`` (the context already passed), and what
    it declares (:class:`~phasescrew.contract.Declared`, read once, here)."""

    label: str
    functions: dict[str, Callable[..., Any]]
    declared: Declared = field(default_factory=Declared)
    unsupported: str | None = None      # why prepare(chain) said it cannot represent this robot

    @property
    def batched(self) -> bool:
        return self.declared.batched


def bind(implementation: Any, chain: Any) -> Bound:
    """Construct (a class) or prepare (``prepare(chain)``) the implementation for ``chain``.

    Its declarations (:meth:`Declared.of <phasescrew.contract.Declared.of>`) are read here, once: those of
    the implementation as given, and for a class those of the instance constructed. A constructor or
    ``prepare`` that raises ``NotImplementedError`` gives a :class:`Bound` with ``unsupported`` set (every
    quantity skipped with that reason); any other exception is an
    :class:`~phasescrew.errors.ImplementationError` naming the implementation, a ``KeyboardInterrupt`` or
    ``GeneratorExit`` its code raises included (:func:`phasescrew._proc.signals.code_interrupts`: only a real
    SIGINT interrupts).
    """
    label = implementation_label(implementation)
    names = provided(implementation)
    declared = Declared.of(implementation)
    try:
        with code_interrupts():      # its own KeyboardInterrupt/GeneratorExit is its failure; a signal is not
            if isinstance(implementation, type):
                obj, context = _construct(implementation, label, chain), chain
            elif declared.prepare is not None:
                obj, context = implementation, declared.prepare(chain)
            else:
                obj, context = implementation, chain
    except NotImplementedError as exc:
        return Bound(label, {}, declared,
                     unsupported=" ".join(str(exc).split()) or "not supported by the implementation")
    except (ImplementationError, SetupError):
        raise
    except (Exception, SystemExit) as exc:  # noqa: BLE001 - the implementation's failure, named, never a traceback
        how = "constructing it with the chain" if isinstance(implementation, type) else "prepare(chain)"
        raise ImplementationError(f"implementation {label}: {how} failed for robot {chain.name!r}: "
                                  f"{exception_text(exc)}") from None
    if obj is not implementation:
        declared = Declared.of(obj)             # an instance: what its constructor set counts too
    try:
        functions = {k: _bound_function(obj, k, context, declared.frame_lists) for k in names}
    except Exception as exc:  # noqa: BLE001 - a property of the instance that fails
        raise ImplementationError(f"implementation {label}: reading its functions failed for robot {chain.name!r}: "
                                  f"{exception_text(exc)}") from None
    return Bound(label, functions, declared)


def _bound_function(obj: Any, name: str, context: Any, lists: bool) -> Callable[..., Any]:
    """Quantity ``name`` of ``obj`` with its context passed: its function, or a frame-level quantity's frame
    function called per frame (:func:`_per_frame`)."""
    spec = BY_NAME[name]
    function = getattr(obj, _function_name(name))
    if spec.frame_call is None:
        return functools.partial(function, context)
    return functools.partial(_per_frame, function, *spec.frame_call, lists, context)


def _construct(cls: type, label: str, chain):
    """``cls(chain)``, or ``cls()`` for a class whose constructor takes no argument."""
    try:
        sig = inspect.signature(cls)
    except (TypeError, ValueError):          # no signature to read (a builtin): try it with the chain
        return cls(chain)
    for args in ((chain,), ()):
        try:
            sig.bind(*args)
        except TypeError:
            continue
        return cls(*args)
    raise ImplementationError(f"implementation {label}: its constructor needs arguments {sig} (phasescrew "
                              "constructs an implementation class with the Chain, or with no argument)")


def call(fn: QuantityFunction, args: tuple, batched: bool) -> np.ndarray:
    """``fn(*args)`` on the batch, or per state when the implementation is not batched; a ``KeyboardInterrupt``
    or ``GeneratorExit`` the implementation raises is an ordinary exception (its result), a signal is not."""
    with code_interrupts():
        if batched:
            return np.asarray(fn(*args), dtype=float)
        rows = [np.asarray(fn(*(x[s] for x in args)), dtype=float) for s in range(args[0].shape[0])]
        return np.stack(rows)


_TEMPORARY = re.compile(re.escape(tempfile.gettempdir().rstrip("/")) + r"/[^\s'\"]*")


def exception_text(exc: BaseException) -> str:
    """The harness's one-line form of an exception (reasons in reports, error messages): ``Type: message`` on one line; temporary file names (they differ every run) as ``<temporary file>``."""
    return _TEMPORARY.sub("<temporary file>", f"{type(exc).__name__}: " + " ".join(str(exc).split()))
