"""The inertia repairs: what a peer makes of an inertia it judges invalid, proposed for the links flagged as such.

Peers do not take every inertia as written. PyBullet zeroes an inertia
whose principal moments break the triangle inequality (it prints "setting
inertia to zero for link ..."); Drake replaces an inertia that fails its
``CouldBePhysicallyValid()`` test -- and the inertia of a link of mass 0 --
by a solid sphere of water (1000 kg/m^3) of the link's mass, or of 1 kg
where the mass is zero; MuJoCo refuses. The readings (ids of the
catalogue), for a link of mass ``m``, centre of mass ``c`` and inertia
``I`` (about ``c``, in its inertial frame):

* ``inertia_zeroed``: ``I = 0``, ``m`` and ``c`` kept;
* ``inertia_sphere``: ``I = k 1``, the moment of a solid sphere of density
  ``rho`` and mass ``m' = m`` (``1 kg`` when ``m = 0``, the mass set to it),
  ``k = 2/5 m' r^2`` with ``r = (3 m' / (4 pi rho))^(1/3)``: ``rho`` = 1000
  (water), or ``k`` fitted to the outputs (least squares: every quantity is
  affine in ``k``), reported with the density it means;
* ``mass_default``: the mass set to 1 kg (``I`` and ``c`` kept), or fitted
  (affine too);
* ``inertia_clamped``: ``I``'s principal moments made physical -- the
  negative ones set to 0, then the largest lowered to the sum of the other
  two -- its principal axes kept;
* ``inertia_diagonal``: the products of inertia dropped (``ixy = ixz = iyz = 0``).

They are proposed for the links the evidence flags (:func:`.evidence.flagged_links`:
the loader's warnings, a massless link with an inertia, a peer message that
names the link), one link at a time and for every flagged link at once, at
priority 0. A fitted value outside its physical range (a negative moment
or mass) makes the reading inadmissible: it is listed, never an
explanation. Each candidate's phrase says the value it gives the link.
"""

from __future__ import annotations

import math

import numpy as np

from . import variants as vr
from .._text import quoted
from .candidate import Candidate
from .evidence import names_link
from .predict import ReferencePredictor

__all__ = ["inertia_zeroed", "inertia_sphere", "mass_default", "inertia_clamped", "inertia_diagonal",
           "WATER", "DEFAULT_MASS", "sphere_moment", "sphere_density", "repair_targets", "clamped"]

#: kg/m^3: the density of the solid sphere Drake substitutes for an invalid inertia.
WATER = 1000.0
#: kg: the mass a massless link is given (Drake's sphere, PyBullet's link without <inertial>).
DEFAULT_MASS = 1.0
#: The quantities a parameter is fitted on, first available first.
FIT_ON = ("mass_matrix", "inverse_dynamics", "bias_force", "gravity_torque", "kinetic_energy", "momentum")


def sphere_moment(mass: float, density: float = WATER) -> float:
    """``2/5 m r^2`` of a solid sphere of ``mass`` kg and ``density`` kg/m^3."""
    r = (3.0 * mass / (4.0 * math.pi * density)) ** (1.0 / 3.0)
    return 0.4 * mass * r * r


def sphere_density(mass: float, moment: float) -> float:
    """The density of the solid sphere of ``mass`` whose principal moment is ``moment`` (inverse of the above)."""
    r = math.sqrt(moment / (0.4 * mass))
    return 3.0 * mass / (4.0 * math.pi * r ** 3)


def repair_targets(layout, ctx) -> list:
    """The flagged links that move and have an ``<inertial>``, in document order, with their link records."""
    flagged = ctx.priors.links if ctx.priors is not None else {}
    named = set(flagged)
    if ctx.priors is not None:
        for name in layout.model.links:
            if name not in named and any(names_link(line, name) for line in ctx.priors.messages):
                named.add(name)
    return [(n, link) for n, link in layout.model.links.items()
            if n in named and layout.moving(n) and link.has_inertial]


def _edit(name, link, mass=None, inertia=None):
    return vr.set_inertial(name, link.mass if mass is None else mass, link.com_xyz, link.com_rpy,
                           link.inertia if inertia is None else inertia)


def _fit(ctx, make) -> float | None:
    """``x`` minimising ``|ours - P(x)|`` for a reading affine in ``x`` (``make(x)``: its edits), or ``None``."""
    q = next((n for n in FIT_ON if n in ctx.ours and np.all(np.isfinite(ctx.ours[n]))), None)
    if q is None:
        return None
    try:
        p0, p1 = (ReferencePredictor(ctx.chain, vr.variant_chain(ctx.chain, make(x)))(ctx.inputs, (q,))[q]
                  for x in (0.0, 1.0))
    except Exception:  # noqa: BLE001 - a variant Pinocchio or the loader refuses: nothing to fit
        return None
    if p0 is None or p1 is None:
        return None
    d = np.asarray(p1 - p0, dtype=float)
    dd = float(np.sum(d * d))
    if not dd > 0:
        return None
    x = float(np.sum((np.asarray(ctx.ours[q], dtype=float) - p0) * d) / dd)
    return x if math.isfinite(x) else None


def _together(hypothesis, singles, words) -> Candidate | None:
    """The same reading on every flagged link at once (one candidate, its edits all applied)."""
    if len(singles) < 2:
        return None
    names = tuple(t for c in singles for t in c.target)
    return Candidate(hypothesis, names, f"{words} ({quoted(names)})", edits=tuple(e for c in singles for e in c.edits),
                     keys=frozenset(k for c in singles for k in c.keys), priority=0,
                     fitted=sum(c.fitted for c in singles), admissible=all(c.admissible for c in singles),
                     inadmissible="; ".join(c.inadmissible for c in singles if c.inadmissible))


def inertia_zeroed(chain, layout, ctx):
    singles = [Candidate("inertia_zeroed", (n,), f"link `{n}`'s rotational inertia is set to zero (its mass "
                         f"{link.mass:g} kg and centre of mass kept)", edits=(_edit(n, link, inertia=np.zeros((3, 3))),),
                         keys=frozenset({("link", n)}), priority=0)
               for n, link in repair_targets(layout, ctx)]
    yield from singles
    both = _together("inertia_zeroed", singles, "every flagged link's rotational inertia is set to zero")
    if both is not None:
        yield both


def inertia_sphere(chain, layout, ctx):
    water = []
    for n, link in repair_targets(layout, ctx):
        m = link.mass if link.mass > 0 else DEFAULT_MASS
        said_mass = f"its mass {m:g} kg" if link.mass > 0 else f"{DEFAULT_MASS:g} kg (its mass 0 set to it)"
        k = sphere_moment(m)
        water.append(Candidate("inertia_sphere", (n,), f"link `{n}`'s rotational inertia is replaced by a solid sphere "
                               f"of water ({WATER:g} kg/m^3) of {said_mass}: principal moment {k:.6g} kg m^2",
                               edits=(_edit(n, link, mass=m, inertia=k * np.eye(3)),), keys=frozenset({("link", n)}),
                               priority=0))
        x = _fit(ctx, lambda s, n=n, link=link, m=m: (_edit(n, link, mass=m, inertia=s * np.eye(3)),))
        scale = max(k, float(np.max(np.abs(link.inertia))))
        if x is None or math.isclose(x, k, rel_tol=1e-9, abs_tol=1e-15) or abs(x) <= 1e-9 * scale:
            continue                            # the water sphere, or a zero moment (inertia_zeroed's reading)
        ok = x >= 0
        rho = f", a sphere of density {sphere_density(m, x):.6g} kg/m^3" if x > 0 else ""
        yield Candidate("inertia_sphere", (n,), f"link `{n}`'s rotational inertia is replaced by an isotropic one of "
                        f"{said_mass}, principal moment fitted {x:.6g} kg m^2{rho}",
                        edits=(_edit(n, link, mass=m, inertia=x * np.eye(3)),), keys=frozenset({("link", n)}),
                        priority=0, fitted=1, admissible=ok,
                        inadmissible="" if ok else f"the fitted principal moment of `{n}` is {x:.4g} kg m^2 < 0")
    yield from water
    both = _together("inertia_sphere", water, f"every flagged link's rotational inertia is replaced by a solid sphere "
                     f"of water ({WATER:g} kg/m^3) of its mass ({DEFAULT_MASS:g} kg where it is 0)")
    if both is not None:
        yield both


def mass_default(chain, layout, ctx):
    for n, link in repair_targets(layout, ctx):
        if not math.isclose(link.mass, DEFAULT_MASS):
            yield Candidate("mass_default", (n,), f"link `{n}`'s mass {link.mass:g} kg is set to {DEFAULT_MASS:g} kg "
                            "(its inertia and centre of mass kept)", edits=(_edit(n, link, mass=DEFAULT_MASS),),
                            keys=frozenset({("link", n)}), priority=0)
        x = _fit(ctx, lambda m, n=n, link=link: (_edit(n, link, mass=m),))
        if x is None or any(math.isclose(x, v, rel_tol=1e-9, abs_tol=1e-15) for v in (link.mass, DEFAULT_MASS)):
            continue
        ok = x >= 0
        yield Candidate("mass_default", (n,), f"link `{n}`'s mass {link.mass:g} kg is read as {x:.6g} kg (fitted; its "
                        "inertia and centre of mass kept)", edits=(_edit(n, link, mass=x),),
                        keys=frozenset({("link", n)}), priority=0, fitted=1, admissible=ok,
                        inadmissible="" if ok else f"the fitted mass of `{n}` is {x:.4g} kg < 0")


def clamped(inertia) -> np.ndarray:
    """The inertia with its principal moments made physical (negative -> 0, then ``l3 <= l1 + l2``), axes kept."""
    I = np.asarray(inertia, dtype=float)
    lam, R = np.linalg.eigh(0.5 * (I + I.T))
    lam = np.maximum(lam, 0.0)
    lam[2] = min(lam[2], lam[0] + lam[1])
    return (R * lam) @ R.T


def inertia_clamped(chain, layout, ctx):
    singles = []
    for n, link in repair_targets(layout, ctx):
        J = clamped(link.inertia)
        if np.allclose(J, link.inertia, rtol=0, atol=1e-15 * max(1.0, float(np.max(np.abs(J))))):
            continue
        lam = np.linalg.eigvalsh(J)
        singles.append(Candidate("inertia_clamped", (n,), f"link `{n}`'s principal moments are clamped to a physical "
                                 f"body ({', '.join(f'{x:.6g}' for x in lam)} kg m^2, its axes kept)",
                                 edits=(_edit(n, link, inertia=J),), keys=frozenset({("link", n)}), priority=0))
    yield from singles
    both = _together("inertia_clamped", singles, "every flagged link's principal moments are clamped to a physical body")
    if both is not None:
        yield both


def inertia_diagonal(chain, layout, ctx):
    for n, link in repair_targets(layout, ctx):
        I = np.asarray(link.inertia, dtype=float)
        if not np.any(I - np.diag(np.diag(I))):
            continue
        yield Candidate("inertia_diagonal", (n,), f"link `{n}`'s products of inertia are dropped (ixx, iyy, izz = "
                        f"{', '.join(f'{x:.6g}' for x in np.diag(I))} kg m^2 kept)",
                        edits=(_edit(n, link, inertia=np.diag(np.diag(I))),), keys=frozenset({("link", n)}),
                        priority=0)
