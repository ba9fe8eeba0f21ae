"""Throughput of `tiltgain study`: one core, local processes, Dask, whole process.

Run from the repository root after installing the project (Dask parts need
``pip install '.[dask]'``; they are skipped without it):

    python benchmarks/bench_study.py

Prints measured figures (the inputs of docs/scale.md) and ratios; asserts nothing. The
machine is shared: the ratios move less than the absolute figures.
"""

from __future__ import annotations

import dataclasses
import resource
import shutil
import subprocess
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
STUDY = ROOT / "configs" / "studies" / "clever-spread.yaml"


def timed(func, *args, **kwargs) -> float:
    t0 = time.perf_counter()
    func(*args, **kwargs)
    return time.perf_counter() - t0


def main() -> None:
    from tiltgain import load_study, run_study
    from tiltgain.design.sampling import sample

    spec = load_study(STUDY)
    small = dataclasses.replace(spec, samples=2000)
    s = sample(small)
    run_study(small, sample(dataclasses.replace(spec, samples=100)), jobs=1)  # warm-up
    one = timed(lambda: run_study(small, s, jobs=1))
    two = timed(lambda: run_study(small, s, jobs=2))
    print(f"{'2000 vehicles, in-process, one core:':<52} {one:6.2f} s  {s.size / one:7.0f} "
          "vehicles/s")
    print(f"{'2000 vehicles, --jobs 2 (local processes):':<52} {two:6.2f} s  "
          f"{s.size / two:7.0f} vehicles/s  ({one / two:.2f}x one core)")

    try:
        import dask
        from dask.distributed import LocalCluster
    except ImportError:
        print("dask.distributed not installed: Dask figures skipped")
    else:
        # Dask's nanny sets MALLOC_TRIM_THRESHOLD_=65536 in its workers; setting it at all
        # turns off glibc's adaptive mmap threshold, so every numpy temporary above 128 kB
        # is mapped and unmapped again. Measured both ways (docs/scale.md).
        env = dict(dask.config.get("distributed.nanny.pre-spawn-environ"))
        env.pop("MALLOC_TRIM_THRESHOLD_", None)
        for label, settings in (("default nanny environment", {}),
                                ("without MALLOC_TRIM_THRESHOLD_",
                                 {"distributed.nanny.pre-spawn-environ": env})):
            with dask.config.set(settings), LocalCluster(
                    n_workers=2, threads_per_worker=1, processes=True,
                    dashboard_address=None, protocol="tcp://") as cluster:
                addr = cluster.scheduler_address
                # Warm-up: every worker imports tiltgain and numpy once (4 tasks, 2 workers).
                run_study(small, sample(dataclasses.replace(spec, samples=100)),
                          scheduler=addr, chunk_size=25)
                dask2 = timed(run_study, small, s, scheduler=addr)
                # Overhead per task: 200 one-vehicle chunks against one 200-vehicle chunk.
                tiny = dataclasses.replace(spec, samples=200)
                t_s = sample(tiny)
                many = timed(run_study, tiny, t_s, scheduler=addr, chunk_size=1)
                single = timed(run_study, tiny, t_s, jobs=1, chunk_size=200)
            print(f"2000 vehicles, Dask, 2 worker processes, {label}:")
            print(f"{'':<52} {dask2:6.2f} s  {s.size / dask2:7.0f} vehicles/s  "
                  f"({one / dask2:.2f}x one core)")
            per_task = (many - single) / t_s.size
            print(f"{'  overhead per task (200 one-vehicle chunks):':<52} "
                  f"{1e3 * per_task:6.1f} ms per task")

    exe = shutil.which("tiltgain") or str(Path(sys.executable).with_name("tiltgain"))
    with tempfile.TemporaryDirectory() as tmp:
        whole = timed(lambda: subprocess.run([exe, "study", str(STUDY), "--out", f"{tmp}/s",
                                              "-q"], check=True))
        rss = resource.getrusage(resource.RUSAGE_CHILDREN).ru_maxrss / 1024
        resume = timed(lambda: subprocess.run([exe, "study", str(STUDY), "--out", f"{tmp}/s",
                                               "-q"], check=True))
    print(f"{'`tiltgain study` 10,000 vehicles, whole process:':<52} {whole:6.2f} s   "
          f"target <= 30 s  ({whole / 30:.2f} of target)")
    print(f"{'  the same again, every chunk found finished:':<52} {resume:6.2f} s")
    print(f"{'  peak resident memory of a child process:':<52} {rss:6.0f} MB")


if __name__ == "__main__":
    main()
