"""The CLI's exit codes (0 agreement, 1 disagreement, 2 usage/input, 3 internal, 128 + signal) and -q / -v."""

from __future__ import annotations

import io
import logging

import pytest

from phasescrew import engine as dynamics
from phasescrew.cli import main
from phasescrew.cli.main import EXIT_CODES


def _run(*argv):
    out, err = io.StringIO(), io.StringIO()
    rc = main(list(argv), stdout=out, stderr=err)
    return rc, out.getvalue(), err.getvalue()


class FlippedGravity:
    """For ``--implementation test_exit_codes:FlippedGravity``: joint 0's gravity torque has the wrong sign."""

    def gravity_torque(self, chain, q):
        g = dynamics.gravity_torque(chain, q).copy()
        g[..., 0] *= -1.0
        return g


class Engine:
    """For ``--implementation test_exit_codes:Engine``: the engine's own gravity torque (agrees)."""

    def gravity_torque(self, chain, q):
        return dynamics.gravity_torque(chain, q)


def test_bare_phasescrew_prints_its_help_on_stderr_and_exits_2():
    rc, out, err = _run()
    assert rc == 2
    assert out == ""
    assert "usage: phasescrew" in err
    assert "validate" in err
    assert "conformance" in err


def test_help_exits_0(capsys):
    assert _run("--help")[0] == 0
    assert "usage: phasescrew" in capsys.readouterr().out


def test_agreement_exits_0(tmp_path):
    rc, _, err = _run("validate", "paper_2dof", "--samples", "8", "--out", str(tmp_path),
                      "--implementation", "test_exit_codes:Engine")
    assert rc == 0, err


def test_disagreement_exits_1(tmp_path):
    rc, out, err = _run("validate", "paper_2dof", "--samples", "8", "--out", str(tmp_path),
                        "--implementation", "test_exit_codes:FlippedGravity")
    assert rc == 1, err
    assert "0 of 1 robots pass" in out


@pytest.mark.parametrize("argv", [
    ["validate", "--samples", "0"],                          # bad option value
    ["validate", "--no-such-option"],                        # unknown option
    ["validate", "no_such_robot_anywhere"],                  # unknown robot
    ["no-such-command"],                                     # unknown command
    ["validate", "paper_2dof", "--implementation", "no_such_module_xyz"],
], ids=["bad-value", "unknown-option", "unknown-robot", "unknown-command", "unimportable-implementation"])
def test_usage_and_input_errors_exit_2_with_one_line_and_no_traceback(tmp_path, argv):
    rc, _, err = _run(*argv, "--out", str(tmp_path)) if argv[0] == "validate" else _run(*argv)
    assert rc == 2, err
    assert "Traceback" not in err
    assert len(err.strip().splitlines()) == 1, err


def test_an_internal_error_exits_3_with_its_traceback(monkeypatch, tmp_path):
    from phasescrew.cli import robots

    def broken(args, stdout, stderr):
        raise ZeroDivisionError("a bug")
    monkeypatch.setattr(robots, "run", broken)
    rc, _, err = _run("robots")
    assert rc == 3
    assert "Traceback" in err
    assert "ZeroDivisionError: a bug" in err
    assert "internal error" in err


@pytest.mark.parametrize(("exc", "code"), [(KeyboardInterrupt(), 130)])
def test_an_interrupt_exits_128_plus_the_signal(monkeypatch, exc, code):
    # The real signals (SIGINT 130, SIGTERM 143, SIGHUP 129) on running processes: tests/cli/test_signals.py.
    from phasescrew.cli import robots

    def interrupted(args, stdout, stderr):
        raise exc
    monkeypatch.setattr(robots, "run", interrupted)
    rc, _, err = _run("robots")
    assert rc == code
    assert "interrupted" in err


def test_exit_codes_are_documented():
    from pathlib import Path
    page = (Path(__file__).resolve().parents[2] / "docs" / "cli.md").read_text(encoding="utf-8")
    for code in EXIT_CODES:
        assert f"| {code} |" in page, code


@pytest.mark.parametrize("where", ["before", "after"])
def test_quiet_prints_nothing_on_stdout(tmp_path, where):
    argv = ["validate", "paper_2dof", "--samples", "8", "--out", str(tmp_path)]
    argv = ["-q", *argv] if where == "before" else [*argv, "--quiet"]
    rc, out, err = _run(*argv)
    assert rc == 0, err
    assert out == ""
    assert err == ""
    assert (tmp_path / "paper_2dof.json").is_file()


def test_verbose_shows_the_library_log_messages_on_stderr(monkeypatch):
    from phasescrew.cli import robots

    def logs(args, stdout, stderr):
        logging.getLogger("phasescrew.somewhere").info("an info message")
        logging.getLogger("phasescrew.somewhere").debug("a debug message")
        return 0
    monkeypatch.setattr(robots, "run", logs)
    assert _run("robots")[2] == ""
    assert _run("robots", "-v")[2] == "phasescrew: INFO: an info message\n"
    assert "a debug message" in _run("-vv", "robots")[2]
    assert _run("robots", "-q")[2] == ""
