"""``phasescrew warm-up``: compile (or check) every compiled kernel into the disk cache, for images and CI caches.

``phasescrew warm-up [--jobs N]`` compiles the kernels the cache lacks in up to N worker processes (default:
the cores not busy now, at least one), then loads and self-tests every kernel, and says what it did and where the cache is
(``PHASESCREW_CACHE_DIR``, else ``~/.cache/phasescrew``: keep that folder in a CI cache or bake it into an
image, and later runs load the kernels instead of compiling them). Exit 0 when every kernel is ready; 2 when
the cache cannot be written or a kernel fails its self-test (one line saying which).
"""

from __future__ import annotations

from .options import positive_int

__all__ = ["add_arguments", "run"]


def add_arguments(parser) -> None:
    parser.add_argument("--jobs", type=positive_int, default=None, metavar="N",
                        help="worker processes compiling side by side (default: the cores not busy now, at least "
                             "one)")


def run(args, stdout, stderr) -> int:
    import time

    from ..engine import compiled
    t0 = time.perf_counter()
    compiled_now = compiled.load_kernels(compiled.KERNEL_NAMES, args.jobs)
    seconds = time.perf_counter() - t0
    total = len(compiled.KERNEL_NAMES)
    if compiled_now:
        what = f"compiled {len(compiled_now)} of {total} kernels"
    else:
        what = f"all {total} kernels were in the cache"
    print(f"{what}; every kernel loaded and self-tested in {seconds:.1f} s; cache: {compiled.cache_folder()}",
          file=stdout)
    return 0
