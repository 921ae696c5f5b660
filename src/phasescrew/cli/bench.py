"""``phasescrew bench``: time the engine against Pinocchio, side by side; write bench.json and bench.md."""
from __future__ import annotations

from ..errors import InvalidInputError
from .options import default_output, output_folder


def add_arguments(parser) -> None:
    from ..bench import DEFAULT_ROBOTS, ROBOT_BATCH
    batches = ", ".join(f"{k} {v}" for k, v in ROBOT_BATCH.items())
    parser.add_argument("--robot", action="append", metavar="NAME",
                        help=f"robot to time (repeatable; default {' '.join(DEFAULT_ROBOTS)})")
    parser.add_argument("--batch", type=int, default=None,
                        help=f"states per batch for every robot (default per robot: {batches}; others 1000)")
    parser.add_argument("--repeat", type=int, default=7, help="alternating runs per pair (default 7)")
    parser.add_argument("--threads", type=int, action="append", metavar="N",
                        help="thread count of the compiled backend and of Pinocchio's batched calls (repeatable; "
                             "default 1 and every core)")
    parser.add_argument("--backend", action="append", choices=("compiled", "numpy"),
                        help="backend to time (repeatable; default both)")
    parser.add_argument("--out", default=None,
                        help="output folder (default reports/bench, unless it holds files git tracks)")
    parser.add_argument("--memory-robot", default="xarm7", help="robot of the peak-memory runs (default xarm7)")
    parser.add_argument("--memory-batch", type=int, default=1_000_000,
                        help="states of the peak-memory runs, fresh processes (default 1000000; 0 skips them)")
    parser.add_argument("--no-latency", action="store_true",
                        help="skip the cold-compile and start-up latency runs (fresh processes, a few minutes)")
    parser.add_argument("--no-cold-validate", action="store_true",
                        help="skip the plain validate on an empty kernel cache (part of the latency runs)")
    parser.add_argument("--jobs-robot", default="xarm7", help="robot of the validate --jobs runs (default xarm7)")
    parser.add_argument("--jobs-samples", type=int, default=100_000,
                        help="states of the validate --jobs 1 / --jobs 2 runs (default 100000; 0 skips them)")


def run(args, stdout, stderr) -> int:
    from ..bench import DEFAULT_ROBOTS, run_bench
    if (args.batch is not None and args.batch < 1) or args.repeat < 1 or args.memory_batch < 0 \
            or args.jobs_samples < 0 or any(t < 1 for t in args.threads or ()):
        raise InvalidInputError("--batch, --repeat and --threads must be positive, --memory-batch and "
                                "--jobs-samples non-negative")
    args.out = str(default_output(args, "reports/bench", "bench"))   # no tracked file overwritten by default
    output_folder(args.out)                                  # unwritable --out: exit 2 before any work
    robots = tuple(args.robot or DEFAULT_ROBOTS)
    backends = tuple(dict.fromkeys(args.backend or ("compiled", "numpy")))
    memory = (args.memory_robot, args.memory_batch) if args.memory_batch else None
    result = run_bench(robots, args.batch, args.repeat, args.out, threads=args.threads, backends=backends,
                       memory=memory, with_latency=not args.no_latency, cold_validate=not args.no_cold_validate,
                       jobs=(args.jobs_robot, args.jobs_samples) if args.jobs_samples > 0 else None,
                       progress=lambda msg: print(f"bench: {msg}", file=stderr))
    print("µs per state, ours / Pinocchio (best of the alternating runs)", file=stdout)
    for r in result["rows"]:
        if r["out_reused"]:
            continue
        peer = r["peer"] + (" per state" if r["per_state_loop"] else "")
        print(f"  {r['robot']:14s} {r['backend']:8s} {r['threads']} thr  {r['quantity']:17s} "
              f"{r['ours_best_us']:9.3f} / {r['peer_best_us']:9.3f}  ratio {r['ratio_best']:5.2f}  ({peer})",
              file=stdout)
    for g in result["growth"]:
        if g["backend"] == "compiled" and g["target"] is not None:
            print(f"growth in dof, {g['quantity']} vs {g['peer']}: k = {g['ours']:.2f} (target ≤ {g['target']:g})",
                  file=stdout)
    lat = result.get("latency")
    if lat:
        print(f"cold compile of every kernel {lat['cold_compile_all_kernels_s']:.1f} s in one process, "
              f"{lat['cold_compile_all_kernels_parallel_s']:.1f} s in {lat['compile_jobs']}; first call "
              f"{lat['ratio_auto_to_numpy_pinocchio']:.1f} x import numpy, pinocchio (auto: numpy), "
              f"{lat['ratio_warm_to_numpy_pinocchio']:.1f} x (compiled, warm cache)", file=stdout)
    if result.get("jobs"):
        j = result["jobs"]
        print(f"validate {j['robot']} --samples {j['samples']}: " + ", ".join(
            f"--jobs {r['jobs']} {r['states_per_s']:.0f} states/s" for r in j["runs"]), file=stdout)
    print(f"wrote {args.out}/bench.json and {args.out}/bench.md", file=stdout)
    return 0
