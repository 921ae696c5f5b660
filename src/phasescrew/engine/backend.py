"""Which engine computes: ``"auto"`` (the default), the compiled kernels, or the numpy engine.

Every dynamics and kinematics function of :mod:`phasescrew.engine` (and of
``phasescrew``) takes ``backend="auto" | "compiled" | "numpy"`` (keyword);
without it the process-wide choice applies: :func:`set_backend` (or the
context manager :func:`use_backend`), initially the environment variable
``PHASESCREW_BACKEND``, else ``"auto"``. :data:`BACKENDS` names the two
engines; :data:`CHOICES` adds ``"auto"``.

* ``"numpy"``: the numpy engine (:mod:`.numpy.dynamics`, :mod:`.numpy.hamiltonian`,
  :mod:`.numpy.kinematics`), the readable statement of the paper's formulas,
  batched with numpy; the cross-check of the kernels. It starts at once.
* ``"compiled"``: :mod:`.compiled`, the same formulas as fused per-state
  loops compiled by numba (cached on disk; numba is imported at the first
  compiled call, so ``import phasescrew`` does not import it), threaded over
  the batch (``PHASESCREW_NUM_THREADS``). Results agree with the numpy
  engine's to about 1e-15 relative (tested to 1e-13 on every robot); the
  functions that solve ``M x = y`` agree within ``cond(M)`` times that. A
  kernel that is not in the disk cache compiles at its first call (one line on
  stderr says so, :mod:`.compiled._compile`).
* ``"auto"``: each call chooses (:mod:`._auto`). A call whose kernels are
  loaded runs them. Until then calls are served by the numpy engine, without
  importing numba, while the numpy work done so far plus this call's is
  estimated below :data:`._auto.THRESHOLD_SECONDS` (the measured cost of
  loading the compiled kernels in a fresh process); the call that crosses it
  loads the kernels it needs from the disk cache and runs them, or, when they
  are not in the cache, starts compiling them in the background (worker
  processes) and is served by the numpy engine, as is every later call until
  they are ready: no call waits for a compile. :func:`backend_info` says what
  served each function. Two calls with the same inputs may therefore be
  served by different engines, whose results differ in the last bits; name
  the backend where the bits matter.

On a chain with an armature (``Chain.has_armature``) the functions of
:data:`ARMATURE_SENSITIVE` run on the numpy engine whichever backend is
named: the kernels have no armature term.

Both take the same arguments and return the same shapes; both also take
``out=``, an array of the result's shape to write into (the compiled
kernels write into it directly, the numpy engine's result is copied). The
functions without a kernel (``link_poses``, ``link_inertias``,
``integrate``, ``neutral_configuration``) are the numpy engine's only; they
take ``backend=`` too (checked, and computed by the numpy engine whichever
is named: :func:`numpy_only`). Every public function checks its arguments
before any work (:func:`phasescrew.engine._inputs.check_call`). Functions
returning several arrays (the derivatives of :mod:`.numpy.derivatives`) take
``out=`` as a tuple of as many arrays.
"""

from __future__ import annotations

import contextlib
import inspect
import os
import re
from contextlib import contextmanager
from typing import Any

import numpy as np

from ..errors import InvalidInputError
from . import _auto
from ._auto import BackendInfo, numpy_seconds
from ._inputs import check_call, check_out, into_out

__all__ = ["BACKENDS", "CHOICES", "ARMATURE_SENSITIVE", "DEFAULT_BACKEND", "COMPILED_KERNELS", "get_backend",
           "set_backend", "use_backend", "dispatching", "numpy_only", "prepare_to_fork", "backend_info", "BackendInfo",
           "resolve", "prepare", "numpy_seconds"]

#: The two engines.
BACKENDS = ("compiled", "numpy")
#: What ``backend=`` (and :func:`set_backend`, ``PHASESCREW_BACKEND``) accept.
CHOICES = ("auto",) + BACKENDS
#: Every public function that the compiled backend computes (the backend table), each by the kernel of the same name
#: in :mod:`.compiled.api`. :func:`dispatching` refuses a function that is not here, and a compiled call of one
#: whose kernel is missing is an error naming it (never a silent fall back to numpy); the functions of
#: :func:`numpy_only` are the numpy engine's alone. ``tests/engine/test_backend.py`` checks the table against
#: :mod:`.compiled.api`.
COMPILED_KERNELS = frozenset({
    "current_screws", "space_jacobian", "link_twists", "momentum_coscrews", "gravity_coscrews", "total_momentum",
    "mass_matrix", "gravity_torque", "coriolis_matrix", "inverse_dynamics", "bias_force", "kinetic_energy",
    "potential_energy", "momentum", "hamiltonian", "dH_dp", "dH_dq", "momentum_rate", "forward_dynamics",
    "inverse_dynamics_derivatives", "gravity_torque_derivative", "mass_matrix_derivative",
    "forward_dynamics_derivatives", "momentum_rate_derivatives", "phase_flow_jacobian",
    "frame_poses", "frame_velocity", "frame_jacobian", "frame_jacobian_dot_v", "frame_acceleration",
    "center_of_mass", "com_jacobian", "centroidal_momentum_matrix", "centroidal_momentum", "centroidal_momentum_rate",
    "centroidal_derivatives"})
#: The functions whose values an armature changes (M, and everything that multiplies or solves with it). The
#: compiled kernels have no armature: on a chain that carries one (``Chain.has_armature``, the ``--armature model``
#: setting) these run on the numpy engine, which adds it (:mod:`phasescrew.model.record`, "Armature").
ARMATURE_SENSITIVE = frozenset({
    "mass_matrix", "inverse_dynamics", "kinetic_energy", "momentum", "hamiltonian", "dH_dp", "dH_dq",
    "momentum_rate", "forward_dynamics", "forward_dynamics_derivatives", "momentum_rate_derivatives",
    "phase_flow_jacobian"})
DEFAULT_BACKEND = "auto"
_current: str | None = None
_compiled = None


def _checked(name, where: str) -> str:
    if name not in CHOICES:
        raise InvalidInputError(f"{where} must be one of {', '.join(map(repr, CHOICES))}, got {name!r}")
    return name


def get_backend() -> str:
    """The process-wide setting: the last :func:`set_backend`, else ``PHASESCREW_BACKEND``, else ``"auto"``."""
    global _current
    if _current is None:
        raw = os.environ.get("PHASESCREW_BACKEND", "").strip()
        _current = _checked(raw, "PHASESCREW_BACKEND") if raw else DEFAULT_BACKEND
    return _current


def set_backend(name: str) -> str:
    """Make ``name`` (``"auto"``, ``"compiled"`` or ``"numpy"``) the process-wide backend; returns the previous one."""
    global _current
    previous = get_backend()
    _current = _checked(name, "backend")
    return previous


def backend_info() -> BackendInfo:
    """Which engine has served each public function in this process (``served``, ``last``), the compiled kernels
    loaded and compiling, and the state of ``"auto"`` (:class:`._auto.BackendInfo`)."""
    return _auto.info(get_backend())


@contextmanager
def use_backend(name: str):
    """``with use_backend("numpy"): ...`` runs the block on that backend, then restores the previous one."""
    previous = set_backend(name)
    try:
        yield name
    finally:
        set_backend(previous)


def _compiled_api():
    global _compiled
    if _compiled is None:
        from .compiled import api
        _compiled = api
    return _compiled


def prepare_to_fork() -> None:
    """What a caller runs before it forks children (:mod:`phasescrew._proc`) that may compute with the engine:
    with the compiled backend selected, import numba and load every kernel here, once (the missing ones compiled
    side by side in worker processes), so that the children inherit them instead of each paying about 0.4 s
    (``validate --jobs`` forks one child per robot). With ``"auto"`` the children inherit what is loaded and
    choose for themselves. A failure is ignored: each child then loads the kernels itself."""
    if get_backend() == "compiled":
        with contextlib.suppress(Exception):
            _compiled_api().warm_up()


def resolve(function: str, chain, states: int, backend: str | None = None, *,
            work_seconds: float | None = None) -> str:
    """The engine (``"compiled"`` or ``"numpy"``) to pin for ``function`` on ``states`` states of ``chain`` under
    ``backend`` (default :func:`get_backend`): for a caller that computes one quantity in several calls (the
    comparison run's chunks), so that one engine computes every chunk.

    Under ``"auto"``: the compiled kernels when they are loaded, or when ``work_seconds`` (the numpy seconds
    of the caller's whole run; default this quantity's, :func:`._auto.numpy_seconds`) reach
    :data:`._auto.THRESHOLD_SECONDS` and the kernels are in the disk cache (loaded here, now); else the numpy
    engine. Nothing compiles for it, in the foreground or the background (a run cannot know it will live long
    enough to use a background compile; ``phasescrew warm-up`` fills the cache), and the process's budget of
    numpy work (:mod:`._auto`) is neither counted nor changed."""
    which = get_backend() if backend is None else _checked(backend, "backend")
    if function in ARMATURE_SENSITIVE and chain.has_armature:
        return "numpy"
    if which != "auto":
        return which
    if work_seconds is None:
        work_seconds = numpy_seconds(function, chain, states)
    return _auto.choose(function, chain, states, work_seconds=work_seconds)


def prepare(functions, jobs: int | None = None) -> list[str]:
    """Load the compiled kernels of ``functions`` (public function names) in this process, compiling those the
    disk cache lacks first, in up to ``jobs`` worker processes (one line on stderr says so); returns the
    kernels compiled. For a caller that pinned the compiled backend for several functions (a comparison run):
    their kernels compile side by side instead of one after the other at their first calls."""
    from . import compiled
    kernels = [k for f in functions for k in compiled.kernels_of(f)[:1]]
    return _compiled_api().load_kernels(kernels, jobs) if kernels else []


def _kernel(name: str):
    """The compiled kernel of ``name`` (:data:`COMPILED_KERNELS`); a missing one is an error, not numpy's answer."""
    kernel = getattr(_compiled_api(), name, None)
    if kernel is None:
        raise RuntimeError(f"the compiled backend has no kernel {name!r}, which COMPILED_KERNELS lists")
    return kernel


def _into_outs(chain, result, out, inputs=()):
    """``into_out`` for one result, or for each of a tuple of results (``out`` then a tuple of as many arrays);
    an ``out`` that overlaps ``inputs`` (or another ``out``) is refused, the inputs left as they were."""
    inputs = [a for a in inputs if isinstance(a, np.ndarray)]
    if not isinstance(result, tuple):
        return into_out(chain, result, out, inputs)
    if out is None:
        return result
    if not isinstance(out, tuple) or len(out) != len(result):
        raise InvalidInputError(f"robot {chain.name!r}: out must be a tuple of {len(result)} arrays, one per result")
    for i, o in enumerate(out):                       # every out checked before any is written
        check_out(chain, o, result[i].shape, inputs + [x for j, x in enumerate(out) if j != i
                                                        and isinstance(x, np.ndarray)])
    return tuple(into_out(chain, r, o) for r, o in zip(result, out))


def dispatching(numpy_function, options=()):
    """The public function: ``numpy_function``'s signature plus ``out=`` and ``backend=`` (keywords).

    ``options``: parameters that are not state arrays (a frame's name, a reference frame, ...), passed on as
    given (their defaults filled in from the signature); the state arrays are checked (:func:`check_call`).
    """
    name = numpy_function.__name__
    if name not in COMPILED_KERNELS:
        raise ValueError(f"{name}: not in the backend table COMPILED_KERNELS (a function the numpy engine alone "
                         "computes is made with numpy_only)")
    sig = inspect.signature(numpy_function)
    names = list(sig.parameters)[1:]
    states = [k for k in names if k not in options]
    params = list(sig.parameters.values())[1:]
    is_state = [k in states for k in names]
    positional = all(p.kind is inspect.Parameter.POSITIONAL_OR_KEYWORD for p in params)
    # how many leading arguments a positional call must give (the rest have defaults)
    required = max((i + 1 for i, p in enumerate(params) if p.default is inspect.Parameter.empty), default=0)
    defaults = [p.default for p in params]

    def dispatched(chain, *args, out=None, backend=None, **kwargs):
        which = get_backend() if backend is None else _checked(backend, "backend")
        given = [*args, *kwargs.values()]
        if options and positional and not kwargs and required <= len(args) <= len(names):
            # the usual call, every argument positional: the signature's binding (microseconds) is not needed
            values = [*args, *defaults[len(args):]]
            arrays = iter(check_call(name, states, chain, [x for x, st in zip(values, is_state) if st]))
            checked = [next(arrays) if st else x for x, st in zip(values, is_state)]
        elif options:
            checked = _with_options(name, sig, states, chain, args, kwargs)
        else:
            checked = _checked_arguments(name, names, chain, args, kwargs)
        if name in ARMATURE_SENSITIVE and chain.has_armature:       # the kernels have no armature term
            which = "numpy"
        elif which == "auto":
            which = _auto.choose(name, chain, _auto.states_of(checked))
        _auto.served(name, which)
        if which == "compiled":
            return _kernel(name)(chain, *checked, out=out)
        return _into_outs(chain, numpy_function(chain, *checked), out, [*given, *checked])

    function: Any = dispatched          # the public function, with its signature and numpy function attached
    extra = [inspect.Parameter(k, inspect.Parameter.KEYWORD_ONLY, default=None) for k in ("out", "backend")]
    function.__signature__ = sig.replace(parameters=[*sig.parameters.values(), *extra])
    function.__name__ = function.__qualname__ = name
    function.__module__ = "phasescrew.engine"
    function.__doc__ = _with_paragraph(numpy_function.__doc__, (
        "``backend``: ``\"auto\"``, ``\"compiled\"`` or ``\"numpy\"`` (default :func:`phasescrew.engine.get_backend`); "
        "``out``: an array\n    of the result's shape to write into (see :mod:`phasescrew.engine.backend`)."))
    function.numpy = numpy_function
    return function


def _with_paragraph(doc: str | None, paragraph: str) -> str:
    """``doc`` with ``paragraph`` added to its description, before its numpydoc sections (``Returns``, ...)."""
    doc = (doc or "").rstrip()
    at = next((m.start() for m in re.finditer(r"\n\s*(Parameters|Returns|Raises|Notes|Examples)\n\s*-{3,}", doc)),
              len(doc))
    return doc[:at].rstrip() + "\n\n    " + paragraph + "\n" + (doc[at:] + "\n" if at < len(doc) else "")


def _with_options(name, sig, states, chain, args, kwargs) -> list:
    """Every argument in signature order (defaults filled in), the state arrays among them checked."""
    try:
        bound = sig.bind(chain, *args, **kwargs)
    except TypeError as exc:
        raise TypeError(f"{name}(): {exc}") from None
    bound.apply_defaults()
    values = list(bound.arguments.values())[1:]
    keys = list(bound.arguments)[1:]
    checked = iter(check_call(name, states, chain, [bound.arguments[k] for k in states]))
    return [next(checked) if k in states else x for k, x in zip(keys, values)]


def _checked_arguments(name, names, chain, args, kwargs) -> list:
    """The state arguments in signature order (positional, then by keyword), checked (:func:`check_call`)."""
    if len(args) > len(names):
        raise TypeError(f"{name}() takes {len(names) + 1} positional arguments but {len(args) + 1} were given")
    values = list(args)
    for key in names[len(args):]:
        if key not in kwargs:
            raise TypeError(f"{name}() missing required argument: {key!r}")
        values.append(kwargs.pop(key))
    if kwargs:
        raise TypeError(f"{name}() got an unexpected keyword argument {next(iter(kwargs))!r}")
    return check_call(name, names, chain, values)


def numpy_only(numpy_function):
    """A public function the numpy engine alone implements: its signature plus ``backend=`` (checked, then the
    numpy engine computes whichever backend is named), arguments checked as in :func:`dispatching`."""
    name = numpy_function.__name__
    sig = inspect.signature(numpy_function)
    names = list(sig.parameters)[1:]

    def numpy_computed(chain, *args, backend=None, **kwargs):
        if backend is not None:
            _checked(backend, "backend")
        return numpy_function(chain, *_checked_arguments(name, names, chain, args, kwargs))

    function: Any = numpy_computed      # the public function, with its signature and numpy function attached
    extra = inspect.Parameter("backend", inspect.Parameter.KEYWORD_ONLY, default=None)
    function.__signature__ = sig.replace(parameters=[*sig.parameters.values(), extra])
    function.__name__ = function.__qualname__ = name
    function.__module__ = "phasescrew.engine"
    function.__doc__ = (numpy_function.__doc__ or "").rstrip() + (
        "\n\n    ``backend``: accepted for symmetry with the other functions; the numpy engine computes this one "
        "\n    (see :mod:`phasescrew.engine.backend`).\n")
    function.numpy = numpy_function
    return function

