"""Adapters measure a peer as its users load the file, and the CLI names the peers by their short names.

adam takes a string as URDF text only when ``<robot`` appears within its
first 2,048 characters; its users load a robot from its path. A licence
header of 3 kB before ``<robot>`` must change nothing in adam's row.
"""

from __future__ import annotations

import io
import warnings

import pytest

import phasescrew as ps
from peer_cases import DATA, adapter, require_version
from phasescrew.cli import main

HEADER = "<!-- " + "Licensed under the Apache License, Version 2.0; see the LICENSE file. " * 45 + "-->\n"


def _with_header(text: str) -> str:
    at = text.index("<robot")
    return text[:at] + HEADER + text[at:]


def _row(report) -> dict:
    return {k: (e.status.value, e.max_rel_error) for k, e in report.quantities.items()}


def test_adam_row_is_the_same_with_a_long_header_before_robot():
    require_version("adam-robotics", "0.5.0")
    adam = adapter("adam")
    text = (DATA / "fixed_between.urdf").read_text()
    long = _with_header(text)
    assert long.index("<robot") > 3000
    from adam.numpy import KinDynComputations
    with pytest.raises((ValueError, OSError)):      # adam's text loader does not take it: it reads it as a path
        KinDynComputations(long, ["j1", "j2"])
    rows = [_row(ps.validate(ps.load_urdf(t), implementation=adam, samples=8)) for t in (text, long)]
    assert rows[0] == rows[1]
    assert rows[0]["mass_matrix"][0] == "passed"


@pytest.mark.slow
@pytest.mark.parametrize("peer", ["drake", "mujoco", "pybullet", "idyntree", "rtb", "urdf2casadi", "modern_robotics"])
def test_every_peer_row_is_the_same_with_a_long_header_before_robot(peer):
    """The other adapters hand the text to loaders that parse it whole (or write it to a file): no header limit."""
    module = adapter(peer)
    text = (DATA / "fixed_between.urdf").read_text()
    rows = [_row(ps.validate(ps.load_urdf(t), implementation=module, samples=8)) for t in (text, _with_header(text))]
    assert rows[0] == rows[1]


def _run(*argv):
    out, err = io.StringIO(), io.StringIO()
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        rc = main(list(argv), stdout=out, stderr=err)
    return rc, out.getvalue(), err.getvalue()


def test_diagnose_accepts_a_peers_short_name():
    require_version("roboticstoolbox-python", "1.5.0")
    rc, out, err = _run("diagnose", str(DATA / "flip_axis.urdf"), "--implementation", "rtb", "--samples", "8")
    assert rc == 0, err
    assert "phasescrew.peers.rtb against Pinocchio" in out
    assert "axis_sign" in out


def test_a_name_that_is_neither_a_peer_nor_a_module_says_both():
    rc, out, err = _run("diagnose", "paper_2dof", "--implementation", "no_such_peer_qwerty")
    assert rc == 2
    assert out == ""
    line = err.strip()
    assert "\n" not in line
    assert "not a peer (the peers: drake, mujoco, pybullet" in line
    assert "no module named 'no_such_peer_qwerty'" in line
