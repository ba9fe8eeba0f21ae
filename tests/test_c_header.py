"""The C outputs under a compile matrix: gcc, g++, clang, clang++ (those installed), C99 and
C++11, strict warnings, two translation units linked together, NaN and infinities at -O2 and
-O2 -ffast-math, and the interpolated values against GainTable.at."""

from __future__ import annotations

import math
import re
import shutil
import subprocess
from pathlib import Path

import numpy as np
import pytest

from tiltgain.config import Override
from tiltgain.design.between import table_as_written
from tiltgain.design.sweep import sweep
from tiltgain.io.formats.c_header import CAL_FILE_NAMES, calibration_pair, header_only
from tiltgain.io.formats.c_header import header_only as schedule_header
from tiltgain.io.inputs.vehicle_file import load_config
from tiltgain.units import kmh_to_ms

CLEVER = Path(__file__).resolve().parents[1] / "configs" / "clever.yaml"


WARNINGS = ["-Wall", "-Wextra", "-Werror", "-pedantic", "-Wconversion", "-Wdouble-promotion",
            "-Wshadow"]
COMPILERS = [("gcc", ["-std=c99"]), ("g++", ["-std=c++11", "-x", "c++"]),
             ("clang", ["-std=c99"]), ("clang++", ["-std=c++11", "-x", "c++"])]
OPTIMISATION = [["-O2"], ["-O2", "-ffast-math"]]

MAIN = r"""
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include "INCLUDE"
#include "INCLUDE"   /* the include guard must make this harmless */
float other_unit(float v);
int main(int argc, char **argv)
{
    int k;
    for (k = 1; k < argc; ++k) {
        float v;
        if (strcmp(argv[k], "bits-nan") == 0) {   /* a NaN made from bits, not by arithmetic */
            unsigned long raw = 0x7fc00001UL;
            unsigned int word = (unsigned int)raw;
            memcpy(&v, &word, sizeof v);
        } else {
            v = strtof(argv[k], NULL);
        }
        printf("%.9g %.9g %.9g %d %d %.9g\n", (double)tiltgain_k_dtheta_at(v),
               (double)tiltgain_k_delta_d_at(v), (double)tiltgain_k_theta_d_at(v),
               (int)tiltgain_status_at(v), tiltgain_speed_is_finite(v), (double)other_unit(v));
    }
    return TILTGAIN_N > 0 && sizeof(TILTGAIN_VERSION) > 1 && TILTGAIN_CONFIG_SHA256_U32 > 0UL
           ? 0 : 1;
}
"""

OTHER = r"""
#include "INCLUDE"
float other_unit(float v);
float other_unit(float v)
{
    return tiltgain_k_delta_d_at(v);
}
"""

SPEEDS = ["0", "-5", "5", "10", "12.5", "15", "29.99", "33.3", "60", "87.25", "119.9", "120",
          "200", "1e30", "nan", "-nan", "bits-nan", "inf", "-inf"]


def _available():
    return [(cc, flags) for cc, flags in COMPILERS if shutil.which(cc)]


def _build(tmp_path, files, cc, flags, opt, include):
    objects = []
    for name, text in files.items():
        (tmp_path / name).write_text(text.replace("INCLUDE", include), encoding="utf-8")
    for name in files:
        if not name.endswith(".c"):
            continue
        obj = tmp_path / (name + ".o")
        proc = subprocess.run([cc, *flags, *WARNINGS, *opt, "-c", name, "-o", str(obj)],
                              cwd=tmp_path, capture_output=True, text=True)
        assert proc.returncode == 0, f"{cc} {' '.join(opt)} {name}:\n{proc.stderr}"
        objects.append(str(obj))
    exe = tmp_path / "main"
    proc = subprocess.run([cc, *objects, "-o", str(exe)], cwd=tmp_path, capture_output=True,
                          text=True)
    assert proc.returncode == 0, proc.stderr
    out = subprocess.run([str(exe), *SPEEDS], capture_output=True, text=True, check=True)
    return np.array([[float(x) for x in line.split()] for line in out.stdout.splitlines()])


def _expected(schedule, nan_row=-1):
    """(k, d, t, status, finite) for every speed in SPEEDS, from GainTable.at [m/s]."""
    table = table_as_written(schedule.rows)
    codes = {"ok": 0, "held": 1, "least-rise": 2}
    status = [codes[r.status] for r in schedule.rows]
    kmh = [float(f"{r.speed_kmh:.6g}") for r in schedule.rows]
    out = []
    for text in SPEEDS:
        v = math.nan if text == "bits-nan" else float(text)
        finite = math.isfinite(v)
        if math.isnan(v):
            v = kmh[nan_row]
        v = min(max(v, -1e300), 1e300)
        g = table.at(float(kmh_to_ms(v)))
        i = int(np.searchsorted(kmh, v, side="left"))
        if v <= kmh[0]:
            st = status[0]
        elif v >= kmh[-1]:
            st = status[-1]
        elif kmh[i] == v:
            st = status[i]
        else:
            st = max(status[i - 1], status[i])
        out.append((g.K_dtheta, g.K_delta_d, g.K_theta_d, st, 1.0 if finite else 0.0))
    return np.array(out)


def _compare(got, expected):
    assert got.shape == (len(SPEEDS), 6)
    for i, speed in enumerate(SPEEDS):
        for j in range(3):
            assert got[i, j] == pytest.approx(expected[i, j], rel=2e-6, abs=1e-8), (speed, j)
        assert got[i, 3] == expected[i, 3], speed
        assert got[i, 4] == expected[i, 4], speed
        assert got[i, 5] == got[i, 1], speed        # the other translation unit agrees


@pytest.mark.slow
@pytest.mark.parametrize("opt", OPTIMISATION, ids=" ".join)
def test_header_only_compile_matrix(schedule, tmp_path, opt):
    compilers = _available()
    if not compilers:
        pytest.skip("no C compiler installed")
    header = schedule_header(schedule)
    expected = _expected(schedule)
    for cc, flags in compilers:
        work = tmp_path / cc
        work.mkdir()
        (work / "schedule.h").write_text(header, encoding="utf-8")
        got = _build(work, {"main.c": MAIN, "other.c": OTHER}, cc, flags, opt, "schedule.h")
        _compare(got, expected)


@pytest.mark.slow
@pytest.mark.parametrize("qualifier", ["", "volatile const"])
@pytest.mark.parametrize("opt", OPTIMISATION, ids=" ".join)
def test_calibration_pair_compile_matrix(schedule, tmp_path, opt, qualifier):
    compilers = _available()
    if not compilers:
        pytest.skip("no C compiler installed")
    header, source = calibration_pair(schedule)
    expected = _expected(schedule)
    defines = [f"-DTILTGAIN_CAL_QUALIFIER={qualifier}"] if qualifier else []
    for cc, flags in compilers:
        work = tmp_path / cc
        work.mkdir()
        (work / CAL_FILE_NAMES[0]).write_text(header, encoding="utf-8")
        got = _build(work, {"main.c": MAIN, "other.c": OTHER, CAL_FILE_NAMES[1]: source},
                     cc, [*flags, *defines], opt, CAL_FILE_NAMES[0])
        _compare(got, expected)


def test_nan_row_can_be_chosen_and_is_checked(schedule, tmp_path):
    cc = shutil.which("gcc")
    if cc is None:
        pytest.skip("gcc is not installed")
    (tmp_path / "schedule.h").write_text(schedule_header(schedule), encoding="utf-8")
    main = MAIN.replace('#include "INCLUDE"', '#define TILTGAIN_NAN_ROW 0\n#include "INCLUDE"', 1)
    got = _build(tmp_path, {"main.c": main, "other.c": OTHER.replace(
        '#include "INCLUDE"', '#define TILTGAIN_NAN_ROW 0\n#include "INCLUDE"')},
        cc, ["-std=c99"], ["-O2", "-ffast-math"], "schedule.h")
    _compare(got, _expected(schedule, nan_row=0))
    # The same default, written by the generator (tiltgain sweep --nan-row lowest).
    (tmp_path / "schedule.h").write_text(header_only(schedule, nan_row="lowest"),
                                         encoding="utf-8")
    got = _build(tmp_path, {"main.c": MAIN, "other.c": OTHER}, cc, ["-std=c99"],
                 ["-O2", "-ffast-math"], "schedule.h")
    _compare(got, _expected(schedule, nan_row=0))
    (tmp_path / "schedule.h").write_text(schedule_header(schedule), encoding="utf-8")
    (tmp_path / "bad.c").write_text('#define TILTGAIN_NAN_ROW 99\n#include "schedule.h"\n'
                                    "int bad;\n", encoding="utf-8")
    proc = subprocess.run([cc, "-std=c99", "-c", "bad.c"], cwd=tmp_path, capture_output=True,
                          text=True)
    assert proc.returncode != 0 and "TILTGAIN_NAN_ROW" in proc.stderr


def test_uneven_breakpoints_interpolate_like_python(tmp_path):
    """Refined or hand-picked speeds are not evenly spaced; the header handles them."""
    cc = shutil.which("gcc") or shutil.which("clang")
    if cc is None:
        pytest.skip("no C compiler installed")
    sched = sweep(load_config(CLEVER, [Override("sweep.speeds", "30, 35, 47.5, 80, 118")]))
    (tmp_path / "schedule.h").write_text(schedule_header(sched), encoding="utf-8")
    got = _build(tmp_path, {"main.c": MAIN, "other.c": OTHER}, cc, ["-std=c99"], ["-O2"],
                 "schedule.h")
    _compare(got, _expected(sched))
    # And at many speeds in between.
    table = table_as_written(sched.rows)
    speeds = np.linspace(25.0, 125.0, 401)
    exe = tmp_path / "main"
    out = subprocess.run([str(exe), *(f"{v:.6f}" for v in speeds)], capture_output=True,
                         text=True, check=True)
    values = np.array([[float(x) for x in line.split()] for line in out.stdout.splitlines()])
    for v, row in zip(speeds, values, strict=True):
        g = table.at(float(kmh_to_ms(float(np.float32(v)))))
        assert row[0] == pytest.approx(g.K_dtheta, rel=2e-6)
        assert row[1] == pytest.approx(g.K_delta_d, rel=2e-6)


def test_header_carries_status_version_and_digest(schedule):
    text = schedule_header(schedule)
    assert f'#define TILTGAIN_CONFIG_SHA256 "{schedule.config.digest()}"' in text
    assert '#define TILTGAIN_VERSION "' in text
    assert "tiltgain_status[TILTGAIN_N] = {1, 1, 0," in text     # 10 and 20 km/h held
    assert "#define TILTGAIN_STATUS_HELD 1" in text
    header, source = calibration_pair(schedule)
    for c_text in (text, source):
        code = re.sub(r"/\*.*?\*/", "", c_text, flags=re.S)
        assert "/" not in code.replace('#include "schedule_cal.h"', ""), "a division per call"
    assert "extern TILTGAIN_CAL_QUALIFIER float tiltgain_k_dtheta[TILTGAIN_N];" in header
    assert "TILTGAIN_CAL_QUALIFIER float tiltgain_k_dtheta[TILTGAIN_N] = {" in source
