"""``--junit-xml`` (valid JUnit XML, a case per robot x quantity, the diagnosis in each failure) and the job summary."""

from __future__ import annotations

import io
import json
import xml.etree.ElementTree as ET
from pathlib import Path

from phasescrew import engine as dynamics
from phasescrew.cli import main
from phasescrew.compare.protocol import QUANTITIES
from phasescrew.report.junit import junit_xml, row_case

COMMITTED = Path(__file__).resolve().parents[2] / "reports" / "conformance" / "conformance.json"


def _run(*argv):
    out, err = io.StringIO(), io.StringIO()
    rc = main(list(argv), stdout=out, stderr=err)
    return rc, out.getvalue(), err.getvalue()


class FlippedGravity:
    """For ``--implementation test_junit:FlippedGravity``: the engine, with joint 1's gravity torque negated."""

    def mass_matrix(self, chain, q):
        return dynamics.mass_matrix(chain, q)

    def gravity_torque(self, chain, q):
        g = dynamics.gravity_torque(chain, q).copy()
        g[..., 1] *= -1.0
        return g


def _cases(root):
    return {(c.get("classname"), c.get("name")): c for c in root.iter("testcase")}


def test_validate_junit_has_a_case_per_robot_and_quantity_and_the_diagnosis_in_the_failure(tmp_path, monkeypatch):
    summary = tmp_path / "summary.md"
    summary.write_text("earlier step\n", encoding="utf-8")
    monkeypatch.setenv("GITHUB_STEP_SUMMARY", str(summary))
    junit = tmp_path / "ci" / "validate.xml"
    rc, _, err = _run("validate", "paper_2dof", "ur5", "--samples", "8", "--out", str(tmp_path / "r"),
                      "--implementation", "test_junit:FlippedGravity", "--junit-xml", str(junit))
    assert rc == 1, err
    root = ET.parse(junit).getroot()
    assert root.tag == "testsuites"
    cases = _cases(root)
    assert set(cases) == {(robot, q) for robot in ("paper_2dof", "ur5") for q in QUANTITIES}
    assert cases[("ur5", "mass_matrix")].find("failure") is None
    assert cases[("ur5", "coriolis_matrix")].find("skipped") is not None
    failure = cases[("ur5", "gravity_torque")].find("failure")
    assert failure is not None
    message = failure.get("message")
    assert message.startswith("gravity_torque: max relative error ")
    assert "> tolerance 1e-09" in message
    assert "diagnosis: " in message, message
    suites = {s.get("name"): s for s in root.iter("testsuite")}
    assert suites["validate.ur5"].get("tests") == str(len(QUANTITIES))
    assert suites["validate.ur5"].get("failures") == "1"
    assert root.get("failures") == "2"                     # gravity_torque on both robots
    text = summary.read_text(encoding="utf-8")
    assert text.startswith("earlier step\n")
    assert "ur5" in text
    assert "paper_2dof" in text


def test_no_step_summary_without_the_variable(tmp_path, monkeypatch):
    monkeypatch.delenv("GITHUB_STEP_SUMMARY", raising=False)
    rc, _, err = _run("validate", "paper_2dof", "--samples", "4", "--out", str(tmp_path / "r"))
    assert rc == 0, err
    assert sorted(p.name for p in tmp_path.iterdir()) == ["r"]


def test_conformance_junit_has_a_case_per_cell(tmp_path, monkeypatch):
    monkeypatch.delenv("GITHUB_STEP_SUMMARY", raising=False)
    junit = tmp_path / "conformance.xml"
    rc, _, err = _run("conformance", "paper_2dof", "--peers", "phasescrew", "--samples", "4", "--out",
                      str(tmp_path / "r"), "--junit-xml", str(junit))
    assert rc == 0, err
    root = ET.parse(junit).getroot()
    doc = json.loads((tmp_path / "r" / "conformance.json").read_text(encoding="utf-8"))
    assert {(c.get("classname"), c.get("name")) for c in root.iter("testcase")} == \
        {(f"{r['peer']}.{r['robot']}", r["quantity"]) for r in doc["rows"]}
    assert root.get("failures") == "0"


def test_a_committed_conformance_disagreement_becomes_a_failure_carrying_its_diagnosis():
    doc = json.loads(COMMITTED.read_text(encoding="utf-8"))
    row = next(r for r in doc["rows"] if r["status"] == "failed" and r["diagnosis"])
    case = row_case(row, doc["settings"]["tolerance"])
    root = ET.fromstring(junit_xml([("conformance", [case])]))
    failure = root.find("testsuite/testcase/failure")
    assert failure is not None
    assert failure.get("message").startswith(f"{row['quantity']}: max relative error ")
    assert row["diagnosis"][0]["evidence"].split(",")[0] in failure.get("message")


def test_control_characters_in_an_error_message_still_give_valid_xml():
    row = {"peer": "p", "robot": "r", "quantity": "mass_matrix", "status": "error", "reason": "bad\x00\x1b[31m"}
    root = ET.fromstring(junit_xml([("s", [row_case(row, 1e-9)])]))
    assert root.find("testsuite/testcase/error").get("message") == "mass_matrix: error: bad??[31m"
