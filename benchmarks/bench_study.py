"""Throughput and memory of `tiltgain study`: local jobs, a Dask cluster, checks, 10^5 and 10^6.

Run from the repository root after installing the project with the test extra (the Dask parts
need ``pip install '.[dask]'``; they are skipped without it):

    python benchmarks/bench_study.py                 # everything (the 10^6 study: minutes)
    python benchmarks/bench_study.py --quick         # without the 10^6 study
    python benchmarks/bench_study.py --checks-full   # the checks study on all 10,000 vehicles

It prints measured figures beside the targets of issues 17 and 18 and asserts nothing. Every
timing is a whole `tiltgain study` process (imports, sampling, the chunks, the tables, the
plot), best and median of ``--repeat`` runs (default 5), with a fresh chunk cache each run.
The machine is shared: quote figures only from a quiet machine (the load average is printed
before each part).

Targets:

* the bundled 10,000-vehicle study with ``--jobs 2``: <= 4 s;
* the same on a local Dask cluster of 2 worker processes: within 1.2x of ``--jobs 2`` (the
  workers started with each allocator setting below; the fastest is what docs/scale.md says
  to use);
* the same study with one ``checks:`` entry per vehicle (step-ayd at 30 km/h, the vehicle's
  own schedule) with ``--jobs 2``: <= 60 s, measured on all 10,000 vehicles with the compiled
  model (``--engine compiled``, what ``auto`` chooses when numba is installed), and with the
  Python integrator on 500 vehicles scaled to 10,000 (the chunks are independent, so that
  time is linear in the vehicles; ``--checks-full`` runs all 10,000);
* the peak resident memory of the parent process of a 10^6-vehicle study at the bundled 12
  speeds: < 500 MB, with the 10^5 figure beside it (measured in a child process that runs
  `write_study` with 2 local jobs and reports its own ``ru_maxrss``; the worker processes are
  not counted).
"""

from __future__ import annotations

import argparse
import os
import re
import shutil
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
STUDY = ROOT / "configs" / "studies" / "clever-spread.yaml"
STEP = ROOT / "configs" / "manoeuvres" / "step-ayd.yaml"
EXE = shutil.which("tiltgain") or str(Path(sys.executable).with_name("tiltgain"))

ALLOCATOR = {
    "nanny default (MALLOC_TRIM_THRESHOLD_=65536)": None,
    "no allocator variable": {},
    "MALLOC_TRIM_THRESHOLD_=65536, MALLOC_MMAP_THRESHOLD_=33554432":
        {"MALLOC_TRIM_THRESHOLD_": "65536", "MALLOC_MMAP_THRESHOLD_": "33554432"},
    "MALLOC_TRIM_THRESHOLD_=268435456, MALLOC_MMAP_THRESHOLD_=33554432":
        {"MALLOC_TRIM_THRESHOLD_": "268435456", "MALLOC_MMAP_THRESHOLD_": "33554432"},
}
"""The environments the Dask workers are started with (None: Dask's own nanny setting)."""


def load() -> str:
    return "load average " + " ".join(f"{x:.2f}" for x in os.getloadavg())


def study_copy(folder: Path, samples: int | None = None, checks: bool = False) -> Path:
    """The bundled study with another sample count and, optionally, one check per vehicle."""
    text = STUDY.read_text(encoding="utf-8").replace("vehicle: ../clever.yaml",
                                                     f"vehicle: {ROOT / 'configs/clever.yaml'}")
    if samples is not None:
        text = re.sub(r"(?m)^samples: \d+", f"samples: {samples}", text)
    if checks:
        text += f"checks:\n  - {{manoeuvre: {STEP}, speed: 30 km/h}}\n"
    path = folder / f"study-{samples}-{int(checks)}.yaml"
    path.write_text(text, encoding="utf-8")
    return path


def timed_study(study: Path, folder: Path, *extra: str, repeat: int = 5) -> list[float]:
    """Wall-clock seconds of whole `tiltgain study` processes (a fresh cache each)."""
    times = []
    for i in range(repeat):
        out, cache = folder / f"out{i}", folder / f"cache{i}"
        t0 = time.perf_counter()
        subprocess.run([EXE, "study", str(study), "--out", str(out), "--cache", str(cache),
                        "-q", *extra], check=True)
        times.append(time.perf_counter() - t0)
        shutil.rmtree(out, ignore_errors=True)
        shutil.rmtree(cache, ignore_errors=True)
    return times


def show(label: str, times: list[float], target: str = "") -> None:
    best, median = min(times), statistics.median(times)
    print(f"  {label:<58} best {best:6.2f} s  median {median:6.2f} s"
          + (f"   {target}" if target else ""))


def parent_rss(study: Path, folder: Path) -> tuple[float, float]:
    """(peak resident memory of the parent [MB], wall-clock [s]) of one study run by
    `write_study` with 2 local jobs in a child process."""
    code = ("import resource, sys, time\n"
            "from tiltgain.workflows.study import write_study\n"
            "t0 = time.perf_counter()\n"
            "write_study(sys.argv[1], sys.argv[2], jobs=2, cache=sys.argv[3])\n"
            "t = time.perf_counter() - t0\n"
            "print(resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024, t)\n")
    proc = subprocess.run([sys.executable, "-c", code, str(study), str(folder / "o"),
                           str(folder / "c")], check=True, capture_output=True, text=True)
    shutil.rmtree(folder / "o", ignore_errors=True)
    shutil.rmtree(folder / "c", ignore_errors=True)
    rss, seconds = proc.stdout.split()
    return float(rss), float(seconds)


def dask_part(study: Path, folder: Path, repeat: int, local: float) -> None:
    try:
        import dask
        from dask.distributed import LocalCluster
    except ImportError:
        print("  dask.distributed not installed: the Dask figures are skipped")
        return
    base = dict(dask.config.get("distributed.nanny.pre-spawn-environ"))
    for label, env in ALLOCATOR.items():
        settings = {}
        if env is not None:
            pre = {k: v for k, v in base.items() if not k.startswith("MALLOC_")}
            pre.update(env)
            settings = {"distributed.nanny.pre-spawn-environ": pre}
        with dask.config.set(settings), LocalCluster(
                n_workers=2, threads_per_worker=1, processes=True, dashboard_address=None,
                protocol="tcp://") as cluster:
            address = cluster.scheduler_address
            timed_study(study_copy(folder, 500), folder, "--scheduler", address, repeat=1)
            times = timed_study(study, folder, "--scheduler", address, repeat=repeat)
        show(f"Dask, 2 workers, {label}", times,
             f"{min(times) / local:.2f}x --jobs 2 (target <= 1.2x)")


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--repeat", type=int, default=5)
    parser.add_argument("--quick", action="store_true", help="leave out the 10^6 study")
    parser.add_argument("--checks-full", action="store_true",
                        help="run the checks study on all 10,000 vehicles")
    args = parser.parse_args()
    with tempfile.TemporaryDirectory() as tmp:
        folder = Path(tmp)
        print(f"10,000-vehicle study ({STUDY.relative_to(ROOT)}), whole processes; {load()}")
        jobs2 = timed_study(STUDY, folder, "--jobs", "2", repeat=args.repeat)
        show("--jobs 2", jobs2, f"target <= 4 s ({min(jobs2) / 4:.2f} of it)")
        jobs1 = timed_study(STUDY, folder, "--jobs", "1", repeat=args.repeat)
        show("--jobs 1", jobs1, f"({min(jobs1) / min(jobs2):.2f}x --jobs 2)")
        cache = folder / "kept"
        subprocess.run([EXE, "study", str(STUDY), "--out", str(folder / "k"), "--cache",
                        str(cache), "--jobs", "2", "-q"], check=True)
        rerun = []
        for _ in range(args.repeat):
            t0 = time.perf_counter()
            subprocess.run([EXE, "study", str(STUDY), "--out", str(folder / "k"), "--cache",
                            str(cache), "-q"], check=True)
            rerun.append(time.perf_counter() - t0)
        show("the same again, every chunk found in the cache", rerun)

        print(f"\nDask; {load()}")
        dask_part(STUDY, folder, args.repeat, min(jobs2))

        print(f"\nOne check per vehicle (step-ayd at 30 km/h, own schedule), --jobs 2; {load()}")
        from tiltgain.nonlinear.compiled import available

        if available():
            times = timed_study(study_copy(folder, 10_000, checks=True), folder, "--jobs", "2",
                                "--engine", "compiled", repeat=min(args.repeat, 3))
            show("10,000 vehicles, --engine compiled (auto's choice)", times,
                 f"target <= 60 s ({min(times) / 60:.2f} of it)")
        else:
            print("  numba not installed (pip install '.[fast]'): no compiled figure")
        n = 10_000 if args.checks_full else 500
        times = timed_study(study_copy(folder, n, checks=True), folder, "--jobs", "2",
                            "--engine", "python",
                            repeat=1 if n > 1000 else min(args.repeat, 3))
        scaled = [t * 10_000 / n for t in times]
        show(f"{n} vehicles, --engine python" + ("" if n == 10_000 else ", scaled to 10,000"),
             scaled, f"target <= 60 s ({min(scaled) / 60:.2f} of it)")

        print(f"\nParent memory (write_study, 2 local jobs, plots); {load()}")
        sizes = [100_000] if args.quick else [100_000, 1_000_000]
        for size in sizes:
            rss, seconds = parent_rss(study_copy(folder, size), folder)
            target = "target < 500 MB" if size == 1_000_000 else ""
            print(f"  {size:>9,} vehicles: parent peak RSS {rss:7.1f} MB, {seconds:7.1f} s  "
                  f"({seconds / size * 1e3:.3f} ms a vehicle)   {target}")


if __name__ == "__main__":
    main()
