"""What must keep holding for untrusted URDFs: nothing but the URDF itself is ever opened.

Meshes, xacro includes, XInclude, external entities and DTDs name files;
the loader opens none of them. Watched with an audit hook on every
``open`` of a child process (audit hooks cannot be removed, and one in
the test process would slow every later test): the child loads each case,
as text and as a file, and reports what it opened and what came out. DTDs
and entities are refused before expansion, XInclude elements are ignored
like any unknown element (urdfdom ignores them too) and never expanded.
"""

from __future__ import annotations

import json
import os
import subprocess
import sys
import textwrap

import pytest

from urdf_texts import BASE

CASES = ("mesh", "package-mesh", "xinclude", "xacro-include", "external-entity", "external-dtd", "parameter-entity")


def _references(secret: str) -> dict[str, str]:
    """URDF texts that each name the file ``secret`` in a way some XML or URDF tool would open it."""
    link = '<link name="base"/>'
    return {
        "mesh": BASE.replace(link, f'<link name="base"><visual><geometry><mesh filename="{secret}"/></geometry>'
                                   f'</visual><collision><geometry><mesh filename="file://{secret}"/></geometry>'
                                   '</collision></link>'),
        "package-mesh": BASE.replace(link, '<link name="base"><visual><geometry><mesh filename="package://x/'
                                           f'{secret}"/></geometry></visual></link>'),
        "xinclude": BASE.replace(link, link + f'<xi:include xmlns:xi="http://www.w3.org/2001/XInclude" '
                                              f'href="{secret}" parse="text"/>'),
        "xacro-include": BASE.replace(link, link + f'<xacro:include filename="{secret}"/>'),
        "external-entity": f'<?xml version="1.0"?>\n<!DOCTYPE r [<!ENTITY x SYSTEM "{secret}">]>\n'
                           + BASE.replace('name="r"', 'name="&x;"'),
        "external-dtd": f'<!DOCTYPE robot SYSTEM "{secret}">\n' + BASE,
        "parameter-entity": f'<!DOCTYPE r [<!ENTITY % p SYSTEM "{secret}"> %p;]>\n' + BASE,
    }


CHILD = textwrap.dedent('''
    import json, os, sys, warnings
    import phasescrew as ps
    opened = None
    def hook(event, args):
        if opened is not None and event == "open" and args and isinstance(args[0], (str, bytes, os.PathLike)):
            opened.append(os.fsdecode(args[0]))
    sys.addaudithook(hook)
    out = {}
    for key, source in json.load(sys.stdin).items():
        opened = []
        with warnings.catch_warnings():
            warnings.simplefilter("ignore", ps.URDFWarning)
            try:
                chain = ps.load_urdf(source)
                result = {"chain": [chain.name, list(chain.joint_names)]}
            except ps.URDFError as exc:
                result = {"error": str(exc)}
        result["opened"], opened = opened, None
        out[key] = result
    print(json.dumps(out))
''')


@pytest.fixture(scope="module")
def loads(tmp_path_factory):
    """``(case, as_file) -> {"opened": [...], "chain" or "error": ...}``, from one child process."""
    folder = tmp_path_factory.mktemp("safety")
    secret = folder / "secret.dat"
    secret.write_text("<robot name='leak'/>")
    sources = {}
    for case, text in _references(str(secret)).items():
        path = folder / f"{case}.urdf"
        path.write_text(text)
        sources[f"{case}|text"], sources[f"{case}|file"] = text, str(path)
    env = dict(os.environ, PYTHONPATH=os.pathsep.join(p for p in sys.path if p))
    child = subprocess.run([sys.executable, "-c", CHILD], input=json.dumps(sources), capture_output=True, text=True,
                           env=env, timeout=120, check=True)
    results = json.loads(child.stdout)
    return {(k.split("|")[0], k.endswith("|file")): (v, sources[k]) for k, v in results.items()}


@pytest.mark.parametrize("case", CASES)
@pytest.mark.parametrize("as_file", [False, True], ids=["text", "file"])
def test_files_the_urdf_names_are_never_opened(loads, case, as_file):
    result, source = loads[case, as_file]
    assert not any("secret" in path for path in result["opened"]), result["opened"]
    assert result["opened"] == ([source] if as_file else [])           # the URDF itself, nothing else
    if case in ("external-entity", "external-dtd", "parameter-entity"):
        assert "refused" in result.get("error", "")
    elif case == "xacro-include":
        assert "run xacro first" in result.get("error", "")
    else:                                   # meshes and XInclude: ignored, the model is the one without them
        assert result.get("chain") == ["r", ["j1", "j2"]], result
