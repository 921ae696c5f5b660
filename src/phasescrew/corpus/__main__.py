"""Write the frozen Pinocchio values of the importer-bug corpus (src/phasescrew/corpus/data/<entry>.json).

    python -m phasescrew.corpus            # every entry (writes src/phasescrew/corpus/data)
    python -m phasescrew.corpus --check    # exit 1 when a committed file differs from a fresh run

Values come from phasescrew.corpus.reference_values (PinocchioReference.evaluate, the one reference path) at
the entry's fixed states (draw_states(chain, STATES, SEED)). Floats are written with repr (17 significant
digits), so a file regenerates bit for bit on the same Pinocchio.
"""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path

import numpy as np

from phasescrew import corpus

DATA = Path(corpus.__file__).parent / "data"


def document(entry) -> dict:
    ref = corpus.reference_values(entry)
    return {"format": corpus.FORMAT, "entry": entry.name, "urdf": entry.urdf, "catches": entry.catches,
            "pinocchio": ref["pinocchio"], "seed": corpus.SEED,
            "states": {k: np.asarray(v).tolist() for k, v in ref["states"].items()},
            "values": {k: np.asarray(v).tolist() for k, v in ref["values"].items()}}


def text(entry) -> str:
    return json.dumps(document(entry), indent=None, separators=(",", ":")) + "\n"


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--check", action="store_true", help="compare with the committed files, write nothing")
    args = parser.parse_args(argv)
    bad = []
    for entry in corpus.ENTRIES:
        path = DATA / f"{entry.name}.json"
        new = text(entry)
        if args.check:
            if not path.exists() or path.read_text() != new:
                bad.append(entry.name)
        else:
            path.write_text(new)
    if bad:
        print("differ from a fresh run: " + ", ".join(bad), file=sys.stderr)
        return 1
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
