"""Per-chain constants: built once per :class:`~phasescrew.Chain` and kept as long as the chain lives.

The model is immutable (a frozen ``Chain``) and the state separate, so what
the engine derives from a chain alone (the numpy engine's joint model, the
mimic coupling, the compiled kernels' joint table) is computed on first use
and cached, keyed weakly on the chain: dropping the chain drops its
constants. Two threads asking at once may both build; either result is the
same and one is kept.
"""

from __future__ import annotations

import functools
import weakref

__all__ = ["per_chain"]


def per_chain(build):
    """``build(chain)``, computed once per chain (a weak-key cache); the decorated function keeps ``build``'s name."""
    cache: weakref.WeakKeyDictionary = weakref.WeakKeyDictionary()

    @functools.wraps(build)
    def cached(chain):
        value = cache.get(chain)
        if value is None:
            value = build(chain)
            cache[chain] = value
        return value

    return cached
