"""An importer-bug corpus: minimal URDFs with frozen Pinocchio values, for any rigid-body library's tests.

Every cause of disagreement phasescrew's conformance matrix has found in a
peer, and the bug classes public trackers report for URDF importers (an
inertia rotated the wrong way, an inertial without origin, a base floated
by default, an articulation not rooted at the world, ...), each as a URDF
of a few links (:data:`ENTRIES`, :mod:`.entries`: what each catches and
where it was seen) with Pinocchio's values of ``mass_matrix``,
``gravity_torque``, ``bias_force`` and ``inverse_dynamics`` at
:data:`STATES` fixed states, frozen in ``data/<entry>.json`` (format
:data:`FORMAT`; written by ``python -m phasescrew.corpus`` through
:meth:`phasescrew.reference.PinocchioReference.evaluate`, the one reference
path; a test checks they regenerate).

From another project's tests::

    import phasescrew.corpus
    results = phasescrew.corpus.check(my_implementation)     # the protocol of phasescrew.validate
    assert all(r.passed for r in results), [str(r) for r in results if not r.passed]

or ``phasescrew conformance --corpus [--peers ...]`` for the peers. An
implementation follows the protocol of :mod:`phasescrew.compare.protocol`
(a module, object or class with some of the quantity functions, optionally
``prepare(chain)``); it gets each entry's URDF as a
:class:`~phasescrew.Chain` (``chain.urdf_text``). An entry *passes* when
every quantity it gives is within the tolerance of the frozen values, and
is *caught* otherwise (``failed``: a quantity over the tolerance; ``error``:
the implementation refused the file, raised, or returned another shape --
for ``floating_base_by_default``, the extra 6 coordinates).
"""

from __future__ import annotations

import json
from dataclasses import dataclass, field
from importlib import resources

import numpy as np

from ..compare.isolate import DEFAULT_TIMEOUT
from .entries import BY_NAME, ENTRIES, Entry

__all__ = ["ENTRIES", "BY_NAME", "Entry", "FORMAT", "QUANTITIES", "STATES", "SEED", "CorpusResult", "check",
           "urdf_text", "misread_text", "frozen", "reference_values", "misreading"]

#: The format of the frozen files.
FORMAT = "phasescrew.corpus/1"
#: The quantities frozen and compared.
QUANTITIES = ("mass_matrix", "gravity_torque", "bias_force", "inverse_dynamics")
#: Fixed states per entry, drawn once by :func:`phasescrew.reference.metrics.draw_states` from :data:`SEED`.
STATES = 3
SEED = 21


def _data():
    return resources.files(__name__).joinpath("data")


def _entry(entry) -> Entry:
    if isinstance(entry, Entry):
        return entry
    if entry not in BY_NAME:
        from ..errors import InvalidInputError
        raise InvalidInputError(f"unknown corpus entry {entry!r}; known: {', '.join(BY_NAME)}")
    return BY_NAME[entry]


def urdf_text(entry) -> str:
    """The entry's URDF, as shipped."""
    return _data().joinpath(_entry(entry).urdf).read_text(encoding="utf-8")


def misread_text(entry) -> str:
    """The URDF as the buggy importer reads it (the entry's ``misreading`` edits applied; each must match)."""
    e = _entry(entry)
    text = urdf_text(e)
    for old, new in e.misreading:
        if old not in text:
            raise ValueError(f"corpus entry {e.name!r}: its misreading edit {old!r} is not in {e.urdf}")
        text = text.replace(old, new)
    return text


def frozen(entry) -> dict:
    """The frozen file of the entry: ``format``, ``entry``, ``pinocchio``, ``states`` and ``values`` (arrays)."""
    e = _entry(entry)
    doc = json.loads(_data().joinpath(e.name + ".json").read_text(encoding="utf-8"))
    if doc.get("format") != FORMAT or doc.get("entry") != e.name:
        raise ValueError(f"corpus file {e.name}.json: format {doc.get('format')!r} / entry {doc.get('entry')!r}, "
                         f"expected {FORMAT!r} / {e.name!r}")
    doc["states"] = {k: np.asarray(v, dtype=float) for k, v in doc["states"].items()}
    doc["values"] = {k: np.asarray(v, dtype=float) for k, v in doc["values"].items()}
    return doc


def _chain(text: str, floating_base: bool = False):
    import warnings

    from ..model import load_urdf
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")         # the loader's warnings (a massless link, ...) are the point here
        return load_urdf(text, floating_base=floating_base)


def reference_values(entry) -> dict:
    """Pinocchio's values at the entry's states, computed now: ``{"pinocchio", "states", "values"}``."""
    from ..reference.metrics import draw_states
    from ..reference.pinocchio import PinocchioReference, pinocchio_version
    e = _entry(entry)
    chain = _chain(urdf_text(e))
    st = draw_states(chain, STATES, SEED)
    ref = PinocchioReference(chain).evaluate(st["q"], st["v"], st["a"], st["tau"], quantities=list(QUANTITIES))
    return {"pinocchio": pinocchio_version(), "states": {k: st[k] for k in ("q", "v", "a")},
            "values": {k: np.asarray(ref[k]) for k in QUANTITIES}}


@dataclass(frozen=True)
class CorpusResult:
    """One entry checked: ``status`` passed / failed / error / skipped, and each quantity's ``(status, error,
    reason)``."""

    entry: str
    status: str
    quantities: dict = field(default_factory=dict)
    reason: str | None = None

    @property
    def passed(self) -> bool:
        return self.status == "passed"

    @property
    def caught(self) -> bool:
        """The implementation fails this entry (a quantity over the tolerance, or refused / raised)."""
        return self.status in ("failed", "error")

    def to_dict(self) -> dict:
        return {"entry": self.entry, "status": self.status, "reason": self.reason,
                "catches": BY_NAME[self.entry].catches if self.entry in BY_NAME else None,
                "quantities": {k: {"status": s, "max_rel_error": x, "reason": r}
                               for k, (s, x, r) in self.quantities.items()}}

    def __str__(self) -> str:
        bad = [f"{k} {s}" + (f" {x:.1e}" if x is not None else "") + (f" ({r})" if r else "")
               for k, (s, x, r) in self.quantities.items() if s != "passed"]
        return f"{self.entry}: {self.status}" + (f" ({self.reason})" if self.reason else "") + \
            (": " + "; ".join(bad) if bad else "")


def _one(implementation, e: Entry, tolerance: float, isolate: bool, timeout) -> CorpusResult:
    """One entry: the implementation's values at the frozen states (one :class:`~phasescrew.compare.sources.ValueSource`,
    in process or isolated, as every comparison gets them) against the frozen ones."""
    from ..compare.sources import value_source
    from ..compare.tally import compare_values
    from ..errors import ImplementationError
    from ..report.result import QuantityResult
    doc = frozen(e)
    chain = _chain(urdf_text(e))
    st = doc["states"]
    inputs = {"q": st["q"], "v": st["v"], "a": st["a"], "tau": np.zeros_like(st["v"]), "p": np.zeros_like(st["v"])}
    try:
        ours = value_source(implementation, chain, isolate=isolate, timeout=timeout).values(list(QUANTITIES), inputs)
    except ImplementationError as exc:
        return CorpusResult(e.name, "error", {}, " ".join(str(exc).split()))
    mass_scale = float(np.max(np.abs(doc["values"]["mass_matrix"])))
    out = {}
    for k in QUANTITIES:
        if isinstance(ours[k], QuantityResult):           # the implementation's error or skip
            r = ours[k]
        else:
            r, _ = compare_values(k, ours[k], doc["values"][k], inputs, mass_scale, tolerance)
        out[k] = (r.status.value, r.max_rel_error, r.reason)
    statuses = {s for s, _, _ in out.values()}
    status = ("failed" if "failed" in statuses else "error" if "error" in statuses
              else "passed" if "passed" in statuses else "skipped")
    return CorpusResult(e.name, status, out)


def check(implementation=None, entries=None, *, tolerance: float = 1e-9, isolate: bool | None = None,
          timeout: float | None = DEFAULT_TIMEOUT) -> list[CorpusResult]:
    """Check ``implementation`` on every corpus entry (or on ``entries``, names or :class:`Entry`).

    ``implementation``: the protocol of :func:`phasescrew.validate` (``None``: phasescrew's engine).
    ``isolate`` (default: where ``os.fork`` exists, as ``conformance``): run it in a child process per entry,
    so that a crash, an ``os._exit`` or a hang is that entry's ``error``; ``timeout`` seconds per entry
    (default :data:`phasescrew.compare.isolate.DEFAULT_TIMEOUT`; ``None``: no limit), isolated runs only.
    ``isolate=False`` runs it here (a crash ends the process). Returns one :class:`CorpusResult` per entry, in
    corpus order; never raises for what the implementation does.
    """
    from .._proc.child import can_fork
    if implementation is None:
        from .. import engine as implementation
    isolated = can_fork() if isolate is None else bool(isolate)
    chosen = ENTRIES if entries is None else tuple(_entry(x) for x in entries)
    return [_one(implementation, e, float(tolerance), isolated, timeout if isolated else None) for e in chosen]


def misreading(entry) -> type:
    """An implementation class: phasescrew's engine on the entry's URDF as the buggy importer reads it.

    The behaviour the entry captures, as an implementation of the protocol (constructed with the chain): the
    engine computes on :func:`misread_text` or, for a ``floating_base`` entry, on the file loaded with a free
    root, whose arrays then have 6 more coordinates (the joints' states padded with the base at rest).
    """
    e = _entry(entry)
    from .. import engine

    class Misread:
        def __init__(self, chain) -> None:
            self.misread = _chain(misread_text(e), floating_base=e.floating_base)

        def mass_matrix(self, chain, q):
            return engine.mass_matrix(self.misread, _pad(q, self.misread))

        def gravity_torque(self, chain, q):
            return engine.gravity_torque(self.misread, _pad(q, self.misread))

        def bias_force(self, chain, q, v):
            m = self.misread
            return engine.bias_force(m, _pad(q, m), _pad_v(v, m))

        def inverse_dynamics(self, chain, q, v, a):
            m = self.misread
            return engine.inverse_dynamics(m, _pad(q, m), _pad_v(v, m), _pad_v(a, m))
    Misread.__name__ = Misread.__qualname__ = f"Misread_{e.name}"
    return Misread


def _pad(q, chain):
    """The chain's joints' coordinates as the misread chain's (a free root at the identity before them)."""
    q = np.asarray(q, dtype=float)
    if q.shape[-1] == chain.nq:
        return q
    base = np.zeros(q.shape[:-1] + (7,))
    base[..., 6] = 1.0
    return np.concatenate([base, q], axis=-1)


def _pad_v(v, chain):
    v = np.asarray(v, dtype=float)
    return v if v.shape[-1] == chain.nv else np.concatenate([np.zeros(v.shape[:-1] + (6,)), v], axis=-1)
