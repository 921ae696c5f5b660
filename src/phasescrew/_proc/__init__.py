"""The processes phasescrew starts: termination signals (:mod:`.signals`), children that end with their parent
(:mod:`.child`) and the job runners (:mod:`.jobs`).

Part of the base layer (above :mod:`phasescrew.errors`): the package's documented internal API, imported from every
layer by module (``from phasescrew._proc.jobs import run_jobs``). It knows nothing of the engine: a caller that
forks loads first what every child would load again (:func:`phasescrew.engine.prepare_to_fork`).
"""
