"""Reliability (issue 17): every reproducer of the issue, as a test.

No user file is ever deleted (the replace rule by record), ``extends:`` reads only tiltgain
vehicle files and quotes nothing else, studies survive damage (a verified chunk cache outside
``--out``) and company (a lock), every sampled vehicle is a vehicle, and the inputs are
bounded at their edges. Each case ends with exit 0, 1 or 2 and one line, or exit 3 naming
what failed; never a traceback.
"""

from __future__ import annotations

import fcntl
import json
import os
import re
import resource
import shutil
import signal
import socket
import struct
import subprocess
import sys
import threading
import time
from pathlib import Path

import numpy as np
import pytest

from tiltgain.errors import ConfigError
from tiltgain.io.inputs.vehicle_file import load_config
from tiltgain.io.staging import MANIFEST
from tiltgain.io.staging.output_folder import read_manifest

ROOT = Path(__file__).resolve().parents[1]
CLEVER = ROOT / "configs" / "clever.yaml"
EQ57 = ROOT / "tests" / "golden" / "clever-eq57.yaml"
"""The bundled file on eq 57 (sweep --robust needs the first-order servo)."""
STEP = ROOT / "configs" / "manoeuvres" / "step-ayd.yaml"
SECRET = "hunter2-do-not-print"


def one_line(result, codes=(2,)):
    """The one error line of a command that failed with one of ``codes``."""
    assert result.exit_code in codes, result.output
    lines = [x for x in result.output.splitlines() if x.startswith("tiltgain:")]
    assert len(lines) == 1, result.output
    assert "Traceback" not in result.output
    return lines[0]


def study_file(tmp_path: Path, body: str = "", samples: int = 24, name: str = "s.yaml") -> Path:
    path = tmp_path / name
    path.write_text(f"name: small\nvehicle: {CLEVER}\nmethod: sobol\nsamples: {samples}\n"
                    "seed: 7\nparameters:\n  lateral.sigma_f: {uniform: [0.1 m, 0.25 m]}\n"
                    "  hydraulics.K_xv: {uniform: [0.35 1/rad, 0.5 1/rad]}\n" + body,
                    encoding="utf-8")
    return path


# --------------------------------------------------------------------------------------------
# Files a user keeps beside outputs.


@pytest.mark.parametrize("name", ["schedule.txt", "bode.txt", "study.notes.md", "README.md"])
def test_a_users_file_beside_outputs_is_never_removed(cli, tmp_path, name):
    out = tmp_path / "out"
    assert cli("sweep", CLEVER, "--out", out, "--no-plots", "--speeds", "30").exit_code == 0
    assert set(read_manifest(out)) == {"schedule.csv", "schedule.meta.json", "schedule.h",
                                       "schedule.json"}
    (out / name).write_text("mine\n")
    line = one_line(cli("sweep", CLEVER, "--out", out, "--no-plots", "--speeds", "30,60"))
    assert name in line and "--out" in line
    assert (out / name).read_text() == "mine\n"
    assert "60," not in (out / "schedule.csv").read_text()      # the old folder, untouched


def test_a_subfolder_is_never_removed_whatever_its_name(cli, tmp_path):
    out = tmp_path / "out"
    assert cli("sweep", CLEVER, "--out", out, "--no-plots", "--speeds", "30").exit_code == 0
    (out / ".tiltgain-chunks").mkdir()
    (out / ".tiltgain-chunks" / "thesis.tex").write_text("mine")
    line = one_line(cli("sweep", CLEVER, "--out", out, "--no-plots", "--speeds", "30"))
    assert "folder '.tiltgain-chunks'" in line
    assert (out / ".tiltgain-chunks" / "thesis.tex").read_text() == "mine"


def test_a_folder_without_a_record_is_not_replaced(cli, tmp_path):
    out = tmp_path / "out"
    out.mkdir()
    (out / "schedule.csv").write_text("a table I made by hand\n")
    line = one_line(cli("sweep", CLEVER, "--out", out, "--no-plots"))
    assert "no record that tiltgain wrote it" in line
    assert (out / "schedule.csv").read_text() == "a table I made by hand\n"


def test_replacing_removes_only_what_the_record_names(tmp_path):
    from tiltgain.io.staging import staged_output

    out = tmp_path / "out"
    with staged_output(out) as stage:
        (stage / "a.csv").write_text("1")
    with staged_output(out) as stage:
        (stage / "b.csv").write_text("2")
    assert sorted(p.name for p in out.iterdir()) == [MANIFEST, "b.csv"]
    assert sorted(p.name for p in tmp_path.iterdir()) == ["out"]


@pytest.mark.parametrize("length", [200, 240, 255])
@pytest.mark.slow
def test_any_legal_out_name_is_usable(cli, tmp_path, length):
    out = tmp_path / ("o" * length)
    for _ in range(2):       # written, then replaced
        assert cli("sweep", CLEVER, "--out", out, "--no-plots", "--speeds", "30").exit_code == 0
    assert (out / "schedule.csv").exists()
    assert sorted(p.name for p in tmp_path.iterdir()) == [out.name]
    line = one_line(cli("sweep", CLEVER, "--out", tmp_path / ("o" * 256), "--no-plots"))
    assert "longer than 255 bytes" in line


# --------------------------------------------------------------------------------------------
# A study checks --out first and keeps its cache outside it.


def test_study_checks_out_before_any_work(cli, tmp_path):
    home = tmp_path / "home"
    (home / "Documents").mkdir(parents=True)
    (home / "Documents" / "letter.txt").write_text("dear")
    line = one_line(cli("study", study_file(tmp_path), "--out", home, "--jobs", "1"))
    assert "--out" in line
    assert sorted(p.name for p in home.rglob("*")) == ["Documents", "letter.txt"]
    assert sorted(p.name for p in tmp_path.iterdir()) == ["home", "s.yaml"]   # no cache


@pytest.mark.slow
def test_the_cache_is_kept_and_an_unchanged_rerun_finds_every_chunk(cli, tmp_path):
    study = study_file(tmp_path)
    out = tmp_path / "out"
    first = cli("study", study, "--out", out, "--jobs", "1", "--chunk-size", "5",
                "--no-plots")
    assert first.exit_code == 0, first.output
    cache = tmp_path / ".out.tiltgain-cache"
    assert len(list(cache.glob("*.chunk"))) == 5 and (cache / "CACHEDIR.TAG").is_file()
    assert not any(p.is_dir() for p in out.iterdir())            # nothing of the cache in out
    table = (out / "study.csv").read_bytes()
    again = cli("study", study, "--out", out, "--jobs", "1", "--chunk-size", "5",
                "--no-plots")
    assert again.exit_code == 0 and "5 chunks, 5 found finished" in again.output
    assert (out / "study.csv").read_bytes() == table


def test_a_second_study_on_the_same_cache_exits_naming_the_first(cli, tmp_path):
    study = study_file(tmp_path)
    cache = tmp_path / "cache"
    cache.mkdir()
    (cache / "CACHEDIR.TAG").write_text("Signature: 8a477f597d28d172789f06886806bc55\n")
    with open(cache / "lock", "w") as fh:           # as a running study holds it
        fh.write("4242\n")
        fh.flush()
        fcntl.flock(fh.fileno(), fcntl.LOCK_EX)
        line = one_line(cli("study", study, "--out", tmp_path / "out", "--cache", cache))
    assert "in use by another tiltgain study (pid 4242)" in line
    assert not (tmp_path / "out").exists()


def test_the_cache_lock_is_not_held_by_a_forked_child(tmp_path):
    """A child the study forks (a local worker, the plot child) holds no copy of the lock, so
    a child that outlives its killed parent never keeps a rerun out."""
    from tiltgain.io.staging.chunk_cache import ChunkCache

    cache = ChunkCache(tmp_path / "cache")
    cache.open()
    read, write = os.pipe()
    ready_r, ready_w = os.pipe()
    pid = os.fork()
    if pid == 0:                                     # the child: waits until told to end
        os.close(write)
        os.write(ready_w, b"r")                      # (its fork handlers have run)
        os.read(read, 1)
        os._exit(0)
    try:
        os.close(read)
        os.close(ready_w)
        assert os.read(ready_r, 1) == b"r"
        cache.close()                                # the parent ends; the child lives on
        again = ChunkCache(tmp_path / "cache")
        again.open()                                 # not "in use by another study"
        again.close()
    finally:
        os.close(write)
        os.close(ready_r)
        os.waitpid(pid, 0)


def _children(pid: int) -> set[int]:
    found: set[int] = set()
    for task in Path(f"/proc/{pid}/task").glob("*"):
        try:
            found |= {int(x) for x in (task / "children").read_text().split()}
        except OSError:
            pass
    return found


@pytest.mark.slow
def test_a_study_killed_with_its_workers_running_resumes_at_once(tmp_path):
    """SIGKILL on a study with --jobs 2 and plots: its workers and its plot child cannot be
    told, so they notice their parent is gone and exit, and a rerun straight after is not
    locked out: it resumes."""
    study = study_file(tmp_path, samples=1500)
    out = tmp_path / "out"
    args = ["study", str(study), "--out", str(out), "--jobs", "2", "--chunk-size", "50"]
    proc = subprocess.Popen([sys.executable, "-m", "tiltgain", *args],
                            stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    cache = tmp_path / ".out.tiltgain-cache"
    deadline = time.monotonic() + 120
    while not _chunk_files(cache) and time.monotonic() < deadline and proc.poll() is None:
        time.sleep(0.05)
    workers = _children(proc.pid)              # the plot child and the pool's workers
    proc.send_signal(signal.SIGKILL)
    proc.wait()
    assert not out.exists()
    assert len(workers) == 3, f"the study ended before it was killed ({workers})"
    result = subprocess.run([sys.executable, "-m", "tiltgain", *args], capture_output=True,
                            text=True, timeout=300)
    assert result.returncode == 0, result.stderr
    assert re.search(r"30 chunks, [1-9][0-9]? found finished", result.stdout), result.stdout
    deadline = time.monotonic() + 10
    while any(Path(f"/proc/{w}").exists() and
              "zombie" not in Path(f"/proc/{w}/status").read_text(errors="replace")
              for w in workers if Path(f"/proc/{w}/status").exists()) and \
            time.monotonic() < deadline:
        time.sleep(0.1)
    alive = [w for w in workers if Path(f"/proc/{w}/status").exists() and "zombie" not in
             Path(f"/proc/{w}/status").read_text(errors="replace")]
    assert not alive, f"workers {alive} outlived their killed study"


def test_a_cache_folder_that_is_not_a_cache_is_refused(cli, tmp_path):
    folder = tmp_path / "mine"
    folder.mkdir()
    (folder / "notes.txt").write_text("x")
    line = one_line(cli("study", study_file(tmp_path), "--out", tmp_path / "o", "--cache",
                        folder))
    assert "--cache" in line and "not a tiltgain chunk cache" in line
    assert sorted(p.name for p in folder.iterdir()) == ["notes.txt"]
    line = one_line(cli("study", study_file(tmp_path), "--out", tmp_path / "o", "--cache",
                        tmp_path / "o" / "c"))
    assert "inside one another" in line


def _chunk_files(cache: Path) -> list[Path]:
    return sorted(cache.glob("*.chunk"))


def _damage_negative_gain(path: Path) -> None:
    """A chunk whose content was changed and its digest made to match (a forged file): only
    the check of its values can tell."""
    import hashlib

    raw = path.read_bytes()
    first, head, body = raw.split(b"\n", 2)
    doc = json.loads(head)
    body = bytearray(body)
    body[0:8] = struct.pack("<d", -0.5)              # the first gain of the first vehicle
    doc["sha256"] = hashlib.sha256(bytes(body)).hexdigest()
    path.write_bytes(first + b"\n" + json.dumps(doc).encode() + b"\n" + bytes(body))


def _damage_status(path: Path) -> None:
    import hashlib

    raw = path.read_bytes()
    first, head, body = raw.split(b"\n", 2)
    doc = json.loads(head)
    n, s = doc["vehicles"], doc["speeds"]
    body = bytearray(body)
    body[8 * n * s] = 0xFF                          # status -1 of the first vehicle
    doc["sha256"] = hashlib.sha256(bytes(body)).hexdigest()
    path.write_bytes(first + b"\n" + json.dumps(doc).encode() + b"\n" + bytes(body))


@pytest.mark.parametrize("damage", ["truncate", "garble", "fifo", "swap", "negative-gain",
                                    "status", "empty", "folder"])
@pytest.mark.slow
def test_a_damaged_chunk_is_run_again_and_said(cli, tmp_path, damage):
    study = study_file(tmp_path)
    out, cache = tmp_path / "out", tmp_path / "cache"
    args = ("study", study, "--out", out, "--jobs", "1", "--chunk-size", "6", "--no-plots",
            "--cache", cache)
    assert cli(*args).exit_code == 0
    table = (out / "study.csv").read_bytes()
    files = _chunk_files(cache)
    victim = files[1]
    if damage == "truncate":
        victim.write_bytes(victim.read_bytes()[:100])
    elif damage == "garble":
        victim.write_bytes(os.urandom(victim.stat().st_size))
    elif damage == "fifo":
        victim.unlink()
        os.mkfifo(victim)
    elif damage == "swap":
        shutil.copy(files[2], victim)
    elif damage == "negative-gain":
        _damage_negative_gain(victim)
    elif damage == "status":
        _damage_status(victim)
    elif damage == "empty":
        victim.write_bytes(b"")
    else:
        victim.unlink()
        victim.mkdir()
    result = cli(*args)
    assert result.exit_code == 0, result.output
    notes = [x for x in result.output.splitlines() if "was run again" in x]
    assert len(notes) == 1, result.output
    assert (out / "study.csv").read_bytes() == table


_PAUSED_STUDY = """
import sys, time
from tiltgain.io.staging import chunk_cache

real_save, saved, pause_after = chunk_cache.ChunkCache.save, [], int(sys.argv[1])

def paused(self, key, result):
    problem = real_save(self, key, result)
    saved.append(key)
    if len(saved) == pause_after:
        print("paused", flush=True)
        time.sleep(600)
    return problem

chunk_cache.ChunkCache.save = paused
from tiltgain.cli import run

sys.argv = ["tiltgain", *sys.argv[2:]]
run()
"""
"""A study that pauses after its n-th chunk is kept, for the kill test (patched from
outside: the cache has no hook of its own)."""


@pytest.mark.slow
@pytest.mark.parametrize("sig", [signal.SIGKILL, signal.SIGINT])
def test_a_killed_study_leaves_out_absent_and_the_rerun_resumes(tmp_path, sig):
    study = study_file(tmp_path, samples=200)
    out = tmp_path / "out"
    args = ["study", str(study), "--out", str(out), "--jobs", "1", "--chunk-size", "20",
            "--no-plots"]
    proc = subprocess.Popen([sys.executable, "-c", _PAUSED_STUDY, "3", *args],
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    assert proc.stdout.readline().strip() == "paused"       # 3 of 10 chunks kept
    proc.send_signal(sig)
    _, err = proc.communicate(timeout=60)
    assert "Traceback" not in err
    assert not out.exists()                               # absent, never a half folder
    cache = tmp_path / ".out.tiltgain-cache"
    assert len(_chunk_files(cache)) == 3
    assert not [p for p in cache.iterdir() if p.name.endswith(".partial")]
    result = subprocess.run([sys.executable, "-m", "tiltgain", *args], capture_output=True,
                            text=True, timeout=300)
    assert result.returncode == 0, result.stderr
    assert "10 chunks, 3 found finished" in result.stdout
    whole = tmp_path / "whole"
    subprocess.run([sys.executable, "-m", "tiltgain", *args[:3], str(whole), *args[4:],
                    "--no-cache"], check=True, timeout=300, capture_output=True)
    assert (out / "study.csv").read_bytes() == (whole / "study.csv").read_bytes()
    assert sorted(p.name for p in tmp_path.iterdir()) == [".out.tiltgain-cache", "out",
                                                         "s.yaml", "whole"]


@pytest.mark.slow
def test_two_studies_on_one_out_do_not_crash(tmp_path):
    """Two studies started together on one --out: one runs, the other exits 2 at once naming
    it (they share the default cache); --out is whole afterwards."""
    study = study_file(tmp_path, samples=200)
    out = tmp_path / "out"
    cmd = [sys.executable, "-m", "tiltgain", "study", str(study), "--out", str(out),
           "--jobs", "1", "--chunk-size", "10", "--no-plots", "-q"]
    procs = [subprocess.Popen(cmd, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
             for _ in range(2)]
    results = [p.communicate(timeout=300) for p in procs]
    codes = sorted(p.returncode for p in procs)
    assert codes in ([0, 0], [0, 2]), results
    for p, (_, err) in zip(procs, results, strict=True):
        assert "Traceback" not in err
        if p.returncode == 2:
            assert "in use by another tiltgain study (pid" in err
    assert len((out / "study.csv").read_text().splitlines()) == 201


# --------------------------------------------------------------------------------------------
# Every sample is a vehicle; checks in range.


@pytest.mark.slow
def test_sampled_vehicles_that_fail_the_cross_checks_are_rows_without_gains(cli, tmp_path):
    study = tmp_path / "mc.yaml"
    study.write_text(f"name: mc\nvehicle: {EQ57}\nmethod: sobol\nsamples: 16\nseed: 3\n"
                     "parameters:\n  cabin.m_c: {uniform: [200 kg, 450 kg]}\n", encoding="utf-8")
    out = tmp_path / "out"
    result = cli("study", study, "--out", out, "--jobs", "1")
    assert result.exit_code == 0, result.output
    lines = (out / "study.csv").read_text().splitlines()
    cols = lines[0].split(",")
    rows = [dict(zip(cols, x.split(","), strict=True)) for x in lines[1:]]

    def expected(m_c: float) -> str:       # m = 408 kg, m_r = 162 kg in clever.yaml
        if m_c >= 408:
            return "m_c<m"
        return "m=m_c+m_r" if abs(m_c + 162 - 408) > 40.8 else "ok"

    checks = [expected(float(r["cabin__m_c"])) for r in rows]
    assert {"ok", "m_c<m", "m=m_c+m_r"} == set(checks)
    for r, check in zip(rows, checks, strict=True):
        assert r["vehicle_check"] == check
        if check == "ok":
            assert r["K_dtheta_030kmh"] != "" and r["status_030kmh"] != "inconsistent"
        else:
            assert r["status_030kmh"] == "inconsistent" and r["K_dtheta_030kmh"] == ""
            assert r["all_ok"] == "no" and r["dfz_ratio_120kmh"] == ""
    bad = [r for r, c in zip(rows, checks, strict=True) if c != "ok"]
    good = [r for r, c in zip(rows, checks, strict=True) if c == "ok"]
    doc = json.loads((out / "study.json").read_text())
    assert doc["statistics"]["inconsistent"] == {c: checks.count(c) for c in ("m_c<m",
                                                                            "m=m_c+m_r")}
    assert f"{len(bad)} of 16 sampled vehicles fail a cross-check" in result.output
    # the same vehicle through validate: refused there too
    for r in bad[:3]:
        m_c = r["cabin__m_c"]
        assert r["vehicle_check"].split("<")[0].split("=")[0] in one_line(
            cli("validate", CLEVER, "--set", f"cabin.m_c={m_c}"))
    # sweep --robust leaves them out and says so
    robust = cli("sweep", EQ57, "--robust", study, "--out", tmp_path / "r", "--no-plots")
    assert robust.exit_code == 0, robust.output
    assert f"{len(bad)} of 16 sampled vehicles fail a cross-check" in robust.output
    assert f"robust over {1 + len(good)} vehicles" in robust.output


@pytest.mark.parametrize("item, words", [
    ("{manoeuvre: %s, speed: 1e6 km/h}", "must be in [1, 400] km/h"),
    ("{manoeuvre: %s, speed: 0.5 km/h}", "must be in [1, 400] km/h"),
    ("{manoeuvre: %s, speed: 30 km/h, gain: 1e300 rad/rad}", "must be 0 or in [0.001, 100]"),
    ("{manoeuvre: %s, speed: 30 km/h, gain: -1 rad/rad}", "must be 0 or in [0.001, 100]"),
    ("{manoeuvre: /etc/passwd, speed: 30 km/h}", "is not a .yaml or .yml file"),
])
@pytest.mark.slow
def test_study_checks_are_bounded_like_the_options(cli, tmp_path, item, words):
    body = "checks:\n  - " + (item % STEP if "%s" in item else item) + "\n"
    line = one_line(cli("study", study_file(tmp_path, body), "--out", tmp_path / "o"))
    assert words in line and "checks[0]" in line


# --------------------------------------------------------------------------------------------
# extends: only tiltgain vehicle files, never quoted.


def _w(folder: Path, name: str, text: str) -> str:
    (folder / name).write_text(text)
    return name


def _variant(tmp_path: Path, target: str, name: str = "v.yaml") -> Path:
    path = tmp_path / name
    path.write_text(f"extends: {json.dumps(target)}\nname: v\n", encoding="utf-8")
    return path


@pytest.mark.parametrize("make, words", [
    (lambda d: _w(d, "secret.txt", f"root: {SECRET}\n"),
     "is not a .yaml or .yml file"),
    (lambda d: _w(d, "s.yaml", f"root:{SECRET}:1:2:::\n"),
     "is not a tiltgain vehicle file"),
    (lambda d: _w(d, "t.yaml", f"{SECRET}\n"), "its top level is text"),
    (lambda d: _w(d, "l.yaml", f"- {SECRET}\n"), "top level is a list"),
    (lambda d: _w(d, "n.yaml", "42\n"), "top level is a int"),
    (lambda d: _w(d, "e.yaml", ""), "is empty"),
    (lambda d: _w(d, "y.yaml", f"a: [{SECRET}\n"), "not valid YAML"),
    (lambda d: _w(d, "k.yaml", f"{SECRET}: 1\nother: 2\n"),
     "none of its 2 top-level keys"),
    (lambda d: "a\x00b.yaml", "holds a control character"),
    (lambda d: "x" * 300 + ".yaml", "longer than a file system allows"),
    (lambda d: os.mkfifo(d / "p.yaml") or "p.yaml", "not a regular file"),
    (lambda d: (d / "z.yaml").symlink_to("/dev/zero") or "z.yaml", "not a regular file"),
    (lambda d: (d / "dir.yaml").mkdir() or "dir.yaml", "is a directory"),
    (lambda d: "nowhere.yaml", "does not exist"),
])
def test_extends_reads_only_vehicle_files_and_quotes_nothing(cli, tmp_path, make, words):
    target = make(tmp_path)
    line = one_line(cli("validate", _variant(tmp_path, target)))
    assert words in line and "chain: " in line
    assert SECRET not in line


def test_extends_names_the_resolved_path_of_a_shared_file(tmp_path):
    (tmp_path / "shared").mkdir()
    (tmp_path / "work").mkdir()
    v = _variant(tmp_path / "work", "../shared/base.yml")
    with pytest.raises(ConfigError) as err:
        load_config(v)
    assert str(tmp_path / "shared" / "base.yml") in str(err.value)
    shutil.copy(CLEVER, tmp_path / "shared" / "base.yml")
    assert load_config(v).name == "v"          # a shared base is read


def test_a_long_extends_chain_is_named_as_such(tmp_path):
    shutil.copy(CLEVER, tmp_path / "f0.yaml")
    for i in range(1, 1200):
        (tmp_path / f"f{i}.yaml").write_text(f"extends: f{i - 1}.yaml\n", encoding="utf-8")
    with pytest.raises(ConfigError) as err:
        load_config(tmp_path / "f1199.yaml")
    assert "the chain is longer than 16 files" in str(err.value)
    assert "nested" not in str(err.value)
    load_config(tmp_path / "f15.yaml")             # 16 files: allowed


# --------------------------------------------------------------------------------------------
# The scheduler.


@pytest.mark.parametrize("address, words", [
    ("garbage", "needs a host and a port"), ("tcp://", "needs a host and a port"),
    ("", "needs a host and a port"),
    ("127.0.0.1", "needs a host and a port"), ("http://127.0.0.1:80", "unknown scheme"),
    ("tls://127.0.0.1:8786", "certificates"), ("inproc://x:1", "inside this process"),
    ("ucx://127.0.0.1:13337", "UCX"), ("127.0.0.1:8786x", "port must be a number"),
    ("tcp://127.0.0.1:0", "port must be a number"), ("tcp://bad_host!:1", "not a host"),
    ("tcp://" + "a" * 300 + ":1", "not a host"),
])
def test_a_bad_scheduler_address_is_exit_2_before_any_work(cli, tmp_path, address, words):
    line = one_line(cli("study", study_file(tmp_path), "--out", tmp_path / "o",
                        "--scheduler", address))
    assert "--scheduler" in line and words in line
    assert sorted(p.name for p in tmp_path.iterdir()) == ["s.yaml"]


def _server(answer: bytes | None) -> tuple[int, threading.Event]:
    """A TCP server on a free port that sends ``answer`` (None: accepts and never answers)."""
    sock = socket.socket()
    sock.bind(("127.0.0.1", 0))
    sock.listen(8)
    stop = threading.Event()
    held = []

    def serve():
        sock.settimeout(0.2)
        while not stop.is_set():
            try:
                conn, _ = sock.accept()
            except OSError:
                continue
            if answer is None:
                held.append(conn)
            else:
                try:
                    conn.recv(64)
                    conn.sendall(answer)
                except OSError:
                    pass
                conn.close()
        sock.close()

    threading.Thread(target=serve, daemon=True).start()
    return sock.getsockname()[1], stop


@pytest.mark.parametrize("answer, words", [
    (b"HTTP/1.1 400 Bad Request\r\nContent-Length: 0\r\n\r\n" * 4, "Dask scheduler"),
    pytest.param(None, "no answer within 1 s", marks=pytest.mark.slow),
])
@pytest.mark.slow
def test_a_scheduler_that_is_not_dask_is_exit_2_in_time(tmp_path, answer, words):
    pytest.importorskip("dask.distributed")
    port, stop = _server(answer)
    try:
        t0 = time.monotonic()
        proc = subprocess.run([sys.executable, "-m", "tiltgain", "study",
                               str(study_file(tmp_path)), "--out", str(tmp_path / "o"),
                               "--scheduler", f"tcp://127.0.0.1:{port}",
                               "--scheduler-timeout", "1"],
                              capture_output=True, text=True, timeout=120)
        elapsed = time.monotonic() - t0
    finally:
        stop.set()
    assert proc.returncode == 2, proc.stderr
    lines = proc.stderr.strip().splitlines()
    assert len(lines) == 1 and words in lines[0] and "Traceback" not in proc.stderr
    assert elapsed < 60
    assert not (tmp_path / "o").exists()


def _die_once(*args):
    """A chunk function that kills its worker process the first time it runs (the flag file
    is named by an environment variable, which the worker processes inherit)."""
    from tiltgain.workflows.study_executor import run_chunk_checked

    flag = os.environ["TILTGAIN_TEST_DIE_FLAG"]
    if not os.path.exists(flag):
        Path(flag).write_text("died")
        os._exit(1)
    return run_chunk_checked(*args)


def _dies_once(flag: str, monkeypatch):
    monkeypatch.setenv("TILTGAIN_TEST_DIE_FLAG", flag)
    return _die_once


def _same(a, b):
    import dataclasses

    import numpy as np

    for f in dataclasses.fields(a):
        x, y = getattr(a, f.name), getattr(b, f.name)
        assert (np.array_equal(x, y) if isinstance(x, np.ndarray) else x == y), f.name


@pytest.mark.slow
def test_a_local_worker_that_dies_is_replaced_and_the_study_finishes(tmp_path, monkeypatch):
    from tiltgain.io.inputs.study_file import load_study
    from tiltgain.workflows.study_executor import StudyRunner, assemble, run_study

    spec = load_study(study_file(tmp_path))
    expected, _ = run_study(spec, jobs=1, chunk_size=4)
    runner = StudyRunner(spec, jobs=2, chunk_size=4,
                         fn=_dies_once(str(tmp_path / "flag"), monkeypatch))
    got = assemble(spec, list(runner))
    assert (tmp_path / "flag").exists()
    _same(expected, got)


def _die_from(*args):
    """A chunk function whose worker dies on every chunk from the vehicle named by
    TILTGAIN_TEST_DIE_FROM on (a machine that keeps killing the study's workers)."""
    from tiltgain.workflows.study_executor import run_chunk_checked

    if os.environ.get("TILTGAIN_TEST_DIE_FROM") and \
            float(args[2][0, 0]) >= float(os.environ["TILTGAIN_TEST_DIE_FROM"]):
        os._exit(1)
    return run_chunk_checked(*args)


@pytest.mark.slow
def test_workers_that_keep_dying_stop_the_study_and_a_rerun_resumes(tmp_path, monkeypatch):
    """Local workers killed on every try of some chunks: after RESTARTS new pools the study
    stops with one ModelError line (exit 3) saying the finished chunks are kept, and a rerun
    finds them and computes only the rest; the table equals an undisturbed run's."""
    from tiltgain.errors import ModelError
    from tiltgain.io.inputs.study_file import load_study
    from tiltgain.io.staging.chunk_cache import ChunkCache
    from tiltgain.workflows.study_executor import StudyRunner, assemble, run_study

    spec = load_study(study_file(tmp_path))
    expected, _ = run_study(spec, jobs=1, chunk_size=4)
    # the chunks whose first sigma_f is the largest third die, wherever they run
    firsts = sorted(float(v) for v in expected.values[::4, 0])
    monkeypatch.setenv("TILTGAIN_TEST_DIE_FROM", repr(firsts[-2]))
    cache = ChunkCache(tmp_path / "cache")
    cache.open()
    try:
        with pytest.raises(ModelError) as info:
            list(StudyRunner(spec, jobs=2, chunk_size=4, cache=cache, fn=_die_from))
    finally:
        cache.close()
    message = str(info.value)
    assert "\n" not in message and "died" in message and "run the study again" in message
    kept = len(list((tmp_path / "cache").glob("*.chunk")))
    assert 0 < kept <= 4                       # 6 chunks, at least the 2 that die not kept
    monkeypatch.delenv("TILTGAIN_TEST_DIE_FROM")
    cache = ChunkCache(tmp_path / "cache")
    cache.open()
    try:
        runner = StudyRunner(spec, jobs=2, chunk_size=4, cache=cache)
        got = assemble(spec, list(runner))
    finally:
        cache.close()
    assert runner.found == kept
    _same(expected, got)


@pytest.mark.slow
def test_a_dask_worker_lost_mid_study_is_replaced(tmp_path, monkeypatch):
    distributed = pytest.importorskip("dask.distributed")
    from tiltgain.io.inputs.study_file import load_study
    from tiltgain.workflows.study_executor import StudyRunner, assemble, run_study

    spec = load_study(study_file(tmp_path))
    expected, _ = run_study(spec, jobs=1, chunk_size=4)
    # the worker processes (spawned with this process's sys.path) import the failing
    # function from this module
    monkeypatch.syspath_prepend(str(ROOT))
    fn = _dies_once(str(tmp_path / "flag"), monkeypatch)     # before the workers start
    with distributed.LocalCluster(n_workers=2, threads_per_worker=1, processes=True,
                                  dashboard_address=None, protocol="tcp://") as cluster:
        runner = StudyRunner(spec, scheduler=cluster.scheduler_address, chunk_size=4, fn=fn)
        got = assemble(spec, list(runner))
    assert (tmp_path / "flag").exists()
    _same(expected, got)


# --------------------------------------------------------------------------------------------
# Disk full and file size limits: one line naming the folder, the previous folder kept.


def _limited(limit: int):
    def preexec():
        resource.setrlimit(resource.RLIMIT_FSIZE, (limit, limit))
    return preexec


@pytest.mark.parametrize("command", ["sweep", pytest.param("study", marks=pytest.mark.slow)])
@pytest.mark.slow
def test_a_file_size_limit_is_one_line_naming_the_folder(tmp_path, command):
    out = tmp_path / "out"
    args = ([str(CLEVER), "--no-plots", "--speeds", "30"] if command == "sweep" else
            [str(study_file(tmp_path)), "--jobs", "1", "--no-plots"])
    base = [sys.executable, "-m", "tiltgain", command, *args, "--out", str(out)]
    subprocess.run(base, check=True, capture_output=True, timeout=300)
    before = {p.name: p.read_bytes() for p in out.iterdir()}
    full = base[:3] + [command] + (
        [str(CLEVER), "--speeds", "30,60"] if command == "sweep" else
        [str(study_file(tmp_path, samples=300)), "--jobs", "1"]) + ["--out", str(out)]
    proc = subprocess.run(full, capture_output=True, text=True, timeout=300,
                          preexec_fn=_limited(4096))
    assert proc.returncode == 2, proc.stderr
    lines = proc.stderr.strip().splitlines()
    assert len(lines) == 1 and "File too large" in lines[0] and str(tmp_path) in lines[0]
    assert {p.name: p.read_bytes() for p in out.iterdir()} == before


@pytest.mark.slow
def test_a_full_disk_is_one_line_naming_the_folder(tmp_path):
    if os.geteuid() != 0:
        pytest.skip("mounting a small tmpfs needs root")
    disk = tmp_path / "disk"
    disk.mkdir()
    if subprocess.run(["mount", "-t", "tmpfs", "-o", "size=64k", "tmpfs", str(disk)],
                      capture_output=True).returncode:
        pytest.skip("cannot mount a tmpfs here")
    try:
        proc = subprocess.run([sys.executable, "-m", "tiltgain", "sweep", str(CLEVER), "--out",
                               str(disk / "out")], capture_output=True, text=True, timeout=300)
        assert proc.returncode == 2, proc.stderr
        lines = proc.stderr.strip().splitlines()
        assert len(lines) == 1 and "No space left on device" in lines[0]
        assert str(disk) in lines[0]
        assert sorted(p.name for p in disk.iterdir()) == []
    finally:
        subprocess.run(["umount", str(disk)], capture_output=True)


# --------------------------------------------------------------------------------------------
# Inputs at their edges: no RuntimeWarning, no stalled integrator.


@pytest.mark.parametrize("digits", [310, 500, 4000])
def test_an_integer_beyond_the_float_range_is_exit_2(cli, tmp_path, digits):
    """A bare YAML integer of hundreds of digits (found by the fuzz pass: an internal error,
    OverflowError, in the number reader) is refused in one line naming the key."""
    text = CLEVER.read_text(encoding="utf-8").replace("  m: 408 kg", f"  m: {'1' * digits}")
    assert text != CLEVER.read_text(encoding="utf-8")
    path = tmp_path / "v.yaml"
    path.write_text(text, encoding="utf-8")
    assert "lateral.m" in one_line(cli("validate", path))


@pytest.mark.parametrize("key", ["lateral.sigma_f", "lateral.sigma_r", "cabin.a_c",
                                 "cabin.a_theta"])
def test_subnormal_lengths_are_refused(cli, key):
    line = one_line(cli("validate", CLEVER, "--set", f"{key}=5e-324"))
    assert key in line and "0.001" in line
    assert "RuntimeWarning" not in line


def test_a_subnormal_start_time_is_refused(cli, tmp_path):
    man = tmp_path / "m.yaml"
    man.write_text(STEP.read_text(encoding="utf-8").replace("start: 0.5 s", "start: 5e-324 s"),
                   encoding="utf-8")
    line = one_line(cli("simulate", CLEVER, man, "--speed", "30", "--gain", "0.4", "--out",
                        tmp_path / "o", "--no-plots"))
    assert "signal.start" in line and "0 or in [0.001, 600] s" in line


def test_sensitivity_leaves_out_a_parameter_whose_perturbed_vehicle_is_not_one(cli, tmp_path):
    # a + b = 2.4 m; L within 0.1 % of it, at the edge: a, b or L moved by 1e-3 leave it
    L = 2.4 / (1 + 0.00099)
    out = tmp_path / "s"
    result = cli("sensitivity", CLEVER, "--out", out, "--no-plots", "--speeds", "30,60",
                 "--set", f"lateral.L={L!r}")
    assert result.exit_code == 0, result.output
    left = [x for x in result.output.splitlines() if "left out" in x]
    assert sorted(x.split("note: ")[1].split(":")[0] for x in left) == [
        "lateral.L", "lateral.a", "lateral.b"]
    assert all("L=a+b" in x for x in left)
    keys = [x.split(",")[0] for x in (out / "sensitivity.csv").read_text().splitlines()]
    assert "lateral.a" not in keys and "lateral.sigma_f" in keys
    # counted where the tables are described, with the check each fails
    left_out = {"lateral.L": "L=a+b", "lateral.a": "L=a+b", "lateral.b": "L=a+b"}
    for name in ("sensitivity.json", "sensitivity.meta.json"):
        assert json.loads((out / name).read_text())["left_out"] == left_out
    assert "3 parameters left out" in json.loads(
        (out / "sensitivity.meta.json").read_text())["summary"]


def test_robust_tables_count_the_samples_that_are_not_vehicles(cli, tmp_path):
    """sweep --robust: the samples that fail a cross-check are left out of the common gain,
    counted per check in robust.json and its sidecar and said in the schedule's reports."""
    study = tmp_path / "bad.yaml"
    study.write_text(f"name: heavy cabins\nvehicle: {EQ57}\nmethod: sobol\nsamples: 8\n"
                     "seed: 1\nparameters:\n  cabin.m_c: {uniform: [240 kg, 500 kg]}\n")
    out = tmp_path / "r"
    result = cli("sweep", EQ57, "--robust", study, "--out", out, "--no-plots",
                 "--speeds", "30,60")
    assert result.exit_code == 0, result.output
    from tiltgain.design.sampling import sample, sample_checks
    from tiltgain.io.inputs.study_file import load_study
    from tiltgain.vehicle_checks import CROSS_CHECKS

    spec = load_study(study)
    codes = sample_checks(spec, sample(spec))
    failed = int(np.count_nonzero(codes >= 0))
    assert 0 < failed < 8
    counts = {CROSS_CHECKS[c].name: int(np.count_nonzero(codes == c)) for c in set(codes) if c >= 0}
    doc = json.loads((out / "robust.json").read_text())
    assert doc["samples_left_out"] == counts and doc["vehicles"] == 8 - failed + 1
    meta = json.loads((out / "robust.meta.json").read_text())
    assert meta["samples_left_out"] == counts
    assert f"({failed} sampled vehicles left out" in meta["summary"]
    reports = json.loads((out / "schedule.json").read_text())["reports"]
    assert reports[0].startswith(f"{failed} of 8 sampled vehicles fail a cross-check")
