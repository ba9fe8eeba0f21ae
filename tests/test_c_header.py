"""The C outputs as a controller's build uses them: compiled, linked, run and compared.

Every generated table is compiled into a test program that evaluates its look-ups at a list of
speeds (breakpoints, points in between, the next float on either side of a breakpoint, the
ends, 0, -0, subnormals, FLT_MAX, +-inf, quiet, signalling and negative NaNs) and prints the
bits of every result; the bits are compared with numpy.interp on the float32 table. Compilers
that are not installed are skipped with the reason (``pytest -ra`` prints it):

* the matrix: gcc, clang (C99, C11) and g++, clang++ (C++11, C++17) at -O0, -O2, -Os and
  -O2 -ffast-math, with -Wall -Wextra -Werror -pedantic and the conversion, shadowing,
  prototype, cast and float warnings; once more with AddressSanitizer and UBSan;
* a hosted-header-free build: -ffreestanding -nostdlib -static with its own _start (x86-64);
* Cortex-M4F: arm-none-eabi-gcc -mcpu=cortex-m4 -mfpu=fpv4-sp-d16 -mfloat-abi=hard, run on
  qemu-system-arm (machine mps2-an386) with semihosting;
* several schedules with their own C prefixes in one program;
* cppcheck with its MISRA C:2012 addon, clang's static analyzer and clang -Weverything.
"""

from __future__ import annotations

import dataclasses
import math
import re
import shutil
import subprocess
from pathlib import Path

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from tiltgain.config import Override
from tiltgain.design.sweep import STATUS_CODES, sweep
from tiltgain.io.formats.c_header import CAL_FILE_NAMES, calibration_pair, header_only
from tiltgain.io.formats.provenance import TableSettings
from tiltgain.io.inputs.vehicle_file import load_config

CLEVER = Path(__file__).resolve().parents[1] / "configs" / "clever.yaml"

WARNINGS = ["-Wall", "-Wextra", "-Werror", "-pedantic", "-Wconversion", "-Wdouble-promotion",
            "-Wshadow", "-Wcast-qual", "-Wcast-align", "-Wundef", "-Wfloat-equal",
            "-Wredundant-decls", "-Wwrite-strings"]
C_WARNINGS = ["-Wstrict-prototypes", "-Wmissing-prototypes", "-Wold-style-definition",
              "-Wbad-function-cast"]
CXX_WARNINGS = ["-Wold-style-cast", "-Wuseless-cast", "-Wmissing-declarations"]
LANGUAGES = [("gcc", ["-std=c99"]), ("gcc", ["-std=c11"]), ("clang", ["-std=c99"]),
             ("clang", ["-std=c11"]), ("g++", ["-std=c++11", "-x", "c++"]),
             ("g++", ["-std=c++17", "-x", "c++"]), ("clang++", ["-std=c++11", "-x", "c++"]),
             ("clang++", ["-std=c++17", "-x", "c++"])]
OPTIMISATIONS = [["-O0"], ["-O2"], ["-Os"], ["-O2", "-ffast-math"]]
SANITIZERS = ["-O1", "-g", "-fsanitize=address,undefined", "-fno-sanitize-recover=all"]


def _flags(cc: str, language: list[str]) -> list[str]:
    cxx = "c++" in language
    extra = CXX_WARNINGS if cxx else C_WARNINGS
    if cc.startswith("clang"):
        extra = [w for w in extra if w != "-Wuseless-cast"]
    return [*language, *WARNINGS, *extra]


def _need(tool: str) -> str:
    path = shutil.which(tool)
    if path is None:
        pytest.skip(f"{tool} is not installed (apt-get install {tool}; .ci/run installs it)")
    return path


# --------------------------------------------------------------------------------------------
# The test program.

def f32_bits(x: float) -> int:
    return int(np.array([x], dtype=np.float32).view(np.uint32)[0])


def bits_f32(u: int) -> float:
    return float(np.array([u], dtype=np.uint32).view(np.float32)[0])


SPECIAL = [0.0, -0.0, 1e-45, -1e-45, 1.17549435e-38, -5.0, 3.4028235e38, -3.4028235e38]
SPECIAL_BITS = [f32_bits(x) for x in SPECIAL] + [0x7F800000, 0xFF800000, 0x7FC00000,
                                                  0x7FC00001, 0x7F800001, 0xFFC00000]


def probe_speeds(breakpoints: list[float], rng: np.random.Generator, between: int = 6
                 ) -> list[int]:
    """float32 bit patterns of the speeds a test evaluates a table at."""
    v = np.array(breakpoints, dtype=np.float32)
    out = list(v)
    out += [np.nextafter(x, np.float32(np.inf)) for x in v]
    out += [np.nextafter(x, np.float32(-np.inf)) for x in v]
    for a, b in zip(v, v[1:], strict=False):
        out += list(rng.uniform(a, b, between).astype(np.float32))
        out.append(np.float32((np.float64(a) + np.float64(b)) / 2))
    out += [np.float32(v[0]) - np.float32(1), np.float32(v[-1]) + np.float32(1)]
    return [f32_bits(float(x)) for x in out] + SPECIAL_BITS


@dataclasses.dataclass
class Table:
    """One generated table in a test program."""

    prefix: str
    include: str
    speeds_kmh: list[float]
    gains: dict[str, list[float]]
    status: list[int]
    nan_row: int
    probes: list[int]


def table_of(schedule, prefix: str, include: str, probes: list[int] | None = None,
             nan_row: str = "highest") -> Table:
    def f(x):
        return float(np.float32(float(f"{x:.6g}")))

    speeds = [f(r.speed_kmh) for r in schedule.rows]
    gains = {name: [f(getattr(r, attr)) for r in schedule.rows]
             for name, attr in (("k_dtheta", "K_dtheta"), ("k_delta_d", "K_delta_d"),
                                ("k_theta_d", "K_theta_d"))}
    if probes is None:
        probes = probe_speeds(speeds, np.random.default_rng(len(speeds)))
    return Table(prefix, include, speeds, gains, [STATUS_CODES[r.status] for r in schedule.rows],
                 len(speeds) - 1 if nan_row == "highest" else 0, probes)


HARNESS = r"""
#include <stdbool.h>
#include <stdint.h>
@INCLUDES@
#ifdef __cplusplus
#define CAST(T, x) static_cast<T>(x)
#else
#define CAST(T, x) ((T)(x))
#endif
@EMIT@
static float from_bits(uint32_t u)
{
    union { uint32_t u; float f; } p;
    p.u = u;
    return p.f;
}

static uint32_t to_bits(float f)
{
    union { uint32_t u; float f; } p;
    p.f = f;
    return p.u;
}

static void emit_word(uint32_t x)
{
    char buf[10];
    int k;
    for (k = 0; k < 8; ++k) {
        uint32_t d = (x >> (28 - 4 * k)) & 15U;
        buf[k] = CAST(char, d < 10U ? 48U + d : 87U + d);
    }
    buf[8] = ' ';
    buf[9] = '\0';
    emit(buf);
}
@TABLES@
static void run(void)
{
    uint32_t i;
@RUN@
}
@MAIN@
"""

EMIT_HOSTED = """#include <stdio.h>
static void emit(const char *text)
{
    (void)fputs(text, stdout);
}
"""
MAIN_HOSTED = """int main(void)
{
    run();
    return 0;
}
"""

EMIT_LINUX_X86_64 = """static void emit(const char *text)
{
    long n = 0;
    long ret;
    while (text[n] != '\\0') {
        ++n;
    }
    __asm__ volatile("syscall" : "=a"(ret) : "a"(1L), "D"(1L), "S"(text), "d"(n)
                     : "rcx", "r11", "memory");
    (void)ret;
}
"""
MAIN_LINUX_X86_64 = """void _start(void);
__attribute__((force_align_arg_pointer, noreturn)) void _start(void)
{
    run();
    __asm__ volatile("syscall" : : "a"(60L), "D"(0L) : "rcx", "r11", "memory");
    for (;;) {
    }
}
"""

EMIT_SEMIHOSTING = """static void emit(const char *text)
{
    register uint32_t r0 __asm__("r0") = 0x04U;   /* SYS_WRITE0 */
    register const char *r1 __asm__("r1") = text;
    __asm__ volatile("bkpt 0xab" : "+r"(r0) : "r"(r1) : "memory");
}
"""
MAIN_CORTEX_M = """extern uint32_t __stack_top, _sdata, _edata, _sidata, _sbss, _ebss;
__attribute__((noinline, noreturn)) static void semihosting_exit(uint32_t code)
{
    uint32_t block[2] = {0x20026U, 0U};   /* ADP_Stopped_ApplicationExit, exit code */
    register uint32_t r0 __asm__("r0") = 0x20U;   /* SYS_EXIT_EXTENDED */
    register uint32_t *r1 __asm__("r1") = block;
    block[1] = code;
    __asm__ volatile("bkpt 0xab" : "+r"(r0) : "r"(r1) : "memory");
    for (;;) {
    }
}
void reset(void);
__attribute__((noreturn)) void reset(void)
{
    uint32_t *src = &_sidata;
    uint32_t *dst = &_sdata;
    while (dst < &_edata) {
        *dst++ = *src++;
    }
    for (dst = &_sbss; dst < &_ebss; ++dst) {
        *dst = 0U;
    }
    *CAST(volatile uint32_t *, 0xE000ED88U) |= 0xFU << 20;   /* CPACR: the FPU on */
    __asm__ volatile("dsb\\n\\tisb" : : : "memory");
    run();
    semihosting_exit(0U);
}
__attribute__((section(".vectors"), used)) static const uint32_t vectors[2] = {
    CAST(uint32_t, &__stack_top), CAST(uint32_t, &reset)};
"""
CORTEX_M_LD = """MEMORY { FLASH (rx) : ORIGIN = 0x00000000, LENGTH = 4M
         RAM (rwx) : ORIGIN = 0x20000000, LENGTH = 4M }
SECTIONS {
  .text : { KEEP(*(.vectors)) *(.text*) *(.rodata*) } > FLASH
  .data : { _sdata = .; *(.data*) *(.tiltgain_cal*) _edata = .; } > RAM AT > FLASH
  _sidata = LOADADDR(.data);
  .bss : { _sbss = .; *(.bss*) *(COMMON) _ebss = .; } > RAM
  __stack_top = ORIGIN(RAM) + LENGTH(RAM);
}
"""


def program(tables: list[Table], emit: str = EMIT_HOSTED, main: str = MAIN_HOSTED) -> str:
    includes = "\n".join(f'#include "{t.include}"' for t in tables)
    arrays, run = [], []
    for k, t in enumerate(tables):
        words = ", ".join(f"0x{u:08X}U" for u in t.probes)
        arrays.append(f"static volatile uint32_t probes{k}[{len(t.probes)}] = {{{words}}};")
        p = t.prefix
        run.append(f"""    for (i = 0U; i < {len(t.probes)}U; ++i) {{
        float v = from_bits(probes{k}[i]);
        emit("{p} ");
        emit_word(to_bits({p}k_dtheta_at(v)));
        emit_word(to_bits({p}k_delta_d_at(v)));
        emit_word(to_bits({p}k_theta_d_at(v)));
        emit_word(CAST(uint32_t, {p}status_at(v)));
        emit_word({p}speed_is_finite(v) ? 1U : 0U);
        emit("\\n");
    }}""")
    return (HARNESS.replace("@INCLUDES@", includes).replace("@EMIT@", emit)
            .replace("@TABLES@", "\n".join(arrays)).replace("@RUN@", "\n".join(run))
            .replace("@MAIN@", main))


def parse_output(text: str) -> dict[str, list[tuple[float, float, float, int, int]]]:
    out: dict[str, list[tuple[float, float, float, int, int]]] = {}
    for line in text.splitlines():
        prefix, *words = line.split()
        k, d, t, status, finite = (int(w, 16) for w in words)
        out.setdefault(prefix, []).append((bits_f32(k), bits_f32(d), bits_f32(t), status,
                                           finite))
    return out


# --------------------------------------------------------------------------------------------
# What the look-ups must give: numpy.interp on the float32 table, the documented fault policy.

ULP_TIGHT, ULP_LOOSE = 2.0, 3.0


def ulp_bound(values: list[float], i: int) -> float:
    """2 ULP where the two breakpoint values are within a factor 4, else 3 (c_header.py)."""
    a, b = abs(values[i]), abs(values[i + 1])
    if min(a, b) == 0.0 and max(a, b) == 0.0:
        return ULP_TIGHT
    return ULP_TIGHT if (max(a, b) - min(a, b)) <= 0.6 * (max(a, b) + min(a, b)) else ULP_LOOSE


def expected_row(t: Table, bits: int) -> tuple[int | None, int | None, float | None, int, int]:
    """(row or None, segment or None, speed, status, finite) for one probe."""
    v = bits_f32(bits)
    s = t.speeds_kmh
    n = len(s)
    if math.isnan(v):
        return t.nan_row, None, None, t.status[t.nan_row], 0
    if math.isinf(v):
        row = n - 1 if v > 0 else 0
        return row, None, None, t.status[row], 0
    if v <= s[0]:
        return 0, None, None, t.status[0], 1
    if v >= s[-1]:
        return n - 1, None, None, t.status[-1], 1
    if v in s:
        row = s.index(v)
        return row, None, None, t.status[row], 1
    i = int(np.searchsorted(s, v, side="right")) - 1
    return None, i, v, max(t.status[i], t.status[i + 1]), 1


def compare(t: Table, got: list[tuple[float, float, float, int, int]]) -> float:
    """Assert the results of one table; returns the worst error in float32 ULP."""
    assert len(got) == len(t.probes), t.prefix
    worst = 0.0
    for bits, result in zip(t.probes, got, strict=True):
        row, seg, v, status, finite = expected_row(t, bits)
        assert result[3] == status, (t.prefix, hex(bits), "status")
        assert result[4] == finite, (t.prefix, hex(bits), "finite")
        for j, name in enumerate(("k_dtheta", "k_delta_d", "k_theta_d")):
            values = t.gains[name]
            if row is not None:          # a breakpoint, an end or a fault: the value exactly
                assert result[j] == values[row], (t.prefix, name, hex(bits), result[j])
                continue
            ref = float(np.interp(v, t.speeds_kmh, values))
            ulp = float(np.spacing(np.float32(abs(ref)))) if ref != 0 else 1.4e-45
            err = abs(result[j] - ref) / ulp
            worst = max(worst, err)
            assert err <= ulp_bound(values, seg), (t.prefix, name, v, result[j], ref, err)
            lo, hi = sorted((values[seg], values[seg + 1]))
            assert lo <= result[j] <= hi, (t.prefix, name, v)      # never overshoots
    return worst


# --------------------------------------------------------------------------------------------
# Builds.

def write_tables(folder: Path, schedules, forms=None, nan_row: str = "highest",
                 probes: list[int] | None = None) -> list[Table]:
    """Each schedule's C files in ``folder/<prefix>/``, prefix t0_, t1_, ... (form "h" or
    "c"); returns the Tables and writes nothing else."""
    tables = []
    for k, sched in enumerate(schedules):
        prefix = f"t{k}_"
        form = (forms or ["h"] * len(schedules))[k]
        sub = folder / prefix
        sub.mkdir(parents=True, exist_ok=True)
        s = TableSettings(c_prefix=prefix, cal_prefix=prefix, nan_row=nan_row)
        if form == "h":
            (sub / "schedule.h").write_text(header_only(sched, s), encoding="utf-8")
            include = f"{prefix}/schedule.h"
        else:
            header, source = calibration_pair(sched, s)
            (sub / CAL_FILE_NAMES[0]).write_text(header, encoding="utf-8")
            (sub / CAL_FILE_NAMES[1]).write_text(source, encoding="utf-8")
            include = f"{prefix}/{CAL_FILE_NAMES[0]}"
        tables.append(table_of(sched, prefix, include, probes, nan_row))
    return tables


def sources(folder: Path) -> list[str]:
    return sorted(str(p) for p in folder.glob("t*_/schedule_cal.c"))


def build_and_run(folder: Path, tables: list[Table], cc: str, flags: list[str],
                  extra_sources: tuple[str, ...] = ()) -> dict:
    (folder / "main.c").write_text(program(tables), encoding="utf-8")
    exe = folder / f"main-{Path(cc).name}-{abs(hash(tuple(flags))) % 10**8}"
    cmd = [cc, *flags, "-I", str(folder), str(folder / "main.c"), *sources(folder),
           *extra_sources, "-o", str(exe)]
    proc = subprocess.run(cmd, capture_output=True, text=True)
    assert proc.returncode == 0, f"{' '.join(cmd)}\n{proc.stderr}"
    run = subprocess.run([str(exe)], capture_output=True, text=True, timeout=60)
    assert run.returncode == 0, run.stderr
    return parse_output(run.stdout)


@pytest.fixture(scope="module")
def uneven():
    return sweep(load_config(CLEVER, [Override("sweep.speeds", "10, 25, 30, 47.5, 80, 118")]))


@pytest.fixture(scope="module")
def wide():
    """Neighbouring values far apart (Kδd over 1..300 km/h): the 3-ULP case."""
    return sweep(load_config(CLEVER, [Override("sweep.speeds", "1, 1.001, 100, 300")]))


@pytest.mark.slow
def test_lookups_match_numpy_interp_and_the_fault_policy(schedule, uneven, wide, tmp_path):
    cc = _need("gcc")
    tables = write_tables(tmp_path, [schedule, uneven, wide], forms=["h", "c", "h"])
    got = build_and_run(tmp_path, tables, cc, [*_flags("gcc", ["-std=c99"]), "-O2"])
    worst = [compare(t, got[t.prefix]) for t in tables]
    assert max(worst) <= ULP_LOOSE
    print(f"worst interpolation error: {', '.join(f'{w:.2f}' for w in worst)} float32 ULP")


def test_at_a_breakpoint_the_value_and_status_are_the_rows(schedule, tmp_path):
    # issue 16 item 8: at exactly 30 km/h status_at said held although the row is ok, and
    # Kδd at 20 km/h came out one ULP off the table's value
    cc = _need("gcc")
    probes = [f32_bits(v) for v in (20.0, 30.0, 40.0)]
    (t,) = write_tables(tmp_path, [schedule], probes=probes)
    got = build_and_run(tmp_path, [t], cc, ["-std=c99", "-O2"])[t.prefix]
    assert [g[3] for g in got] == [1, 0, 0]                      # held, ok, ok
    assert [g[1] for g in got] == t.gains["k_delta_d"][1:4]      # exactly the table's values


def test_the_nan_row_can_be_chosen(schedule, tmp_path):
    cc = _need("gcc")
    (t,) = write_tables(tmp_path, [schedule], nan_row="lowest")
    got = build_and_run(tmp_path, [t], cc, ["-std=c99", "-O2", "-ffast-math"])
    compare(t, got[t.prefix])
    text = (tmp_path / "t0_" / "schedule.h").read_text()
    bad = tmp_path / "bad.c"
    bad.write_text('#define T0_NAN_ROW 99\n#include "t0_/schedule.h"\nint bad;\n')
    proc = subprocess.run([cc, "-std=c99", "-I", str(tmp_path), "-c", str(bad), "-o",
                           str(tmp_path / "bad.o")], capture_output=True, text=True)
    assert proc.returncode != 0 and "T0_NAN_ROW" in proc.stderr
    assert "#define T0_NAN_ROW 0" in text


@pytest.mark.slow
def test_two_schedules_and_two_forms_link_in_one_program(schedule, uneven, tmp_path):
    """Three tables, their own prefixes, both forms, the header included twice and from a
    second translation unit: no symbol, macro or guard collides."""
    cc = _need("gcc")
    tables = write_tables(tmp_path, [schedule, uneven, schedule], forms=["h", "h", "c"])
    other = tmp_path / "other.c"
    other.write_text("\n".join(f'#include "{t.include}"\n#include "{t.include}"'
                               for t in tables)
                     + "\nfloat other_unit(float v);\nfloat other_unit(float v)\n{\n"
                     "    return t0_k_dtheta_at(v) + t1_k_dtheta_at(v) + t2_k_dtheta_at(v);\n}\n",
                     encoding="utf-8")
    flags = [*_flags("gcc", ["-std=c99"]), "-O2"]
    got = build_and_run(tmp_path, tables, cc, flags, (str(other),))
    for t in tables:
        compare(t, got[t.prefix])
    # every identifier, macro and include guard of a table starts with its prefix
    for t in tables:
        text = (tmp_path / t.include).read_text()
        if t.include.endswith("_cal.h"):
            text += (tmp_path / t.prefix / CAL_FILE_NAMES[1]).read_text()
        code = re.sub(r"/\*.*?\*/", "", text, flags=re.S)
        code = re.sub(r'"(?:[^"\\]|\\.)*"', '""', code)
        macros = re.findall(r"#\s*(?:define|ifndef|ifdef)\s+(\w+)", code)
        macros = [m for m in macros if m != "__cplusplus"]
        assert macros and all(m.startswith(t.prefix.upper()) for m in macros), macros
        names = set(re.findall(r"\b([A-Za-z_]\w*)\s*[\[(=;]", code))
        keywords = {"if", "for", "while", "return", "union", "sizeof", "defined",
                    "__has_builtin", "__builtin_bit_cast", "pun", "bits", "result", "i",
                    "speed_class", "below", "above", "weight", "upper", "a", "b", "first",
                    "second", "table", "speed_kmh", "x", "f", "u", "C", "extern", "break", "true",
                    "false"}
        foreign = {n for n in names - keywords if not n.lower().startswith(t.prefix)}
        assert not foreign, foreign


@pytest.mark.slow
@pytest.mark.parametrize("cc, language", LANGUAGES, ids=lambda x: x if isinstance(x, str)
                         else x[0].removeprefix("-std="))
def test_compile_matrix(schedule, uneven, tmp_path, cc, language):
    _need(cc)
    tables = write_tables(tmp_path, [schedule, uneven], forms=["h", "c"])
    for opt in [*OPTIMISATIONS, SANITIZERS]:
        for qualifier in ([], ["-DT1_CAL_QUALIFIER=volatile const"]):
            got = build_and_run(tmp_path, tables, cc, [*_flags(cc, language), *opt,
                                                       *qualifier])
            for t in tables:
                compare(t, got[t.prefix])


# --------------------------------------------------------------------------------------------
# Every table --speeds and --refine can produce (hypothesis).

def _grid_text(values) -> str:
    return ",".join(f"{v:.6g}" for v in values)


@st.composite
def grids(draw):
    """A --speeds grid: even spacings that are integers, powers of two or tiny, random
    decimals, one or two rows, all in the plausible range 1..400 km/h."""
    kind = draw(st.sampled_from(["integer", "power-of-two", "tiny", "random", "few"]))
    if kind == "integer":
        step = draw(st.integers(1, 40))
        start = draw(st.integers(1, 120))
        n = draw(st.integers(2, min(14, (400 - start) // step + 1)))
        values = [start + k * step for k in range(n)]
    elif kind == "power-of-two":
        step = 2.0 ** draw(st.integers(-6, 5))
        start = draw(st.integers(4, 200))
        n = draw(st.integers(2, 12))
        values = [start + k * step for k in range(n)]
    elif kind == "tiny":
        start = draw(st.integers(2, 300))
        step = {1: 1e-3, 2: 1e-3, 3: 1e-3}.get(len(str(start)), 1e-3) * draw(st.integers(1, 9))
        n = draw(st.integers(2, 6))
        values = [round(start + k * step, 4) for k in range(n)]
    elif kind == "random":
        raw = draw(st.lists(st.floats(1.0, 400.0), min_size=2, max_size=10))
        places = draw(st.integers(0, 3))
        values = sorted({round(v, places) for v in raw if round(v, places) >= 1.0})
    else:
        values = sorted(set(draw(st.lists(st.integers(1, 400), min_size=1, max_size=2))))
    return _grid_text(values)


def _schedule_or_none(grid: str, refine: bool = False):
    try:
        s = sweep(load_config(CLEVER, [Override("sweep.speeds", grid)]), refine=refine,
                  max_rows=24)
    except Exception:   # a grid the vehicle file refuses (e.g. duplicates after rounding)
        return None
    return None if s.undecided else s


def _check_grids(tmp_path: Path, grid_list: list[str], matrix: list[tuple[str, list[str]]],
                 refine: bool = False) -> float:
    schedules = [s for s in (_schedule_or_none(g, refine) for g in grid_list) if s is not None]
    if not schedules:
        return 0.0
    folder = tmp_path / f"g{abs(hash(tuple(grid_list))) % 10**8}"
    tables = write_tables(folder, schedules, forms=["h", "c"] * len(schedules))
    worst = 0.0
    for cc, flags in matrix:
        got = build_and_run(folder, tables, cc, flags)
        for t in tables:
            worst = max(worst, compare(t, got[t.prefix]))
    return worst


@pytest.mark.slow
def test_a_one_speed_table_gives_its_row_at_every_speed(tmp_path):
    """A table of one speed (docs/outputs.md, "A table of one speed"): both C forms compile
    and every probe (the breakpoint, speeds on either side, NaN, +-inf) gives the row."""
    one = _schedule_or_none("40")
    assert one is not None and len(one.rows) == 1
    tables = write_tables(tmp_path, [one, one], forms=["h", "c"])
    for cc, language in [("gcc", ["-std=c99"]), ("g++", ["-std=c++11", "-x", "c++"])]:
        got = build_and_run(tmp_path, tables, _need(cc), [*_flags(cc, language), "-O2"])
        for t in tables:
            assert len(t.probes) > 10
            assert compare(t, got[t.prefix]) == 0.0      # every probe is row 0, exactly


@settings(max_examples=12, deadline=None, derandomize=True,
          suppress_health_check=[HealthCheck.function_scoped_fixture, HealthCheck.too_slow])
@given(st.lists(grids(), min_size=1, max_size=4))
@pytest.mark.slow
def test_every_grid_compiles_and_interpolates_within_the_bound(tmp_path, grid_list):
    cc = _need("gcc")
    _check_grids(tmp_path, grid_list, [(cc, [*_flags("gcc", ["-std=c99"]), "-O2"])])


@pytest.mark.slow
@settings(max_examples=4, deadline=None, derandomize=True,
          suppress_health_check=[HealthCheck.function_scoped_fixture, HealthCheck.too_slow])
@given(grid_list=st.lists(grids(), min_size=6, max_size=10))
@pytest.mark.parametrize("compiler", sorted({cc for cc, _ in LANGUAGES}))
def test_every_grid_under_the_whole_matrix(tmp_path, compiler, grid_list):
    path = _need(compiler)            # a missing compiler is a reported skip, not dropped
    matrix = [(path, [*_flags(cc, lang), *opt]) for cc, lang in LANGUAGES if cc == compiler
              for opt in OPTIMISATIONS]
    _check_grids(tmp_path, grid_list, matrix)


@pytest.mark.slow
@pytest.mark.parametrize("grid, criterion", [("30,120", "monotone"), ("10,40,120", "monotone"),
                                             ("30,65,120", "below-demand")])
def test_refined_tables_compile_and_interpolate(tmp_path, grid, criterion):
    cc = _need("gcc")
    eq57 = ([Override("hydraulics.actuator", "first-order")] if criterion == "monotone"
            else [])   # eq 57, whose refinement adds the breakpoints docs/outputs.md lists
    sched = sweep(load_config(CLEVER, [Override("sweep.speeds", grid),
                                       Override("sweep.criterion", criterion), *eq57]),
                  refine=True, max_rows=24)
    tables = write_tables(tmp_path, [sched, sched], forms=["h", "c"])
    for opt in OPTIMISATIONS:
        got = build_and_run(tmp_path, tables, cc, [*_flags("gcc", ["-std=c99"]), *opt])
        for t in tables:
            compare(t, got[t.prefix])


# --------------------------------------------------------------------------------------------
# No hosted header, no library call: freestanding and Cortex-M4F.

@pytest.mark.slow
def test_the_generated_code_calls_no_library_function(schedule, tmp_path):
    cc = _need("gcc")
    nm = _need("nm")
    write_tables(tmp_path, [schedule, schedule], forms=["h", "c"])
    use = tmp_path / "use.c"
    use.write_text('#include "t0_/schedule.h"\nfloat use(float v);\nfloat use(float v)\n{\n'
                   "    return t0_k_dtheta_at(v) + t0_k_delta_d_at(v) + t0_k_theta_d_at(v)"
                   " + (t0_speed_is_finite(v) ? 1.0f : 0.0f) + (float)t0_status_at(v);\n}\n")
    for src in (use, tmp_path / "t1_" / "schedule_cal.c"):
        for opt in OPTIMISATIONS:
            obj = tmp_path / (src.stem + ".o")
            proc = subprocess.run([cc, "-std=c99", "-ffreestanding", *opt, "-I", str(tmp_path),
                                   "-c", str(src), "-o", str(obj)], capture_output=True,
                                  text=True)
            assert proc.returncode == 0, proc.stderr
            undefined = subprocess.run([nm, "-u", str(obj)], capture_output=True, text=True,
                                       check=True).stdout.split()
            assert undefined == [], (src.name, opt, undefined)
    header, source = calibration_pair(schedule)
    for text in (header_only(schedule), header):
        includes = set(re.findall(r"#include <([^>]+)>", text))
        assert includes == {"stdbool.h", "stdint.h", "float.h"}      # freestanding headers
    assert re.findall(r"#include (\S+)", source) == ['"schedule_cal.h"', "TILTGAIN_CAL_MEMMAP",
                                                     "TILTGAIN_CAL_MEMMAP"]


@pytest.mark.parametrize("cc", ["gcc", "clang"])
@pytest.mark.slow
def test_freestanding_nostdlib_program_runs(schedule, uneven, tmp_path, cc):
    import platform

    if platform.machine() != "x86_64":
        pytest.skip("the freestanding test program's _start is written for x86-64 Linux")
    _need(cc)
    tables = write_tables(tmp_path, [schedule, uneven], forms=["h", "c"])
    (tmp_path / "main.c").write_text(program(tables, EMIT_LINUX_X86_64, MAIN_LINUX_X86_64),
                                     encoding="utf-8")
    exe = tmp_path / "main"
    for opt in OPTIMISATIONS:
        cmd = [cc, "-std=c99", "-ffreestanding", "-nostdlib", "-static",
               "-fno-tree-loop-distribute-patterns" if cc == "gcc" else "-fno-builtin",
               *WARNINGS, *C_WARNINGS, *opt, "-I", str(tmp_path), str(tmp_path / "main.c"),
               *sources(tmp_path), "-o", str(exe)]
        proc = subprocess.run(cmd, capture_output=True, text=True)
        assert proc.returncode == 0, f"{' '.join(cmd)}\n{proc.stderr}"
        run = subprocess.run([str(exe)], capture_output=True, text=True, timeout=60)
        assert run.returncode == 0
        got = parse_output(run.stdout)
        for t in tables:
            compare(t, got[t.prefix])


CORTEX_M4F = ["-mcpu=cortex-m4", "-mthumb", "-mfloat-abi=hard", "-mfpu=fpv4-sp-d16"]


@pytest.mark.slow
def test_cortex_m4f_build_and_run_on_qemu(schedule, uneven, tmp_path):
    cc = _need("arm-none-eabi-gcc")
    tables = write_tables(tmp_path, [schedule, uneven], forms=["h", "c"])
    (tmp_path / "main.c").write_text(program(tables, EMIT_SEMIHOSTING, MAIN_CORTEX_M),
                                     encoding="utf-8")
    (tmp_path / "m4.ld").write_text(CORTEX_M_LD, encoding="utf-8")
    qemu = shutil.which("qemu-system-arm")
    sizes = {}
    for opt in OPTIMISATIONS:
        exe = tmp_path / "m4.elf"
        cmd = [cc, *CORTEX_M4F, "-std=c99", "-ffreestanding", "-nostdlib",
               "-fno-tree-loop-distribute-patterns", *WARNINGS, *C_WARNINGS, *opt,
               "-DT1_CAL_QUALIFIER=volatile const",
               "-DT1_CAL_SECTION=__attribute__((section(\".tiltgain_cal\")))",
               "-T", str(tmp_path / "m4.ld"), "-I", str(tmp_path), str(tmp_path / "main.c"),
               *sources(tmp_path), "-o", str(exe)]
        proc = subprocess.run(cmd, capture_output=True, text=True)
        assert proc.returncode == 0, f"{' '.join(cmd)}\n{proc.stderr}"
        obj = tmp_path / "cal.o"
        subprocess.run([cc, *CORTEX_M4F, "-std=c99", "-ffreestanding", *opt, "-I",
                        str(tmp_path), "-c", sources(tmp_path)[0], "-o", str(obj)], check=True)
        size = subprocess.run(["arm-none-eabi-size", str(obj)], capture_output=True, text=True,
                              check=True).stdout.splitlines()[1].split()
        sizes[" ".join(opt)] = int(size[0])
        if qemu is None:
            continue
        run = subprocess.run([qemu, "-M", "mps2-an386", "-nographic", "-monitor", "none",
                              "-serial", "none", "-semihosting-config",
                              "enable=on,target=native", "-kernel", str(exe)],
                             capture_output=True, text=True, timeout=60)
        assert run.returncode == 0, (opt, run.returncode, run.stderr, run.stdout[-300:])
        # qemu's semihosting console writes to standard output or error
        lines = [x for x in (run.stdout + "\n" + run.stderr).splitlines()
                 if re.match(r"t\d+_ [0-9a-f]{8} ", x)]
        got = parse_output("\n".join(lines))
        for t in tables:
            compare(t, got[t.prefix])
    print(f"Cortex-M4F code of schedule_cal.c (text bytes): {sizes}")
    if qemu is None:
        pytest.skip("built for Cortex-M4F; qemu-system-arm is not installed, so not run "
                    "(apt-get install qemu-system-arm)")


# --------------------------------------------------------------------------------------------
# Calibration memory, static analysis.

def test_calibration_tables_go_into_the_named_section(schedule, tmp_path):
    cc = _need("gcc")
    readelf = _need("readelf")
    write_tables(tmp_path, [schedule], forms=["c"])
    obj = tmp_path / "cal.o"
    proc = subprocess.run([cc, "-std=c99", "-O2", "-I", str(tmp_path),
                           "-DT0_CAL_QUALIFIER=volatile const",
                           "-DT0_CAL_SECTION=__attribute__((section(\".calib\")))",
                           "-c", sources(tmp_path)[0], "-o", str(obj)],
                          capture_output=True, text=True)
    assert proc.returncode == 0, proc.stderr
    symbols = subprocess.run([readelf, "-sW", str(obj)], capture_output=True, text=True,
                             check=True).stdout
    sections = subprocess.run([readelf, "-SW", str(obj)], capture_output=True, text=True,
                              check=True).stdout
    index = {m.group(1): m.group(2) for m in re.finditer(r"\[\s*(\d+)\]\s+(\S+)", sections)}
    where = {m.group(2): index.get(m.group(1)) for m in
             re.finditer(r"OBJECT\s+GLOBAL\s+DEFAULT\s+(\d+)\s+(\w+)", symbols)}
    for name in ("t0_k_dtheta", "t0_k_delta_d", "t0_k_theta_d", "t0_epk"):
        assert where[name] == ".calib", (name, where)
    for name in ("t0_speed_kmh", "t0_inv_dspeed_kmh", "t0_status"):
        assert where[name].startswith(".rodata"), (name, where)   # fixed: not calibratable


def test_memmap_hook_places_the_tables_with_pragmas(schedule, tmp_path):
    cc = _need("clang")
    write_tables(tmp_path, [schedule], forms=["c"])
    (tmp_path / "memmap.h").write_text(
        "#ifdef T0_START_SEC_CALIB\n#undef T0_START_SEC_CALIB\n"
        '#pragma clang section rodata=".calib_rodata" data=".calib_data"\n#endif\n'
        "#ifdef T0_STOP_SEC_CALIB\n#undef T0_STOP_SEC_CALIB\n"
        '#pragma clang section rodata="" data=""\n#endif\n', encoding="utf-8")
    obj = tmp_path / "cal.o"
    proc = subprocess.run([cc, "-std=c99", "-O2", "-I", str(tmp_path),
                           '-DT0_CAL_MEMMAP="memmap.h"', "-c", sources(tmp_path)[0], "-o",
                           str(obj)], capture_output=True, text=True)
    assert proc.returncode == 0, proc.stderr
    out = subprocess.run([_need("objdump"), "-t", str(obj)], capture_output=True, text=True,
                         check=True).stdout
    section = {line.split()[-1]: line.split()[3] for line in out.splitlines()
               if line.split() and line.split()[-1].startswith("t0_")}
    assert section["t0_k_dtheta"] == ".calib_rodata" and section["t0_epk"] == ".calib_rodata"
    assert section["t0_speed_kmh"] == ".rodata"


# The MISRA C:2012 findings cppcheck's addon reports on the generated code, each a documented
# deviation (docs/outputs.md): 19.2 the union of the bit test, 2.5 macros the code does not
# use itself (the interface: version, digest, status codes), 8.7 and 8.9 tables with external
# or file scope (a calibration tool addresses them), 20.1 the MemMap include.
MISRA_DEVIATIONS = {"misra-c2012-19.2", "misra-c2012-2.5", "misra-c2012-8.7",
                    "misra-c2012-8.9", "misra-c2012-20.1"}


@pytest.mark.slow
def test_cppcheck_misra_addon_finds_only_the_documented_deviations(schedule, tmp_path):
    cppcheck = _need("cppcheck")
    write_tables(tmp_path, [schedule, schedule], forms=["h", "c"])
    use = tmp_path / "use.c"
    use.write_text('#include "t0_/schedule.h"\nfloat use(float v);\nfloat use(float v)\n{\n'
                   "    float s = t0_k_dtheta_at(v) + t0_k_delta_d_at(v) + t0_k_theta_d_at(v);\n"
                   "    if (t0_speed_is_finite(v) && (t0_status_at(v) == T0_STATUS_OK)) {\n"
                   "        s = s + 1.0f;\n    }\n    return s;\n}\n", encoding="utf-8")
    proc = subprocess.run([cppcheck, "--addon=misra", "--enable=all", "--std=c99",
                           "-DFLT_RADIX=2", "-DFLT_MANT_DIG=24", "-DFLT_MAX_EXP=128",
                           "--suppress=missingIncludeSystem", "--suppress=unusedFunction",
                           "--suppress=unmatchedSuppression", "-I", str(tmp_path),
                           "--template={file}:{line}: {id}", "-q", str(use),
                           *sources(tmp_path)], capture_output=True, text=True)
    findings = [line for line in proc.stderr.splitlines() if line.strip()]
    ids = {line.split(": ")[-1] for line in findings}
    assert ids <= MISRA_DEVIATIONS, findings
    assert "misra-c2012-19.2" in ids            # the addon ran
    for rule in ("misra-c2012-17.7", "misra-c2012-21.15", "misra-c2012-16.3",
                 "misra-c2012-13.5", "misra-c2012-10.3", "misra-c2012-10.4",
                 "misra-c2012-15.5", "misra-c2012-14.4"):
        assert rule not in ids


@pytest.mark.slow
def test_clang_analyzer_and_weverything_are_silent(schedule, uneven, tmp_path):
    cc = _need("clang")
    write_tables(tmp_path, [schedule, uneven], forms=["h", "c"])
    use = tmp_path / "use.c"
    use.write_text('#include "t0_/schedule.h"\nfloat use(float v);\nfloat use(float v)\n{\n'
                   "    return t0_k_dtheta_at(v) + t0_k_delta_d_at(v) + t0_k_theta_d_at(v);\n}\n",
                   encoding="utf-8")
    files = [str(use), *sources(tmp_path)]
    for src in files:
        proc = subprocess.run([cc, "--analyze", "-Xanalyzer", "-analyzer-output=text",
                               "-I", str(tmp_path), src, "-o", str(tmp_path / "a.plist")],
                              capture_output=True, text=True, cwd=tmp_path)
        assert proc.returncode == 0 and "warning" not in proc.stderr, proc.stderr
    for std in ("-std=c99", "-std=c11"):
        for src in files:
            proc = subprocess.run([cc, std, "-Weverything", "-Werror", "-I", str(tmp_path),
                                   "-c", src, "-o", str(tmp_path / "x.o")],
                                  capture_output=True, text=True)
            assert proc.returncode == 0, proc.stderr


def test_no_division_and_no_hosted_call_in_the_lookups(schedule):
    for text in (header_only(schedule), *calibration_pair(schedule)):
        code = re.sub(r"/\*.*?\*/", "", text, flags=re.S)
        code = re.sub(r'"(?:[^"\\]|\\.)*"', '""', code)
        code = re.sub(r"#include [<\"][^>\"]+[>\"]", "", code)
        assert "/" not in code, "a division per call"
        assert "memcpy" not in code and "string.h" not in code
