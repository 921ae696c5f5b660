"""The reproducer set of a reduction: ``reduced.urdf``, ``reproduce.py`` and ``REPORT.md``, written as one set.

:func:`reproducer_files` builds the three texts: the example state and the expected value (:mod:`.example`),
the script (:mod:`.scripts`), and the report a peer's maintainer reads (what differs, the diagnosis, the
versions, the smallest state, the file and the script inline, what the script prints, and the reduction's
steps). The script is run once before anything is written (in a temporary folder, with this interpreter):
it must exit 1 and print the disagreement, or the set is not made. :func:`write_reproducer` writes the set
atomically (:func:`phasescrew._io.write_set`: all three files or none).
"""

from __future__ import annotations

import os
import platform
import re
import subprocess
import sys
import tempfile
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from .._io import write_set
from .._version import __version__
from ..report.result import SYMBOLS
from ..reference import captured_output
from ..reference.pinocchio import pinocchio_version
from ..reference.quantities import ARGUMENTS, BY_NAME
from .example import Example, example
from .scripts import PEER_SCRIPTS, TOLERANCE, script

__all__ = ["Reproducer", "reproducer_files", "write_reproducer", "FILES", "SCRIPT_TIMEOUT"]

#: The files of a reproducer set, in the order a reader wants them.
FILES = ("REPORT.md", "reduced.urdf", "reproduce.py")
#: Rows of the steps table in ``REPORT.md`` (the rest summed up in one row).
MAX_STEPS_SHOWN = 60
#: Seconds the check run of ``reproduce.py`` may take (the peer's import included).
SCRIPT_TIMEOUT = 300.0


@dataclass(frozen=True)
class Reproducer:
    """The set's texts (file name -> text), its example and what the script printed when it was checked."""

    files: dict
    example: Example
    output: str
    exit_code: int


def _vec(x) -> str:
    x = np.asarray(x, dtype=float)
    if x.ndim == 0:
        return f"{float(x):.6g}"
    if x.ndim == 1:
        return "(" + ", ".join(f"{v:.6g}" for v in x) + ")"
    return "[" + "; ".join(", ".join(f"{v:.6g}" for v in row) for row in x) + "]"


def _share(e: float) -> str:
    """A relative error in words, before "the scale": ``12 times``, ``88 % of``, ``3.1e-08 of``."""
    if e >= 10:
        return f"{e:.3g} times"
    return f"{100 * e:.3g} % of" if e >= 1e-3 else f"{e:.2g} of"


_MACHINE = re.compile(r"(/[^\s'\"]*)?/(tmp|root|home)/[^\s'\"]*|\S*site-packages/")


def _tags(text: str) -> str:
    """``<inertial>`` written as code (a Markdown page would take it for an HTML tag and hide it)."""
    return re.sub(r"(?<!`)(</?[A-Za-z_]+>)(?!`)", r"`\1`", text)


def _no_paths(text: str) -> str:
    """``text`` without this machine's paths (temporary files, home folders, site-packages)."""
    return _MACHINE.sub("<path>/", text)


def _run_script(files: dict, env_path: list[str]) -> tuple[int, str]:
    with tempfile.TemporaryDirectory(prefix="phasescrew-reduce-") as tmp:
        for name, text in files.items():
            Path(tmp, name).write_text(text, encoding="utf-8")
        env = dict(os.environ)
        env["PYTHONPATH"] = os.pathsep.join(p for p in env_path if p)
        done = subprocess.run([sys.executable, str(Path(tmp, "reproduce.py"))], capture_output=True, text=True,
                              env=env, timeout=SCRIPT_TIMEOUT, cwd=os.getcwd())
    out = "\n".join(line for line in done.stdout.splitlines() if line.strip())
    return done.returncode, _no_paths(out)


def _peer_version(adapter) -> str:
    try:
        return str(adapter.peer_version())
    except Exception:  # noqa: BLE001 - a version we cannot read is said as unknown
        return "(version unknown)"


def reproducer_files(reduction, *, peer: str | None = None, spec: str | None = None, adapter=None,
                     check: bool = True) -> Reproducer:
    """The three texts of ``reduction``'s set. ``peer``: the peer's short name (``adapter`` its module);
    else ``spec``: how the implementation was named (``module[:attr]``). ``check``: run the script first."""
    after = reduction.after
    chain, report = after.chain, after.report
    result = report.quantities[reduction.quantity]
    with captured_output():                          # what the peer prints (in process) is in the report already
        ex = example(chain, reduction.text, reduction.implementation, reduction.quantity, result,
                     reduction.settings["tolerance"])
    versions = {peer: _peer_version(adapter)} if peer is not None else {}
    pin = f"Pinocchio {pinocchio_version()}"
    text = script(reduction, ex, peer=peer, spec=spec, pinocchio=pin, versions=versions, chain=chain,
                  adapter=adapter)
    files = {"reduced.urdf": reduction.text, "reproduce.py": text}
    code, output = (-1, "")
    if check:
        code, output = _run_script(files, list(sys.path))
        if code != 1:
            raise RuntimeError(f"reproduce.py of the reduced {reduction.robot} exits {code}, not 1 (it should show "
                               f"the disagreement); it printed: {output[-2000:]}")
    files["REPORT.md"] = report_text(reduction, ex, peer=peer, spec=spec, versions=versions, pin=pin, output=output,
                                     script_text=text)
    return Reproducer({k: files[k] for k in FILES}, ex, output, code)


def write_reproducer(reproducer: Reproducer, out_dir) -> list[Path]:
    """Write the set into ``out_dir`` (created if missing), all three files or none."""
    out = Path(out_dir)
    return write_set({out / name: text for name, text in reproducer.files.items()})


def _state_words(ex: Example, joints) -> str:
    parts = []
    for name in ARGUMENTS[ex.quantity]:
        parts.append(f"{name} = {_vec(ex.state[name])}")
    how = "a round state" if ex.round else "the worst of the random states (no round state shows it)"
    return f"{', '.join(parts)} ({how}; joints {', '.join(f'`{j}`' for j in joints)})"


def _steps_table(reduction) -> list[str]:
    links, joints, moving = reduction.original_counts
    rows = ["| step | pass | what | links | joints | moving | bytes |", "|---|---|---|---|---|---|---|",
            f"| 0 | | the file as read (comments dropped) | {links} | {joints} | {moving} | "
            f"{len(reduction.original.encode('utf-8'))} |"]
    shown = reduction.steps if len(reduction.steps) <= MAX_STEPS_SHOWN else reduction.steps[:MAX_STEPS_SHOWN - 1]
    for s in shown:
        rows.append(f"| {s.number} | {s.pass_name} | {s.summary(4)} | {s.links} | {s.joints} | {s.moving} | "
                    f"{s.size} |")
    if len(shown) < len(reduction.steps):
        last = reduction.steps[-1]
        rows.append(f"| ... | | {len(reduction.steps) - len(shown)} more steps, the last: {last.summary(2)} | "
                    f"{last.links} | {last.joints} | {last.moving} | {last.size} |")
    return rows


def report_text(reduction, ex: Example, *, peer: str | None, spec: str | None, versions: dict, pin: str,
                output: str, script_text: str) -> str:
    """``REPORT.md``: ready to paste into the peer's tracker (module docstring)."""
    q = reduction.quantity
    links, joints, moving = reduction.counts
    who = PEER_SCRIPTS[peer][0] if peer in PEER_SCRIPTS else (peer or f"the implementation `{spec}`")
    version = versions.get(peer, "") if peer else ""
    title_who = f"{who} {version}".strip()
    title_who = title_who[0].upper() + title_who[1:]
    chain = reduction.after.chain
    sig_after, sig_before = reduction.after.signature, reduction.before.signature
    meaning = BY_NAME[q].meaning
    expected_from = ("by hand from the URDF (one link moves) and " + pin + "'s value") if ex.formula else (pin + "'s value")
    lines = [f"# {title_who}: {q} differs on a URDF of {moving} moving joint{'s' if moving != 1 else ''}", ""]
    lines += [f"**What differs.** `{q}` ({meaning}; {SYMBOLS.get(q, q)}) of the URDF below. At the state "
              f"{_state_words(ex, chain.joint_names)}, {who} gives `{_vec(ex.value)}` where the URDF gives "
              f"`{_vec(ex.expected)}` ({expected_from}). On {reduction.settings['samples']} random states "
              f"(seed {reduction.settings['seed']}) the largest difference is {_share(sig_after.max_rel_error)} the "
              f"quantity's scale (agreement means at most {reduction.settings['tolerance']:g} of it).", ""]
    if ex.formula:
        lines += ["How the expected value follows from the URDF:", ""] + [f"    {f}" for f in ex.formula] + [""]
    lines += [f"**Diagnosis** (phasescrew's, on this file): {_tags(sig_after.evidence)}", ""]
    if reduction.after.printed.strip():
        said = _no_paths("\n".join(line for line in reduction.after.printed.splitlines() if line.strip())[:1500])
        lines += [f"What {who} printed while loading and computing it:", "", "```text", said, "```", ""]
    lines += [f"**Versions.** {title_who}; Python {platform.python_version()}, numpy {np.__version__}, "
              f"{platform.system()} {platform.machine()}; expected values from {pin}; found by phasescrew "
              f"{__version__}.", ""]
    lines += [f"**The smallest state.** {_state_words(ex, chain.joint_names)}.", ""]
    needs = f"only {who}'s own package and numpy" if peer else "phasescrew (its loader), numpy and the implementation"
    lines += ["**To reproduce.** Save the URDF as `reduced.urdf` and the script beside it as `reproduce.py`, then run "
              f"`python reproduce.py` (it needs {needs}; it exits 1 while the values "
              f"differ by more than {TOLERANCE:g} of the larger of 1 and the largest expected entry).", "",
              "`reduced.urdf`:", "", "```xml", reduction.text.rstrip(), "```", "",
              "`reproduce.py`:", "", "```python", script_text.rstrip(), "```", ""]
    if output:
        lines += ["It prints:", "", "```text", output, "```", ""]
    before = reduction.before.signature
    lines += [f"**How this file was found.** `{q}` of robot `{reduction.robot}` disagrees with Pinocchio "
              f"(largest error {_share(before.max_rel_error)} the scale); phasescrew's diagnosis there: "
              f"{sig_before.phrase()}. `phasescrew reduce` cut the file down by delta debugging, every step "
              "checked with the comparison itself: the same quantity still fails and the same diagnosis still "
              f"explains it{' (naming a subset of the same links and joints)' if before.targets else ''}. "
              f"{reduction.checks} candidate files checked in {reduction.seconds:.0f} s, "
              f"{len(reduction.steps)} kept:", ""]
    lines += _steps_table(reduction) + [""]
    if reduction.refusals:
        refused = sorted(reduction.refusals.items(), key=lambda kv: (-kv[1], kv[0]))
        lines += ["Candidates refused: " + "; ".join(f"{n} because {why}" for why, n in refused) + ".", ""]
    if reduction.stopped:
        lines += [f"The search stopped early: {reduction.stopped}.", ""]
    return "\n".join(lines)
