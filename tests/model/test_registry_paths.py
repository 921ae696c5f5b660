"""Where example-robot-data's URDFs are found: the site-packages folder first, the distribution's record after."""

from __future__ import annotations

import importlib.metadata
import pytest

from phasescrew.model import registry


def _recorded():
    try:
        dist = importlib.metadata.distribution("example-robot-data")
    except importlib.metadata.PackageNotFoundError:
        pytest.skip("example-robot-data is not installed")
    return dist.locate_file("cmeel.prefix/share/example-robot-data/robots")


def test_the_folder_found_on_sys_path_is_the_one_the_distribution_records():
    assert registry.erd_robots_dir() == _recorded()


def test_when_sys_path_shows_no_distribution_the_distributions_record_finds_the_folder(monkeypatch):
    want = _recorded()
    monkeypatch.setattr(registry.Path, "glob", lambda self, pattern: iter(()))     # no dist-info seen on sys.path
    assert registry.erd_robots_dir() == want
