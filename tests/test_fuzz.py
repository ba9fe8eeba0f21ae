"""Property-based tests that look for trouble: mutated vehicle and manoeuvre files (issue 7).

Each example takes a bundled file and mutates it as a careless or hostile user might: a key
deleted or duplicated, a value replaced by a random float (subnormal, huge, negative zero,
NaN), by the wrong type, by control characters; the file truncated, replaced by random bytes,
nested deeply or given YAML aliases. Every case must be clean: accepted with finite outputs,
or refused with one line (ConfigError, exit 2), or a model failure of one line (ModelError,
exit 3). Anything else (another exception, a NaN in a table, a hang) fails.

The examples are derandomized (a fixed seed) and bounded so that the file runs in well under
a minute; a hang is caught by hypothesis' deadline and by the subprocess timeout.
"""

from __future__ import annotations

import math
import re
import subprocess
import sys
from datetime import timedelta
from pathlib import Path

import numpy as np
import pytest

hypothesis = pytest.importorskip("hypothesis")
from hypothesis import HealthCheck, given, settings  # noqa: E402
from hypothesis import strategies as st  # noqa: E402

from tiltgain.config import Override  # noqa: E402
from tiltgain.errors import ConfigError, ModelError  # noqa: E402
from tiltgain.io.formats.c_header import header_only as schedule_header  # noqa: E402
from tiltgain.io.formats.schedule_files import schedule_csv, schedule_json  # noqa: E402
from tiltgain.io.inputs.manoeuvre_file import load_manoeuvre  # noqa: E402
from tiltgain.io.inputs.vehicle_file import load_config  # noqa: E402

ROOT = Path(__file__).resolve().parents[1]
CLEVER = ROOT / "configs" / "clever.yaml"

MANOEUVRES = ROOT / "configs" / "manoeuvres"
CLEVER_TEXT = CLEVER.read_text(encoding="utf-8")
MANOEUVRE_TEXTS = {name: (MANOEUVRES / name).read_text(encoding="utf-8")
                   for name in ("step-ayd.yaml", "sine-ayd.yaml", "chirp-steering.yaml",
                                "figure-of-eight.yaml")}

FUZZ = settings(max_examples=60, derandomize=True, database=None,
                deadline=timedelta(seconds=30),
                suppress_health_check=[HealthCheck.too_slow, HealthCheck.data_too_large,
                                       HealthCheck.function_scoped_fixture])

# --------------------------------------------------------------------------------------------
# Mutations of a YAML text.

SPECIAL_FLOATS = [5e-324, -5e-324, 2.2250738585072014e-308, 1.7e308, -1.7e308, 1e300, 1e-300,
                  0.0, -0.0, 1e-9, 1e9, math.nan, math.inf, -math.inf]
UNITS = ["", " m", " kg", " N/rad", " Hz", " s", " rad", " m/s^2", " km/h", " dB", " furlong"]


def _number_text(x: float) -> str:
    if math.isnan(x):
        return ".nan"
    if math.isinf(x):
        return ".inf" if x > 0 else "-.inf"
    return repr(x)


floats = st.one_of(st.sampled_from(SPECIAL_FLOATS),
                   st.floats(allow_nan=True, allow_infinity=True, allow_subnormal=True),
                   st.floats(min_value=-1e4, max_value=1e4))
scalar_values = st.one_of(
    st.builds(lambda x, u: _number_text(x) + u, floats, st.sampled_from(UNITS)),
    st.sampled_from(["yes", "null", "~", "[]", "{}", "[1, 2]", "{value: 1}", "''", "'x'",
                     "2001-12-14", "0x1F", "1_000", "1e400 m", "-", "!!binary aGVsbG8=",
                     "{value: 0.2 m, assumed: ''}", "{value: 0.2 m}", "1" + "0" * 5000]),
    st.text(min_size=0, max_size=40),
)


def _key_lines(text: str) -> list[int]:
    return [i for i, line in enumerate(text.splitlines())
            if ":" in line and not line.lstrip().startswith("#")]


@st.composite
def mutated(draw, text: str) -> bytes:
    """One mutation of ``text`` (a YAML file), as bytes."""
    lines = text.splitlines()
    keys = _key_lines(text)
    kind = draw(st.sampled_from(["delete", "duplicate", "value", "value", "value", "truncate",
                                 "bytes", "nest", "alias", "control", "indent"]))
    if kind == "bytes":
        return draw(st.binary(min_size=0, max_size=300))
    if kind == "truncate":
        cut = draw(st.integers(0, len(text)))
        return text[:cut].encode("utf-8")
    i = draw(st.sampled_from(keys))
    if kind == "delete":
        del lines[i]
    elif kind == "duplicate":
        lines.insert(i, lines[i])
    elif kind == "value":
        head = lines[i].split(":", 1)[0]
        lines[i] = f"{head}: {draw(scalar_values)}"
    elif kind == "nest":
        depth = draw(st.integers(5, 400))
        head = lines[i].split(":", 1)[0]
        lines[i] = f"{head}: " + "[" * depth + "1" + "]" * depth
    elif kind == "alias":
        lines.insert(0, "x: &a [1, 2, 3]")
        head = lines[i + 1].split(":", 1)[0]
        lines[i + 1] = f"{head}: *a"
    elif kind == "control":
        ch = draw(st.sampled_from(["\x00", "\x07", "\x1b", "\x7f", "\u2028", "\ufeff", "\t",
                                   "\r", "\x85"]))
        pos = draw(st.integers(0, len(lines[i])))
        lines[i] = lines[i][:pos] + ch + lines[i][pos:]
    elif kind == "indent":
        lines[i] = " " * draw(st.integers(1, 7)) + lines[i]
    return ("\n".join(lines) + "\n").encode("utf-8", errors="surrogatepass")


def _clean_error(exc: BaseException) -> None:
    """A refusal must be one short line."""
    message = str(exc)
    assert message and "\n" not in message and "\r" not in message, repr(message)
    assert len(message) < 1000, len(message)


def _write(tmp_path: Path, name: str, content: bytes) -> Path:
    path = tmp_path / name
    path.write_bytes(content)
    return path


# --------------------------------------------------------------------------------------------
# Vehicle files: validate + sweep.

FAST = [Override("sweep.speeds", "30, 90", "--speeds"),
        Override("sweep.points_per_decade", "15", "--points-per-decade")]


def _check_vehicle(path: Path) -> str:
    """Load and sweep a (mutated) vehicle file; returns what happened."""
    try:
        cfg = load_config(path, FAST)
    except ConfigError as exc:
        _clean_error(exc)
        return "refused"
    from tiltgain.design.sweep import COLUMNS, sweep

    try:
        schedule = sweep(cfg)
    except ModelError as exc:
        _clean_error(exc)
        return "model error"
    for row in schedule.rows:
        for name in COLUMNS:
            if name != "status":
                assert math.isfinite(getattr(row, name)), (name, row)
    if schedule.undecided:   # no gain to hold at any speed: the CLI exits 1, writes nothing
        return "undecided"
    _assert_tables_finite(schedule)
    return "accepted"


def _assert_tables_finite(schedule) -> None:
    """Every number of schedule.csv, schedule.h and schedule.json is finite."""
    import json

    lines = schedule_csv(schedule).splitlines()
    names = lines[0].split(",")
    for line in lines[1:]:
        for name, cell in zip(names, line.split(","), strict=True):
            if name != "status":
                assert math.isfinite(float(cell)), (name, cell)
    for line in schedule_header(schedule).splitlines():
        if line.startswith("static const float"):
            for cell in line.split("{")[1].rstrip("};").split(","):
                assert re.fullmatch(r"\s*-?[0-9.]+(e[-+]?[0-9]+)?f\s*", cell), cell

    def walk(x):
        if isinstance(x, float):
            assert math.isfinite(x)
        elif isinstance(x, dict):
            for v in x.values():
                walk(v)
        elif isinstance(x, list):
            for v in x:
                walk(v)

    def refuse(token):
        raise AssertionError(f"{token} in schedule.json")

    walk(json.loads(schedule_json(schedule), parse_constant=refuse))


@FUZZ
@given(content=mutated(CLEVER_TEXT))
@pytest.mark.slow
def test_mutated_vehicle_files_are_accepted_finite_or_refused_in_one_line(tmp_path, content):
    _check_vehicle(_write(tmp_path, "vehicle.yaml", content))


@FUZZ
@given(key=st.sampled_from([line.split(":")[0].strip() for line in CLEVER_TEXT.splitlines()
                            if line.startswith("  ") and ":" in line
                            and not line.strip().startswith(("#", "value", "assumed"))]),
       value=floats)
@pytest.mark.slow
def test_random_floats_in_any_key_are_accepted_finite_or_refused(tmp_path, key, value):
    """The same key edited through --set: subnormal, huge and non-finite values included."""
    import dataclasses

    from tiltgain.params import SECTIONS

    section = next((s for s, cls in SECTIONS.items()
                    if key in {f.name for f in dataclasses.fields(cls)}), None)
    if section is None:
        return
    try:
        cfg = load_config(CLEVER, [*FAST, Override(f"{section}.{key}", _number_text(value))])
    except ConfigError as exc:
        _clean_error(exc)
        return
    from tiltgain.design.sweep import sweep

    try:
        schedule = sweep(cfg)
    except ModelError as exc:
        _clean_error(exc)
        return
    assert all(math.isfinite(r.K_dtheta) and math.isfinite(r.dfz_peak) for r in schedule.rows)


# --------------------------------------------------------------------------------------------
# Manoeuvre files: load, check against the vehicle, simulate the short ones.


@pytest.fixture(scope="module")
def clever_config():
    return load_config(CLEVER)


def _check_manoeuvre(path: Path, cfg) -> str:
    from tiltgain.errors import SolverError
    from tiltgain.nonlinear.limits import check_run
    from tiltgain.nonlinear.runs import controller_settings, run_manoeuvre

    try:
        man = load_manoeuvre(path)
        check_run(cfg.vehicle.nonlinear, man.duration, man.max_frequency(), man.source)
    except ConfigError as exc:
        _clean_error(exc)
        return "refused"
    t = np.linspace(0.0, man.duration, 501)
    assert np.all(np.isfinite(man.value(t)))
    if man.duration > 5.0:       # the bundled step, sine and chirp files are simulated
        return "accepted (not simulated)"
    speed = 30 / 3.6
    try:
        runs = run_manoeuvre(cfg, man, speed, controller_settings(cfg, speed, [0.4]),
                             time_limit=20.0)
    except SolverError as exc:
        _clean_error(exc)
        return "solver error"
    for run in runs:
        for name in run.series_names():
            assert np.all(np.isfinite(getattr(run, name))), name
    return "simulated"


@FUZZ
@given(name=st.sampled_from(sorted(MANOEUVRE_TEXTS)), data=st.data())
@pytest.mark.slow
def test_mutated_manoeuvre_files_are_accepted_finite_or_refused(tmp_path, clever_config, name,
                                                                  data):
    content = data.draw(mutated(MANOEUVRE_TEXTS[name]))
    _check_manoeuvre(_write(tmp_path, name, content), clever_config)


@pytest.mark.slow  # 60 non-linear runs: about 20 s
@FUZZ
@given(duration=floats, value=floats, which=st.sampled_from(["amplitude", "start", "rise"]))
def test_short_random_step_manoeuvres_run_or_are_refused(tmp_path, clever_config, duration,
                                                         value, which):
    text = (MANOEUVRES / "step-ayd.yaml").read_text(encoding="utf-8")
    short = duration % 2.0 if math.isfinite(duration) else duration    # <= 2 s: simulated
    text = text.replace("duration: 4 s", f"duration: {_number_text(short)} s")
    unit = "m/s^2" if which == "amplitude" else "s"
    old = {"amplitude": "amplitude: 4 m/s^2", "start": "start: 0.5 s", "rise": "rise: 0 s"}
    text = text.replace(old[which], f"{which}: {_number_text(value)} {unit}")
    _check_manoeuvre(_write(tmp_path, "step.yaml", text.encode()), clever_config)


# --------------------------------------------------------------------------------------------
# As real processes: exit code, one line on stderr, no hang.


@pytest.mark.slow
@settings(max_examples=8, derandomize=True, database=None, deadline=None,
          suppress_health_check=[HealthCheck.too_slow, HealthCheck.function_scoped_fixture])
@given(content=mutated(CLEVER_TEXT))
def test_mutated_vehicle_files_as_processes(tmp_path, content):
    path = _write(tmp_path, "vehicle.yaml", content)
    proc = subprocess.run([sys.executable, "-m", "tiltgain", "validate", str(path)],
                          capture_output=True, text=True, timeout=120, errors="replace")
    assert proc.returncode in (0, 2, 3), proc.stderr
    assert "Traceback" not in proc.stderr
    if proc.returncode:
        assert len(proc.stderr.strip().splitlines()) == 1, proc.stderr
        assert proc.stderr.startswith("tiltgain: error: ")


# --------------------------------------------------------------------------------------------
# Extreme but valid: every parameter at each end of its range.


def _range_ends():
    import dataclasses

    from tiltgain.params import SECTIONS

    for section, cls in SECTIONS.items():
        for f in dataclasses.fields(cls):
            bound = f.metadata.get("bound")
            if bound is None or f.metadata.get("kind") not in ("quantity", "number"):
                continue
            span = bound.high - bound.low
            yield (f"{section}.{f.name}",
                   bound.low + (1e-9 * span if bound.low_open else 0.0))
            yield (f"{section}.{f.name}",
                   bound.high - (1e-9 * span if bound.high_open else 0.0))


@pytest.mark.parametrize("key, value", list(_range_ends()),
                         ids=[f"{k}={v:g}" for k, v in _range_ends()])
@pytest.mark.slow
def test_every_parameter_at_the_ends_of_its_range_is_clean(key, value):
    try:
        cfg = load_config(CLEVER, [*FAST, Override(key, repr(value))])
    except ConfigError as exc:        # a cross-check (e.g. a + b = L) refuses it
        _clean_error(exc)
        return
    from tiltgain.design.sweep import sweep

    try:
        schedule = sweep(cfg)
    except ModelError as exc:
        _clean_error(exc)
        return
    if schedule.undecided:   # no gain to hold at any speed: the CLI exits 1, writes nothing
        return
    _assert_tables_finite(schedule)


# --------------------------------------------------------------------------------------------
# Issue 17: the study file, the chunk reader, the scheduler address, extends: chains and the
# schedule reader. TILTGAIN_FUZZ_EXAMPLES sets how many examples each tries (default 60).

import os  # noqa: E402

FUZZ17 = settings(max_examples=int(os.environ.get("TILTGAIN_FUZZ_EXAMPLES", "60")),
                  derandomize=True, database=None, deadline=timedelta(seconds=60),
                  suppress_health_check=[HealthCheck.too_slow, HealthCheck.data_too_large,
                                         HealthCheck.function_scoped_fixture])
STUDY_TEXT = (f"name: fuzzed study\nvehicle: {CLEVER}\nmethod: sobol\nsamples: 8\nseed: 3\n"
              "grid_points: 2\nparameters:\n  lateral.sigma_f: {uniform: [0.1 m, 0.25 m]}\n"
              "  lateral.m: {normal: [408 kg, 7 kg]}\n  cabin.m_c: {uniform: [240 kg, 260 kg]}\n"
              f"variants: [{CLEVER}]\n"
              f"checks:\n  - {{manoeuvre: {MANOEUVRES / 'step-ayd.yaml'}, speed: 30 km/h}}\n"
              f"  - {{manoeuvre: {MANOEUVRES / 'step-ayd.yaml'}, speed: 40 km/h, "
              "gain: 0.3 rad/rad}\n")


@FUZZ17
@given(content=mutated(STUDY_TEXT))
@pytest.mark.slow
def test_mutated_study_files_are_refused_in_one_line_or_run(tmp_path, content):
    """A mutated study file is refused in one line, or its first vehicles run cleanly: every
    row a vehicle with finite values, or one that fails a cross-check (no values)."""
    import dataclasses

    from tiltgain.design.sampling import Sampler, sample_checks
    from tiltgain.io.inputs.study_file import load_study
    from tiltgain.workflows.study_executor import check_chunk, run_chunk_checked

    path = _write(tmp_path, "study.yaml", content)
    try:
        spec = load_study(path)
    except ConfigError as exc:
        _clean_error(exc)
        return
    spec = dataclasses.replace(spec, checks=())     # the non-linear runs: test_study.py
    s = Sampler(spec).take(0, 4)
    assert s.values.shape == (s.size, len(spec.parameters)) and np.all(np.isfinite(s.values))
    try:
        result = run_chunk_checked(spec, s.keys, s.values, s.variant)
    except ModelError as exc:
        _clean_error(exc)
        return
    assert check_chunk(spec, s, result) is None
    failed = sample_checks(spec, s)
    assert np.all((result.status == 5) == (failed >= 0)[:, None])


def _chunk_file(tmp_path: Path):
    """A cache holding one valid chunk of 3 vehicles x 12 speeds x 1 check."""
    from tiltgain.design.study import ChunkResult
    from tiltgain.io.staging.chunk_cache import ChunkCache

    rng = np.random.default_rng(0)
    result = ChunkResult(K_dtheta=rng.random((3, 12)), status=np.zeros((3, 12), dtype=np.int8),
                         excess_db=rng.random((3, 12)), dfz_ratio=rng.random((3, 12)),
                         metrics=np.zeros((3, 1, 5)))
    cache = ChunkCache(tmp_path / "cache")
    cache.open()
    cache.save("a" * 64, result)
    cache.close()
    return cache, result


@FUZZ17
@given(data=st.data())
@pytest.mark.slow
def test_the_chunk_reader_takes_only_an_intact_chunk(tmp_path, data):
    """A chunk file with bytes flipped, cut, added or replaced is refused with a reason, or
    (unchanged) read back exactly; the reader never raises."""
    cache, result = _chunk_file(tmp_path)
    path = cache.path("a" * 64)
    raw = path.read_bytes()
    kind = data.draw(st.sampled_from(["flip", "cut", "add", "random", "header", "same"]))
    if kind == "flip":
        i = data.draw(st.integers(0, len(raw) - 1))
        raw = raw[:i] + bytes([raw[i] ^ data.draw(st.integers(1, 255))]) + raw[i + 1:]
    elif kind == "cut":
        raw = raw[:data.draw(st.integers(0, len(raw) - 1))]
    elif kind == "add":
        raw = raw + data.draw(st.binary(min_size=1, max_size=50))
    elif kind == "random":
        raw = data.draw(st.binary(min_size=0, max_size=len(raw) + 10))
    elif kind == "header":
        first, head, body = raw.split(b"\n", 2)
        raw = first + b"\n" + data.draw(st.binary(max_size=200)).replace(b"\n", b"") + \
            b"\n" + body
    path.write_bytes(raw)
    got, problem = cache.load("a" * 64, 3, 12, 1)
    if kind == "same" or raw == _chunk_file(tmp_path / "again")[0].path("a" * 64).read_bytes():
        assert problem is None and np.array_equal(got.K_dtheta, result.K_dtheta)
    else:
        assert got is None and problem and "\n" not in problem


_ADDRESS = re.compile(r"^tcp://(\[[0-9A-Fa-f:.]+\]|[A-Za-z0-9.-]+):[0-9]{1,5}$")


@FUZZ17
@given(text=st.one_of(
    st.text(max_size=80),
    st.builds(lambda s, h, p: f"{s}{h}:{p}", st.sampled_from(["", "tcp://", "TCP://", "tls://",
                                                               "http://", "inproc://", "://"]),
              st.one_of(st.sampled_from(["127.0.0.1", "localhost", "[::1]", "a.b-c", "", "-x",
                                         "x_y", "[zz]"]), st.text(max_size=20)),
              st.one_of(st.integers(-5, 70000).map(str), st.text(max_size=8)))))
def test_a_scheduler_address_is_written_out_or_refused_in_one_line(text):
    from tiltgain.errors import EnvironmentSetupError
    from tiltgain.workflows.study_backends import scheduler_address

    try:
        address = scheduler_address(text)
    except EnvironmentSetupError as exc:
        _clean_error(exc)
        assert str(exc).startswith("--scheduler ")
        return
    assert _ADDRESS.match(address), address
    assert 1 <= int(address.rsplit(":", 1)[1]) <= 65535


_SECRET = "s3cret-content-never-shown"


@FUZZ17
@given(data=st.data())
@pytest.mark.slow
def test_extends_chains_are_merged_or_refused_naming_the_chain(tmp_path, data):
    """Random chains of up to five files (vehicle files, variants, text, lists, garbage, a
    folder, a missing name, cycles): each loads, or is refused in one line that names the
    chain and never shows a foreign file's content."""
    import tempfile

    tmp_path = Path(tempfile.mkdtemp(dir=tmp_path))      # one folder per example
    n = data.draw(st.integers(1, 5))
    names = [f"f{i}.yaml" for i in range(n)]
    for i, name in enumerate(names):
        kind = data.draw(st.sampled_from(["vehicle", "variant", "variant", "text", "list",
                                          "garbage", "folder", "keys"]))
        target = data.draw(st.one_of(st.sampled_from(names + ["missing.yaml", "f0.txt", ".",
                                                              str(CLEVER), "/dev/null"]),
                                     st.text(max_size=20)))
        path = tmp_path / name
        if kind == "vehicle":
            path.write_text(CLEVER_TEXT, encoding="utf-8")
        elif kind == "variant":
            body = data.draw(st.sampled_from(["", "lateral:\n  m: 420 kg\n", "bogus: 1\n",
                                              "lateral:\n  nope: 1 m\n", "cabin: 3\n"]))
            path.write_text(f"extends: {json.dumps(target)}\nname: v{i}\n{body}",
                            encoding="utf-8")
        elif kind == "text":
            path.write_text(f"{_SECRET} line one\n", encoding="utf-8")
        elif kind == "list":
            path.write_text(f"- {_SECRET}\n", encoding="utf-8")
        elif kind == "garbage":
            path.write_bytes(data.draw(st.binary(max_size=60)) + _SECRET.encode())
        elif kind == "keys":
            path.write_text(f"{_SECRET}: 1\n", encoding="utf-8")
        else:
            path.mkdir()
    (tmp_path / "f0.txt").write_text(f"{_SECRET}\n", encoding="utf-8")
    try:
        load_config(tmp_path / names[-1])
    except ConfigError as exc:
        _clean_error(exc)
        assert _SECRET not in str(exc), str(exc)


import json  # noqa: E402

SCHEDULE_CSV = (ROOT / "tables" / "clever" / "schedule.csv").read_text(encoding="utf-8")
SCHEDULE_META = (ROOT / "tables" / "clever" / "schedule.meta.json").read_text(encoding="utf-8")
CELLS = st.one_of(st.sampled_from(["", "1_0", "nan", "inf", "-0", "1e309", " 1", "0x10",
                                   "1" * 400, "ok", "held", "great", "-0.4", "1e-320"]),
                  floats.map(repr), st.text(max_size=12))


@FUZZ17
@given(data=st.data())
@pytest.mark.slow
def test_an_edited_schedule_is_refused_or_read_in_range(tmp_path, data):
    """Cells of schedule.csv or keys of its sidecar replaced: the table is refused in one line,
    or read with finite gains in range (and the digest check then refuses any change)."""
    from tiltgain.io.inputs.schedule_file import check_digest, read_schedule_csv

    lines = SCHEDULE_CSV.splitlines()
    meta = json.loads(SCHEDULE_META)
    for _ in range(data.draw(st.integers(1, 3))):
        if data.draw(st.booleans()):
            row = data.draw(st.integers(1, len(lines) - 1))
            cells = lines[row].split(",")
            cells[data.draw(st.integers(0, len(cells) - 1))] = data.draw(CELLS)
            lines[row] = ",".join(cells)
        else:
            key = data.draw(st.sampled_from(sorted(meta)))
            meta[key] = data.draw(st.one_of(CELLS, st.integers(), st.none()))
    (tmp_path / "schedule.csv").write_text("\n".join(lines) + "\n", encoding="utf-8")
    (tmp_path / "schedule.meta.json").write_text(json.dumps(meta), encoding="utf-8")
    try:
        table = read_schedule_csv(tmp_path / "schedule.csv")
        check_digest(table, load_config(CLEVER), str(CLEVER))
    except ConfigError as exc:
        _clean_error(exc)
        return
    assert np.all(np.isfinite(table.K_dtheta)) and np.all(table.K_dtheta >= 0)
    assert (tmp_path / "schedule.csv").read_text(encoding="utf-8") == SCHEDULE_CSV


# As real processes (issue 17): every command ends 0, 1, 2 or 3 with one line, never an
# internal error. TILTGAIN_FUZZ_PROCESSES sets the examples of each (default 6).

FUZZ_PROCESS = settings(max_examples=int(os.environ.get("TILTGAIN_FUZZ_PROCESSES", "6")),
                        derandomize=True, database=None, deadline=None,
                        suppress_health_check=[HealthCheck.too_slow,
                                               HealthCheck.data_too_large,
                                               HealthCheck.function_scoped_fixture])


def _run_clean(args: list[str], timeout: float = 300) -> int:
    proc = subprocess.run([sys.executable, "-m", "tiltgain", *args], capture_output=True,
                          text=True, timeout=timeout, errors="replace")
    assert proc.returncode in (0, 1, 2, 3), proc.stderr
    assert "Traceback" not in proc.stderr and "internal error" not in proc.stderr, proc.stderr
    if proc.returncode:
        lines = proc.stderr.strip().splitlines()
        assert len(lines) == 1 and lines[0].startswith("tiltgain: error: "), proc.stderr
    return proc.returncode


@pytest.mark.slow
@FUZZ_PROCESS
@given(content=mutated(STUDY_TEXT))
def test_mutated_study_files_as_processes(tmp_path, content):
    import tempfile

    from hypothesis import assume

    from tiltgain.io.inputs.study_file import load_study

    folder = Path(tempfile.mkdtemp(dir=tmp_path))
    path = _write(folder, "study.yaml", content)
    try:
        assume(load_study(path).size <= 16)      # a bounded run (huge ones are tried above)
    except ConfigError:
        pass
    _run_clean(["study", str(path), "--out", str(folder / "out"), "--jobs", "2",
                "--chunk-size", "5", "--no-plots", "--cache", str(folder / "cache")])


@pytest.mark.slow
@FUZZ_PROCESS
@given(data=st.data())
def test_edited_schedules_as_processes(tmp_path, data):
    """simulate --schedule with an edited schedule.csv or sidecar."""
    import tempfile

    folder = Path(tempfile.mkdtemp(dir=tmp_path))
    lines = SCHEDULE_CSV.splitlines()
    meta = json.loads(SCHEDULE_META)
    row = data.draw(st.integers(1, len(lines) - 1))
    cells = lines[row].split(",")
    cells[data.draw(st.integers(0, len(cells) - 1))] = data.draw(CELLS)
    lines[row] = ",".join(cells)
    if data.draw(st.booleans()):
        meta[data.draw(st.sampled_from(sorted(meta)))] = data.draw(st.one_of(CELLS,
                                                                             st.none()))
    (folder / "schedule.csv").write_text("\n".join(lines) + "\n", encoding="utf-8")
    (folder / "schedule.meta.json").write_text(json.dumps(meta), encoding="utf-8")
    short = folder / "step.yaml"
    short.write_text(MANOEUVRE_TEXTS["step-ayd.yaml"].replace("duration: 4 s", "duration: 1 s"),
                     encoding="utf-8")
    _run_clean(["simulate", str(CLEVER), str(short), "--speed", "30", "--schedule",
                str(folder / "schedule.csv"), "--out", str(folder / "o"), "--no-plots"])


@pytest.mark.slow
@FUZZ_PROCESS
@given(address=st.one_of(st.text(max_size=40), st.sampled_from(
    ["tcp://127.0.0.1:9", "127.0.0.1:8786x", "tcp://[::1]:9", "tls://a:1", "x:0"])))
def test_scheduler_addresses_as_processes(tmp_path, address):
    assume_text = address.replace("\x00", "")
    import tempfile

    folder = Path(tempfile.mkdtemp(dir=tmp_path))
    study = _write(folder, "s.yaml", STUDY_TEXT.split("checks:")[0].encode())
    code = _run_clean(["study", str(study), "--out", str(folder / "o"), "--scheduler",
                       assume_text, "--scheduler-timeout", "2", "--no-plots"])
    assert code == 2


# The readers of committed tables (tiltgain check): every format's files with numbers replaced
# by hostile tokens, bytes flipped, lines cut, doubled or dropped.

_TABLES = ROOT / "tables" / "clever"
_TOKENS = st.one_of(st.sampled_from(["1_0", "nan", "NaN", "inf", "-inf", "1e309", "1e99999",
                                     "1" * 4400, "0x10", "1.5.5", "", " ", "-", "+", "1e",
                                     "0.5f", "1U", "1e-320", "\u0661", "\x00", '"', "}", "/*"]),
                  floats.map(repr), st.text(max_size=10))


@FUZZ17
@given(data=st.data())
@pytest.mark.slow
def test_committed_table_readers_read_finite_values_or_refuse_in_one_line(tmp_path, data):
    """Each format's reader either reads finite numbers from an edited committed table or
    refuses it with one line (ConfigError, exit 2 in check); never another exception."""
    import tempfile

    from tiltgain.io.formats.table_readers import extract_files
    from tiltgain.io.formats.table_values import _DECIMAL
    from tiltgain.io.formats.tables import FILE_NAMES, FORMAT_FILES
    from tiltgain.io.inputs.committed_tables import read_committed

    folder = Path(tempfile.mkdtemp(dir=tmp_path))
    fmt = data.draw(st.sampled_from(sorted(FILE_NAMES)))
    for name in FORMAT_FILES[fmt]:
        (folder / name).write_bytes((_TABLES / name).read_bytes())
    name = data.draw(st.sampled_from(FORMAT_FILES[fmt]))
    raw = (folder / name).read_bytes()
    for _ in range(data.draw(st.integers(1, 3))):
        kind = data.draw(st.sampled_from(["number", "number", "number", "flip", "cut",
                                          "line"]))
        text = raw.decode("utf-8", "surrogateescape")
        if kind == "number" and _DECIMAL.search(text):
            spans = [m.span() for m in _DECIMAL.finditer(text)]
            i, j = spans[data.draw(st.integers(0, len(spans) - 1))]
            text = text[:i] + data.draw(_TOKENS) + text[j:]
        elif kind == "line" and text:
            lines = text.splitlines(keepends=True)
            k = data.draw(st.integers(0, len(lines) - 1))
            op = data.draw(st.sampled_from(["drop", "double"]))
            lines[k:k + 1] = [] if op == "drop" else [lines[k], lines[k]]
            text = "".join(lines)
        raw = text.encode("utf-8", "surrogateescape")
        if kind == "flip" and raw:
            i = data.draw(st.integers(0, len(raw) - 1))
            raw = raw[:i] + bytes([raw[i] ^ data.draw(st.integers(1, 255))]) + raw[i + 1:]
        elif kind == "cut":
            raw = raw[:data.draw(st.integers(0, len(raw)))]
    (folder / name).write_bytes(raw)
    main = folder / FILE_NAMES[fmt]
    try:
        texts, _ = read_committed(fmt, main)
        values = extract_files(fmt, texts, str(main))
    except ConfigError as exc:
        _clean_error(exc)
        return
    for row in values.rows.values():
        for value in row.values():
            assert isinstance(value, str) or math.isfinite(value), (fmt, row)
