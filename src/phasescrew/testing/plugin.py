"""The pytest plugin (entry point ``pytest11``, name ``phasescrew``): check an implementation from pytest.

``pytest --phasescrew-implementation MODULE[:CLASS] [--phasescrew-robots NAMES] [--phasescrew-samples N]``
adds one test item per robot x quantity the implementation provides (``phasescrew[ur5]::mass_matrix``), each
failing with the one-line message of :func:`phasescrew.report.junit.failure_message`: the error against the
tolerance, the worst entry ours against Pinocchio's, and the diagnosis sentence. A robot is validated once
(:func:`phasescrew.validate`), its items read the one report.

The implementation runs in a child process per robot, at most ``--phasescrew-timeout`` seconds (default
:data:`phasescrew.compare.isolate.DEFAULT_TIMEOUT`, as ``phasescrew conformance``): a crash, an ``os._exit``
or a hang is the failure of the quantity it happened in, and the session goes on to its summary and its
``--junitxml`` file. ``--phasescrew-no-isolate`` runs it in the pytest process instead (a crash then ends
the session).

Fixtures (usable in any test of a project that has phasescrew installed):

* ``phasescrew_chain`` -- a :class:`~phasescrew.Chain`, the test parametrized over ``--phasescrew-robots``;
* ``phasescrew_states`` -- ``{"q", "v", "a", "tau"}`` of ``--phasescrew-samples`` seeded random states of it
  (:func:`phasescrew.reference.draw_states`);
* ``phasescrew_implementation`` -- the loaded ``--phasescrew-implementation`` (the test is skipped without it).

Nothing is imported from phasescrew (nor Pinocchio) until one of these is used, so that the plugin costs
nothing in a test run that does not use it.
"""

from __future__ import annotations

from typing import Any

import pytest

__all__ = ["pytest_addoption", "pytest_collection_modifyitems", "pytest_generate_tests", "QuantityItem",
           "RobotCollector"]

_DEFAULT_SAMPLES = 100


def pytest_addoption(parser: pytest.Parser) -> None:
    group = parser.getgroup("phasescrew", "phasescrew: an implementation of robot dynamics against Pinocchio")
    group.addoption("--phasescrew-implementation", default=None, metavar="MODULE[:CLASS]",
                    help="add a test per robot and quantity checking this implementation against Pinocchio "
                         "(imports and runs the named code)")
    group.addoption("--phasescrew-robots", default=None, metavar="NAMES",
                    help="comma-separated robot names or URDF paths (default: phasescrew validate's default set)")
    group.addoption("--phasescrew-samples", type=int, default=_DEFAULT_SAMPLES, metavar="N",
                    help=f"random states per robot (default {_DEFAULT_SAMPLES})")
    group.addoption("--phasescrew-tolerance", type=float, default=1e-9, metavar="T",
                    help="largest relative error that passes (default 1e-9)")
    group.addoption("--phasescrew-timeout", type=float, default=None, metavar="SECONDS",
                    help="time limit of the implementation per robot, in its child process (default 600)")
    group.addoption("--phasescrew-no-isolate", action="store_true", default=False,
                    help="run the implementation in the pytest process (no child process, no time limit: a "
                         "crash or a hang of the implementation is the session's)")


def _robots(config: pytest.Config) -> list[str]:
    text = config.getoption("phasescrew_robots")
    if text is None:
        from ..compare.validate import DEFAULT_ROBOTS
        return list(DEFAULT_ROBOTS)
    names = [n.strip() for n in str(text).split(",") if n.strip()]
    if not names:
        raise pytest.UsageError(f"--phasescrew-robots {text!r}: no robot named")
    return names


def _samples(config: pytest.Config) -> int:
    n = int(config.getoption("phasescrew_samples"))
    if n < 1:
        raise pytest.UsageError(f"--phasescrew-samples {n}: must be at least 1")
    return n


def _isolation(config: pytest.Config) -> tuple[bool, float | None]:
    """``(isolate, timeout)``: isolated with the time limit unless ``--phasescrew-no-isolate``."""
    from ..compare.isolate import DEFAULT_TIMEOUT
    if config.getoption("phasescrew_no_isolate"):
        if config.getoption("phasescrew_timeout") is not None:
            raise pytest.UsageError("--phasescrew-timeout needs the implementation isolated (drop "
                                    "--phasescrew-no-isolate)")
        return False, None
    timeout = config.getoption("phasescrew_timeout")
    timeout = DEFAULT_TIMEOUT if timeout is None else float(timeout)
    if not timeout > 0:
        raise pytest.UsageError(f"--phasescrew-timeout {timeout:g}: must be a positive number of seconds")
    return True, timeout


def _implementation(config: pytest.Config) -> Any:
    spec = config.getoption("phasescrew_implementation")
    if spec is None:
        return None
    from ..errors import ImplementationError
    from ..compare.protocol import load_implementation
    try:
        return load_implementation(spec)
    except ImplementationError as exc:
        raise pytest.UsageError(str(exc)) from None


class PhasescrewMismatch(AssertionError):
    """A quantity that disagrees with Pinocchio (shown as its one-line message, without a traceback)."""


class RobotCollector(pytest.Collector):
    """The items of one robot; validates it once, on the first item that runs."""

    def __init__(self, *, robot: str, implementation: Any, quantities: tuple[str, ...], **kwargs: Any) -> None:
        super().__init__(**kwargs)
        self.robot = robot
        self.implementation = implementation
        self.quantities = quantities
        self._report: Any = None

    def collect(self) -> list[pytest.Item]:
        """One :class:`QuantityItem` per quantity the implementation provides."""
        return [QuantityItem.from_parent(self, name=q, quantity=q) for q in self.quantities]

    def report(self) -> Any:
        if self._report is None:
            from ..compare.settings import RunSettings
            from ..compare.validate import validate
            config = self.config
            isolate, timeout = _isolation(config)
            settings = RunSettings(samples=_samples(config), seed=0,
                                   tolerance=float(config.getoption("phasescrew_tolerance")),
                                   quantities=tuple(self.quantities), isolate=isolate, timeout=timeout)
            self._report = validate(self.robot, self.implementation, settings=settings)
        return self._report


class QuantityItem(pytest.Item):
    """One quantity of one robot: passes, fails with the diagnosis, or is skipped with the reason."""

    def __init__(self, *, quantity: str, **kwargs: Any) -> None:
        super().__init__(**kwargs)
        self.quantity = quantity

    def runtest(self) -> None:
        """Read the robot's report: skip, pass, or raise :class:`PhasescrewMismatch` with the one-line message."""
        from ..report.junit import failure_message
        from ..report.render import tolerance_used, worst_entry
        parent = self.parent
        assert isinstance(parent, RobotCollector)
        report = parent.report()
        e = report.quantities[self.quantity]
        status = e.status.value
        if status == "skipped":
            pytest.skip(f"{self.quantity} on {parent.robot}: {e.reason}")
        if status in ("failed", "error"):
            worst = worst_entry(report, self.quantity) if status == "failed" else ""
            raise PhasescrewMismatch(f"{parent.robot}: " + failure_message(
                self.quantity, status, e.max_rel_error, tolerance_used(report, self.quantity), e.reason,
                "" if worst == "-" else worst, e.diagnosis))

    def repr_failure(self, excinfo: pytest.ExceptionInfo[BaseException], style: Any = None) -> Any:
        """A mismatch as its message alone (no traceback of phasescrew's internals); anything else as pytest does."""
        if isinstance(excinfo.value, PhasescrewMismatch):
            return str(excinfo.value)
        return super().repr_failure(excinfo)

    def reportinfo(self) -> tuple[Any, int | None, str]:
        """The header of the item's failure: ``phasescrew ROBOT QUANTITY``."""
        parent = self.parent
        robot = parent.robot if isinstance(parent, RobotCollector) else "?"
        return self.path, None, f"phasescrew {robot} {self.quantity}"


def pytest_collection_modifyitems(session: pytest.Session, config: pytest.Config, items: list[pytest.Item]) -> None:
    implementation = _implementation(config)
    if implementation is None:
        return
    _isolation(config)                            # a bad --phasescrew-timeout: a usage error before any work
    from ..compare.protocol import provided
    quantities = provided(implementation)
    for robot in _robots(config):
        collector = RobotCollector.from_parent(session, name=f"phasescrew[{robot}]", nodeid=f"phasescrew[{robot}]",
                                               robot=robot, implementation=implementation, quantities=quantities)
        items.extend(collector.collect())


def pytest_generate_tests(metafunc: pytest.Metafunc) -> None:
    if "phasescrew_chain" in metafunc.fixturenames:
        robots = _robots(metafunc.config)
        metafunc.parametrize("phasescrew_chain", robots, indirect=True, ids=robots, scope="session")


@pytest.fixture(scope="session")
def phasescrew_chain(request: pytest.FixtureRequest) -> Any:
    """The :class:`~phasescrew.Chain` of one of ``--phasescrew-robots`` (the test runs once per robot)."""
    from ..model.registry import resolve_robot
    return resolve_robot(request.param)


@pytest.fixture
def phasescrew_states(request: pytest.FixtureRequest, phasescrew_chain: Any) -> Any:
    """``{"q", "v", "a", "tau"}`` of ``--phasescrew-samples`` random states of ``phasescrew_chain`` (seed 0)."""
    from ..reference import draw_states
    return draw_states(phasescrew_chain, _samples(request.config), seed=0)


@pytest.fixture(scope="session")
def phasescrew_implementation(request: pytest.FixtureRequest) -> Any:
    """The implementation named by ``--phasescrew-implementation`` (skips the test when none is given)."""
    implementation = _implementation(request.config)
    if implementation is None:
        pytest.skip("no --phasescrew-implementation given")
    return implementation
