"""``phasescrew paper [--out DIR] [--samples N] [--seed S] [--quick]``: the paper's verdict.

Writes ``paper.json`` (schema ``phasescrew.paper/1``), ``paper.md`` and the
figures (``fig2.png``, ``fig4.png``, ``fig5.png``, the bound plot, ...) into
``DIR`` (default ``reports/paper``). Exit code 0 when every part ran (a
``fails`` verdict about the paper is a result, not an error), 1 when a part
(controllers or bound) could not run; the report then says so. On a terminal a
progress bar shows the part running and the controller simulations done;
Ctrl-C ends the run within moments (its worker processes are killed), exit 130.
"""

from __future__ import annotations


from .options import default_output, output_folder, positive_int

#: Where ``phasescrew paper`` writes without ``--out``.
DEFAULT_OUT = "reports/paper"


def add_arguments(parser) -> None:
    from ..paper.report import DEFAULT_SAMPLES
    parser.add_argument("--out", default=None, metavar="DIR",
                        help="output directory (default: reports/paper, unless it holds files git tracks)")
    parser.add_argument("--samples", type=positive_int, default=DEFAULT_SAMPLES, metavar="N",
                        help=f"random states per robot for the equations (default: {DEFAULT_SAMPLES})")
    parser.add_argument("--seed", type=int, default=0, metavar="S", help="random seed (default: 0)")
    parser.add_argument("--quick", action="store_true",
                        help="short controller runs and a small bound (a smoke test, not the verdict)")


def run(args, stdout, stderr) -> int:
    from ..paper.report import write_report
    from ._progress import Progress
    args.out = str(default_output(args, DEFAULT_OUT, "paper"))   # no tracked file overwritten by default
    out = output_folder(args.out)                            # unwritable --out: exit 2 before any work
    with Progress(stderr, 3, "paper", unit="part") as bar:
        started: list[str] = []

        def progress(text: str) -> None:
            part, _, detail = text.partition(": ")
            if detail:
                bar.advance(f"{detail} done", n=0)
                return
            if started:
                bar.advance("", n=1)
            started.append(part)
            bar.stage(f"paper: {part}")
        report = write_report(out, samples=args.samples, seed=args.seed, quick=args.quick,
                              progress=progress if bar.on else None)
    rows = report["equations"]
    counts = {v: sum(r["verdict"] == v for r in rows) for v in ("holds", "fails", "undefined")}
    print(f"phasescrew paper: {len(rows)} equation rows ({counts['holds']} holds, {counts['fails']} fails, "
          f"{counts['undefined']} undefined), {len(report['controllers'])} controller runs, "
          f"{len(report['claims'])} claims, {len(report['bounds'])} bound points", file=stdout)
    print(f"wrote {out / 'paper.json'} and {out / 'paper.md'} ({len(report['figures'])} figures)", file=stdout)
    for part, err in report["errors"].items():
        print(f"phasescrew paper: {part} did not run: {err}", file=stderr)
    return 1 if report["errors"] else 0
