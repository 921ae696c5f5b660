"""What an implementation is and what it declares: the :class:`Implementation` Protocol and :class:`Declared`.

An implementation is a module, an object or a class with some of the registry's quantity functions
(:mod:`.quantities`; the table is in :mod:`phasescrew.compare.protocol`). Besides its functions it may
*declare* how it computes; every such declaration is one field of :class:`Declared`, read once
(:meth:`Declared.of`, by :func:`phasescrew.compare.protocol.bind` and by the comparison run that judges it) and
checked there, so that nothing downstream asks the implementation with ``getattr`` again:

==========================  ============================================================================
attribute                   field of :class:`Declared`
==========================  ============================================================================
``batched``                 ``batched`` (default ``True``: the functions take ``(B, n)`` arrays)
``prepare(chain)``          ``prepare`` (called once per robot; its result replaces the chain)
``frame_lists``             ``frame_lists`` (the frame functions take a list of frame names)
``DTYPE``                   ``dtype`` (the precision it computes in; ``None``: not declared)
``KNOWN_BEHAVIOURS``        ``known_behaviours`` (hypothesis id -> sentence: evidence for the diagnosis)
``derivative_method``       ``derivative_method`` (``"analytical"``, ``"autodiff"``, ``"finite_difference"``,
                            or a dict quantity -> one of them)
``derivative_step``         ``derivative_step`` (the finite differences' step; ``None``: ``sqrt(eps)``)
``derivative_scheme``       ``derivative_scheme`` (``"forward"`` or ``"central"``)
``derivative_coordinates``  ``derivative_coordinates`` (``"tangent"``, or ``"q"``: ``nq`` columns)
``formats``                 ``formats`` (the description formats it reads: ``("urdf",)`` by default)
``READING``                 ``reading`` (a peer that reads the file itself: its reading as a chain,
                            :class:`FileReading`; the diagnosis of its failing rows evaluates the reference
                            on it, :mod:`phasescrew.diagnosis.file_reading`)
==========================  ============================================================================

An object may also carry a ready ``DECLARED`` (a :class:`Declared`), which is then taken as it is (a wrapper
such as the conformance matrix's ``Guarded`` passes on its adapter's).
"""

from __future__ import annotations

import math
from collections.abc import Callable, Mapping
from dataclasses import dataclass, field
from typing import TYPE_CHECKING, Any, Protocol, runtime_checkable

import numpy as np

from ..errors import ImplementationError

if TYPE_CHECKING:
    from ..model.record import Chain

__all__ = ["Implementation", "QuantityFunction", "Declared", "FileReading", "METHODS", "SCHEMES", "COORDINATES",
           "FORMATS"]

#: The ways an implementation may declare its derivatives are computed.
METHODS = ("analytical", "autodiff", "finite_difference")
#: The finite-difference schemes a declared step is judged with.
SCHEMES = ("forward", "central")
#: The columns of ``q``-derivatives: tangent space (``nv``), or one per coordinate of ``q`` (``nq``).
COORDINATES = ("tangent", "q")
#: The description formats an implementation may read.
FORMATS = ("urdf", "mjcf")


@runtime_checkable
class Implementation(Protocol):
    """A complete implementation of the protocol, for type checkers (``phasescrew.Implementation``).

    The signatures of :mod:`phasescrew.compare.protocol`'s table: ``context`` is the
    :class:`~phasescrew.Chain` (or what ``prepare(chain)`` returned), the
    states are ``(B, nq)``/``(B, nv)`` arrays, each function returns the
    registry's shape. A class written against this protocol type-checks its
    methods; ``isinstance(x, Implementation)`` is true when ``x`` has every
    quantity. At run time a *partial* implementation (any subset, plus the
    declarations of :class:`Declared`) is accepted just the same:
    :func:`phasescrew.compare.protocol.provided` says which quantities it has, the others are
    reported as skipped.
    """

    def mass_matrix(self, context: Any, q: np.ndarray, /) -> np.ndarray: ...
    def gravity_torque(self, context: Any, q: np.ndarray, /) -> np.ndarray: ...
    def coriolis_matrix(self, context: Any, q: np.ndarray, v: np.ndarray, /) -> np.ndarray: ...
    def inverse_dynamics(self, context: Any, q: np.ndarray, v: np.ndarray, a: np.ndarray, /) -> np.ndarray: ...
    def bias_force(self, context: Any, q: np.ndarray, v: np.ndarray, /) -> np.ndarray: ...
    def forward_dynamics(self, context: Any, q: np.ndarray, v: np.ndarray, tau: np.ndarray, /) -> np.ndarray: ...
    def kinetic_energy(self, context: Any, q: np.ndarray, v: np.ndarray, /) -> np.ndarray: ...
    def potential_energy(self, context: Any, q: np.ndarray, /) -> np.ndarray: ...
    def momentum(self, context: Any, q: np.ndarray, v: np.ndarray, /) -> np.ndarray: ...
    def momentum_rate(self, context: Any, q: np.ndarray, p: np.ndarray, tau: np.ndarray, /) -> np.ndarray: ...
    def dH_dq(self, context: Any, q: np.ndarray, p: np.ndarray, /) -> np.ndarray: ...
    def dH_dp(self, context: Any, q: np.ndarray, p: np.ndarray, /) -> np.ndarray: ...
    def hamiltonian(self, context: Any, q: np.ndarray, p: np.ndarray, /) -> np.ndarray: ...
    def space_jacobian(self, context: Any, q: np.ndarray, /) -> np.ndarray: ...
    def total_momentum(self, context: Any, q: np.ndarray, v: np.ndarray, /) -> np.ndarray: ...
    def center_of_mass(self, context: Any, q: np.ndarray, /) -> np.ndarray: ...
    def com_jacobian(self, context: Any, q: np.ndarray, /) -> np.ndarray: ...
    def centroidal_momentum_matrix(self, context: Any, q: np.ndarray, /) -> np.ndarray: ...
    def centroidal_momentum(self, context: Any, q: np.ndarray, v: np.ndarray, /) -> np.ndarray: ...
    def centroidal_momentum_rate(self, context: Any, q: np.ndarray, v: np.ndarray, a: np.ndarray, /) -> np.ndarray: ...


#: The type of one quantity function of an implementation: ``fn(context, *states) -> numpy.ndarray``.
QuantityFunction = Callable[..., np.ndarray]


@dataclass(frozen=True)
class FileReading:
    """A peer's own reading of a robot's file, as phasescrew's data: what its ``READING(chain)`` hook returns.

    ``chain``: the robot with the bodies as the peer reads them (the hypothesis the diagnosis evaluates the
    reference on); ``differences``: sentences saying how that reading differs from the chain's, body by body;
    ``causes``: the reading choices that reproduce it (the diagnosis entry's ``target``; empty when none does).
    """

    chain: Chain
    differences: tuple[str, ...] = ()
    causes: tuple[str, ...] = ()


def _flag(value: Any, what: str) -> bool:
    if not isinstance(value, (bool, int, np.bool_)) or value not in (0, 1):
        raise ImplementationError(f"{what} must be True or False, got {value!r}")
    return bool(value)


def _method(value: Any) -> str | Mapping[str, str]:
    from .quantities import DERIVATIVE_NAMES
    if value is None:
        return "analytical"
    if isinstance(value, Mapping):
        for name, method in value.items():
            if method not in METHODS:
                raise ImplementationError(f"derivative_method {method!r} of {name}: must be one of "
                                          f"{', '.join(METHODS)}")
            if name not in DERIVATIVE_NAMES:
                raise ImplementationError(f"derivative_method names {name!r}, which is not a derivative quantity "
                                          f"({', '.join(DERIVATIVE_NAMES)})")
        return dict(value)
    if value not in METHODS:
        raise ImplementationError(f"derivative_method {value!r}: must be one of {', '.join(METHODS)}")
    return str(value)


def _step(value: Any) -> float | None:
    if value is None:
        return None
    try:
        h = float(value)
    except (TypeError, ValueError):
        raise ImplementationError(f"derivative_step must be a positive number, got {value!r}") from None
    if not (h > 0 and math.isfinite(h)):
        raise ImplementationError(f"derivative_step must be a positive number, got {value!r}")
    return h


def _dtype(value: Any) -> str | None:
    if value is None:
        return None
    try:
        return str(np.dtype(value))
    except TypeError:
        raise ImplementationError(f"DTYPE {value!r} is not a numpy dtype (write 'float32' or 'float64')") from None


def _behaviours(value: Any) -> dict[str, str]:
    return {str(k): str(v) for k, v in value.items()} if isinstance(value, Mapping) else {}


@dataclass(frozen=True)
class Declared:
    """What an implementation declares about how it computes (module docstring), each field checked here.

    A bad declaration is an :class:`~phasescrew.errors.ImplementationError` naming it, raised once, when the
    implementation is read (:meth:`of`), never in the middle of a run.
    """

    batched: bool = True
    prepare: Callable[..., Any] | None = None
    frame_lists: bool = False
    dtype: str | None = None
    known_behaviours: Mapping[str, str] = field(default_factory=dict)
    derivative_method: str | Mapping[str, str] = "analytical"
    derivative_step: float | None = None
    derivative_scheme: str = "forward"
    derivative_coordinates: str = "tangent"
    formats: tuple[str, ...] = ("urdf",)
    reading: Callable[[Chain], FileReading] | None = None

    def __post_init__(self) -> None:
        object.__setattr__(self, "batched", _flag(self.batched, "batched"))
        object.__setattr__(self, "frame_lists", _flag(self.frame_lists, "frame_lists"))
        object.__setattr__(self, "dtype", _dtype(self.dtype))
        object.__setattr__(self, "known_behaviours", _behaviours(self.known_behaviours))
        object.__setattr__(self, "derivative_method", _method(self.derivative_method))
        object.__setattr__(self, "derivative_step", _step(self.derivative_step))
        if self.derivative_scheme not in SCHEMES:
            raise ImplementationError(f"derivative_scheme {self.derivative_scheme!r}: must be 'forward' or 'central'")
        if self.derivative_coordinates not in COORDINATES:
            raise ImplementationError(f"derivative_coordinates {self.derivative_coordinates!r}: must be 'tangent' "
                                      "or 'q'")
        formats = (self.formats,) if isinstance(self.formats, str) else tuple(self.formats)
        if not formats or any(f not in FORMATS for f in formats):
            raise ImplementationError(f"formats {self.formats!r}: must name some of {', '.join(FORMATS)}")
        object.__setattr__(self, "formats", formats)
        for name in ("prepare", "reading"):
            if getattr(self, name) is not None and not callable(getattr(self, name)):
                raise ImplementationError(f"{name} must be a function, got {getattr(self, name)!r}")

    def method(self, quantity: str) -> str:
        """The declared ``derivative_method`` of the derivative quantity ``quantity``."""
        declared = self.derivative_method
        return declared.get(quantity, "analytical") if isinstance(declared, Mapping) else declared

    @classmethod
    def of(cls, obj: Any) -> Declared:
        """The declarations of ``obj`` (a module, an object or a class), read once: its ``DECLARED`` when it has
        one, else its attributes of the module docstring's table (absent ones take the defaults). Reading an
        attribute runs the implementation's code (a property, a module ``__getattr__``): its failure is an
        :class:`~phasescrew.errors.ImplementationError`."""
        try:
            ready = getattr(obj, "DECLARED", None)
            if isinstance(ready, Declared):
                return ready
            prepare = None if isinstance(obj, type) else getattr(obj, "prepare", None)
            return cls(batched=getattr(obj, "batched", True), prepare=prepare if callable(prepare) else None,
                       frame_lists=getattr(obj, "frame_lists", False) is True, dtype=getattr(obj, "DTYPE", None),
                       known_behaviours=_known(obj),
                       derivative_method=getattr(obj, "derivative_method", None) or "analytical",
                       derivative_step=getattr(obj, "derivative_step", None),
                       derivative_scheme=getattr(obj, "derivative_scheme", None) or "forward",
                       derivative_coordinates=getattr(obj, "derivative_coordinates", None) or "tangent",
                       formats=getattr(obj, "formats", ("urdf",)), reading=getattr(obj, "READING", None))
        except ImplementationError:
            raise
        except Exception as exc:  # noqa: BLE001 - its own code (a property, __getattr__) failed: a named error
            raise ImplementationError(f"reading the declarations of {_label(obj)} failed: "
                                      f"{type(exc).__name__}: {' '.join(str(exc).split())}") from None


def _known(obj: Any) -> dict[str, str]:
    """``KNOWN_BEHAVIOURS``, or nothing when reading it fails (a table that fails is no evidence)."""
    try:
        return _behaviours(getattr(obj, "KNOWN_BEHAVIOURS", None))
    except Exception:  # noqa: BLE001 - reading an attribute runs its code; a table that fails is no evidence
        return {}


def _label(obj: Any) -> str:
    cls = obj if isinstance(obj, type) else type(obj)
    return getattr(obj, "__name__", None) or f"{cls.__module__}.{cls.__qualname__}"
