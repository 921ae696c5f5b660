"""The package as it installs: every package folder listed in pyproject.toml, the robots and schemas shipped."""

from __future__ import annotations

from pathlib import Path

import pytest

tomllib = pytest.importorskip("tomllib")     # Python 3.11+

ROOT = Path(__file__).resolve().parents[1]


def _pyproject() -> dict:
    return tomllib.loads((ROOT / "pyproject.toml").read_text())


def test_every_package_folder_is_listed_in_pyproject():
    listed = set(_pyproject()["tool"]["setuptools"]["packages"])
    found = {".".join(p.parent.relative_to(ROOT / "src").parts) for p in (ROOT / "src").rglob("__init__.py")}
    assert found | {"phasescrew.robots"} == listed, (sorted(found - listed), sorted(listed - found))


def test_the_robots_and_schemas_ship_as_package_data():
    data = _pyproject()["tool"]["setuptools"]["package-data"]
    assert _pyproject()["tool"]["setuptools"]["package-dir"]["phasescrew.robots"] == "robots"
    assert "*.urdf" in data["phasescrew.robots"]
    assert "*.schema.json" in data["phasescrew.schemas"]
    assert list((ROOT / "robots").glob("*.urdf"))
    assert list((ROOT / "src/phasescrew/schemas").glob("*.schema.json"))


def test_the_declared_license_file_exists():
    meta = _pyproject()["project"]
    assert (ROOT / "LICENSE").read_text().startswith("MIT License")
    assert meta["license"] == "MIT" or meta["license"] == {"text": "MIT"}
    assert any(c.startswith("License :: OSI Approved :: MIT") for c in meta.get("classifiers", [])) or \
        meta["license"] == "MIT"


def test_one_version_source_and_an_spdx_license():
    meta, tool = _pyproject()["project"], _pyproject()["tool"]["setuptools"]
    assert "version" not in meta
    assert meta["dynamic"] == ["version"]
    assert tool["dynamic"]["version"] == {"attr": "phasescrew._version.__version__"}
    assert meta["license"] == "MIT"
    assert meta["license-files"] == ["LICENSE"]
    assert not [c for c in meta["classifiers"] if c.startswith("License ::")]   # PEP 639: the SPDX string alone
    # [project.urls] stays out until the project has a public home: an invented address would mislead.
    assert "urls" not in meta
