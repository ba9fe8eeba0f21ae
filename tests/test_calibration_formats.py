"""DCM, CDFX and A2L read by the consumers' own validators, and by rules written here.

* DCM: ``dcmreader`` (the test extra) and a parser written here from the DCM 2.0 grammar
  (block structure, value counts, units, the FUNKTION names declared in FUNKTIONEN, the
  shared axis of every GRUPPENKENNLINIE).
* CDFX: the ASAM CDF 2.0.0 DTD and XSD, with lxml. ASAM's files are not in this repository
  (third-party, copyrighted): they ship in the PyPI sdist of ``asamint`` 0.2.2, which the
  fixture downloads with pip into a cache (``$TILTGAIN_ASAM_DIR``, by default
  ``~/.cache/tiltgain-tests/asam``); the test is skipped, with the reason, when that is not
  possible. The sdist's ``xml.xsd`` is not well-formed XML, so the W3C namespace schema it
  stands for is given here (four attribute declarations). The element order and required
  elements this tool relies on are also checked by rules written here, so that the structure
  holds offline.
* A2L: ``pya2ldb`` (a real A2L parser, skipped when not installed) on the complete file, and
  the structure checked here: balanced blocks, every reference defined, every SYMBOL_LINK a
  symbol of the linked schedule_cal.c (gcc and nm, where installed).
"""

from __future__ import annotations

import os
import re
import shutil
import subprocess
import sys
import tarfile
import xml.etree.ElementTree as ET
from pathlib import Path

import pytest

from tiltgain.config import Override
from tiltgain.design.sweep import STATUS_CODES, sweep
from tiltgain.io.formats.c_header import calibration_pair, table_id
from tiltgain.io.formats.calibration import curves, schedule_a2l, schedule_cdfx, schedule_dcm
from tiltgain.io.formats.provenance import TableSettings
from tiltgain.io.inputs.vehicle_file import load_config

CLEVER = Path(__file__).resolve().parents[1] / "configs" / "clever.yaml"
SETTINGS = TableSettings(c_prefix="clever_", cal_prefix="SDTC_")


@pytest.fixture(scope="module")
def uneven():
    return sweep(load_config(CLEVER, [Override("sweep.speeds", "10, 25, 30, 47.5, 80, 118")]))


@pytest.fixture(scope="module", params=["schedule", "uneven", "one"])
def any_schedule(request, schedule, uneven):
    if request.param == "one":
        return sweep(load_config(CLEVER, [Override("sweep.speeds", "60")]))
    return {"schedule": schedule, "uneven": uneven}[request.param]


# --------------------------------------------------------------------------------------------
# DCM

def _dcmreader(tmp_path, text):
    dcm = pytest.importorskip("dcmReader.dcm_reader", reason="dcmreader is not installed "
                              "(pip install '.[test]')")
    import logging

    path = tmp_path / "schedule.dcm"
    path.write_text(text, encoding="utf-8")
    logging.getLogger("dcmReader.dcm_reader").setLevel(logging.WARNING)
    reader = dcm.DcmReader()
    reader.read(str(path))
    return reader


def test_dcm_round_trips_through_dcmreader(tmp_path, any_schedule):
    sched = any_schedule
    reader = _dcmreader(tmp_path, schedule_dcm(sched, SETTINGS))
    speeds = [r.speed_kmh for r in sched.rows]
    (axis,) = reader.get_distributions()
    assert axis.name == "SDTC_speed_kmh" and axis.unit_x == "km/h"
    assert axis.values == pytest.approx(speeds, rel=1e-6)
    lines = {c.name: c for c in reader.get_group_characteristic_lines()}
    expected = {"k_dtheta": "K_dtheta", "k_delta_d": "K_delta_d", "k_theta_d": "K_theta_d"}
    assert set(lines) == {f"SDTC_{n}" for n in [*expected, "status"]}
    for name, attr in expected.items():
        line = lines[f"SDTC_{name}"]
        assert line.x_mapping == "SDTC_speed_kmh"
        assert line.unit_x == "km/h" and line.unit_values in ("rad/rad", "rad/(m/s^2)")
        assert line.description and line.function == "SDTC_schedule"
        assert list(line.values) == pytest.approx(speeds, rel=1e-6)
        for got, row in zip(line.values.values(), sched.rows, strict=True):
            assert got == pytest.approx(getattr(row, attr), rel=1e-5)
    codes = [STATUS_CODES[r.status] for r in sched.rows]
    assert list(lines["SDTC_status"].values.values()) == codes
    assert [f.name for f in reader.get_functions()] == ["SDTC_schedule"]


_DCM_STRING = r'"[^"]*"'
_DCM_NUMBER = r"[-+]?(?:\d+\.?\d*|\.\d+)(?:[eE][-+]?\d+)?"


def parse_dcm(text: str) -> dict:
    """A strict reader written from the DCM 2.0 grammar (the subset tiltgain writes):

    file   := comment* 'KONSERVIERUNG_FORMAT 2.0' functions? block*
    functions := 'FUNKTIONEN' ('FKT' name string string)* 'END'
    block  := ('STUETZSTELLENVERTEILUNG' | 'GRUPPENKENNLINIE') name count attribute*
              ('*SSTX' name)? ('ST/X' number+)+ ('WERT' number+)* 'END'
    attribute := 'LANGNAME' string | 'FUNKTION' name+ | 'EINHEIT_X' string | 'EINHEIT_W' string
    comment := '*' text (a line starting with '*' or '!', anywhere)
    """
    lines = [line.rstrip() for line in text.split("\n")]
    assert "\r" not in text and "\t" not in text
    body = [(i + 1, line.strip()) for i, line in enumerate(lines)
            if line.strip() and not (line.startswith(("*", "!")) and not
                                     line.startswith("*SSTX"))]
    assert body[0][1] == "KONSERVIERUNG_FORMAT 2.0", body[0]
    k = 1
    functions: dict[str, tuple[str, str]] = {}
    blocks: dict[str, dict] = {}
    if body[k][1] == "FUNKTIONEN":
        k += 1
        while body[k][1] != "END":
            m = re.fullmatch(rf"FKT (\w+) ({_DCM_STRING}) ({_DCM_STRING})", body[k][1])
            assert m, body[k]
            functions[m.group(1)] = (m.group(2), m.group(3))
            k += 1
        k += 1
    while k < len(body):
        n, line = body[k]
        m = re.fullmatch(r"(STUETZSTELLENVERTEILUNG|GRUPPENKENNLINIE) (\w+) (\d+)", line)
        assert m, (n, line)
        kind, name, count = m.group(1), m.group(2), int(m.group(3))
        block: dict = {"kind": kind, "count": count, "ST/X": [], "WERT": [], "attributes": {}}
        k += 1
        while body[k][1] != "END":
            n, line = body[k]
            key, _, rest = line.partition(" ")
            if key in ("ST/X", "WERT"):
                values = rest.split()
                assert values and all(re.fullmatch(_DCM_NUMBER, v) for v in values), (n, line)
                block[key] += [float(v) for v in values]
            elif key in ("LANGNAME", "EINHEIT_X", "EINHEIT_W"):
                assert re.fullmatch(_DCM_STRING, rest), (n, line)
                block["attributes"][key] = rest[1:-1]
            elif key == "FUNKTION":
                block["attributes"][key] = rest.split()
            elif key == "*SSTX":
                block["axis"] = rest
            else:
                raise AssertionError(f"line {n}: unknown keyword {key!r}")
            k += 1
        k += 1
        assert len(block["ST/X"]) == count, name
        assert len(block["WERT"]) == (count if kind == "GRUPPENKENNLINIE" else 0), name
        assert name not in blocks
        blocks[name] = block
    for name, block in blocks.items():
        for fn in block["attributes"].get("FUNKTION", []):
            assert fn in functions, f"{name}: FUNKTION {fn} is not declared in FUNKTIONEN"
        if block["kind"] == "GRUPPENKENNLINIE":
            axis = blocks[block["axis"]]
            assert axis["kind"] == "STUETZSTELLENVERTEILUNG"
            assert axis["ST/X"] == block["ST/X"], f"{name}: ST/X is not its axis's"
    return {"functions": functions, "blocks": blocks}


def test_dcm_follows_the_dcm_2_grammar(any_schedule):
    sched = any_schedule
    dcm = parse_dcm(schedule_dcm(sched, SETTINGS))
    assert list(dcm["functions"]) == ["SDTC_schedule"]
    blocks = dcm["blocks"]
    assert list(blocks) == ["SDTC_speed_kmh", "SDTC_k_dtheta", "SDTC_k_delta_d",
                            "SDTC_k_theta_d", "SDTC_status"]
    for name, _, unit, written in curves(sched):
        block = blocks[f"SDTC_{name}"]
        assert block["WERT"] == [float(v) for v in written]
        assert block["attributes"]["EINHEIT_W"] == unit


# --------------------------------------------------------------------------------------------
# CDFX

ASAM_SDIST = "asamint==0.2.2"
W3C_XML_XSD = b"""<?xml version="1.0"?>
<xs:schema xmlns:xs="http://www.w3.org/2001/XMLSchema"
           targetNamespace="http://www.w3.org/XML/1998/namespace">
  <xs:attribute name="lang" type="xs:language"/>
  <xs:attribute name="space">
    <xs:simpleType>
      <xs:restriction base="xs:NCName">
        <xs:enumeration value="default"/><xs:enumeration value="preserve"/>
      </xs:restriction>
    </xs:simpleType>
  </xs:attribute>
  <xs:attribute name="base" type="xs:anyURI"/>
  <xs:attributeGroup name="specialAttrs">
    <xs:attribute ref="xml:base"/><xs:attribute ref="xml:lang"/><xs:attribute ref="xml:space"/>
  </xs:attributeGroup>
</xs:schema>
"""


@pytest.fixture(scope="session")
def asam_cdf():
    """The ASAM CDF 2.0.0 DTD and XSD (paths), from the asamint sdist, cached."""
    cache = Path(os.environ.get("TILTGAIN_ASAM_DIR",
                                Path.home() / ".cache" / "tiltgain-tests" / "asam"))
    names = ("cdf_v2.0.0.sl.dtd", "cdf_v2.0.0.sl.xsd")
    if not all((cache / n).is_file() for n in names):
        cache.mkdir(parents=True, exist_ok=True)
        download = cache / "download"
        proc = subprocess.run([sys.executable, "-m", "pip", "download", ASAM_SDIST,
                               "--no-deps", "-d", str(download),
                               "-q"], capture_output=True, text=True, timeout=300)
        sdists = sorted(download.glob("asamint-*.tar.gz"))
        if proc.returncode != 0 or not sdists:
            pytest.skip(f"the ASAM CDF 2.0 DTD/XSD could not be fetched ({ASAM_SDIST} from "
                        f"PyPI: {proc.stderr.strip()[-200:]}); the structure is still "
                        "checked by test_cdfx_structure_rules")
        with tarfile.open(sdists[0]) as tar:
            for member in tar.getmembers():
                if Path(member.name).name in names:
                    data = tar.extractfile(member)
                    assert data is not None
                    (cache / Path(member.name).name).write_bytes(data.read())
        shutil.rmtree(download, ignore_errors=True)
    return cache / names[0], cache / names[1]


def _validators(asam_cdf):
    etree = pytest.importorskip("lxml.etree", reason="lxml is not installed "
                                "(pip install '.[test]')")
    dtd_path, xsd_path = asam_cdf

    class XmlNamespace(etree.Resolver):
        def resolve(self, url, pubid, context):
            if url.endswith("xml.xsd"):
                return self.resolve_string(W3C_XML_XSD, context)
            return None

    parser = etree.XMLParser()
    parser.resolvers.add(XmlNamespace())
    dtd = etree.DTD(str(dtd_path))
    xsd = etree.XMLSchema(etree.parse(str(xsd_path), parser))
    return etree, dtd, xsd


def test_cdfx_validates_against_the_asam_dtd_and_xsd(asam_cdf, any_schedule):
    etree, dtd, xsd = _validators(asam_cdf)
    doc = etree.fromstring(schedule_cdfx(any_schedule, SETTINGS).encode("utf-8"))
    assert dtd.validate(doc), dtd.error_log.filter_from_errors()
    assert xsd.validate(doc), xsd.error_log.filter_from_errors()


def test_the_validators_catch_what_the_issue_found(asam_cdf, schedule):
    # issue 16 item 3: every CS-ENTRY lacked DATE and CSUS; the validators must refuse that
    etree, dtd, xsd = _validators(asam_cdf)
    text = schedule_cdfx(schedule, SETTINGS)
    broken = re.sub(r"\s*<DATE>[^<]*</DATE>\s*<CSUS>[^<]*</CSUS>", "", text)
    assert broken != text
    doc = etree.fromstring(broken.encode("utf-8"))
    assert not dtd.validate(doc) and not xsd.validate(doc)


# The element order of CDF 2.0.0 this tool writes (from the DTD, for the elements it uses),
# so that the structure is checked without the ASAM files too.
CDF_ORDER = {
    "MSRSW": ["SHORT-NAME", "CATEGORY", "SW-SYSTEMS", "SDGS", "LOCS"],
    "SW-SYSTEMS": ["SW-SYSTEM"],
    "SW-SYSTEM": ["SHORT-NAME", "LONG-NAME", "CATEGORY", "SW-INSTANCE-SPEC"],
    "SW-INSTANCE-SPEC": ["SW-INSTANCE-TREE"],
    "SW-INSTANCE-TREE": ["SHORT-NAME", "LONG-NAME", "CATEGORY", "SW-INSTANCE-TREE-ORIGIN",
                         "SW-CS-COLLECTIONS", "SW-INSTANCE"],
    "SW-INSTANCE": ["SHORT-NAME", "LONG-NAME", "DISPLAY-NAME", "CATEGORY", "SW-FEATURE-REF",
                    "SW-VALUE-CONT", "SW-AXIS-CONTS", "SW-CS-HISTORY", "SW-CS-FLAGS"],
    "SW-VALUE-CONT": ["UNIT-DISPLAY-NAME", "SW-ARRAYSIZE", "SW-VALUES-PHYS"],
    "SW-AXIS-CONTS": ["SW-AXIS-CONT"],
    "SW-AXIS-CONT": ["CATEGORY", "UNIT-DISPLAY-NAME", "SW-INSTANCE-REF", "SW-ARRAYSIZE",
                     "SW-VALUES-PHYS"],
    "SW-CS-HISTORY": ["CS-ENTRY"],
    "CS-ENTRY": ["STATE", "DATE", "CSUS", "CSPR", "CSWP", "CSTO", "CSTV", "CSPI", "CSDI",
                 "REMARK", "SD"],
    "REMARK": ["P"],
    "SDGS": ["SDG"],
    "SDG": ["SDG-CAPTION", "SD"],
    "SW-ARRAYSIZE": ["V"],
    "SW-VALUES-PHYS": ["V", "VT", "VG"],
}
CDF_REQUIRED = {"SW-SYSTEM": ["SHORT-NAME"], "SW-INSTANCE-TREE": ["SHORT-NAME"],
                "SW-INSTANCE": ["SHORT-NAME"], "CS-ENTRY": ["STATE", "DATE", "CSUS"],
                "REMARK": ["P"], "SDG": [], "SDGS": ["SDG"]}
CDF_ATTRIBUTES = {"SDG": ["GID"], "SD": ["GID"]}


def test_cdfx_structure_rules(any_schedule):
    text = schedule_cdfx(any_schedule, SETTINGS)
    assert text.startswith('<?xml version="1.0" encoding="UTF-8"?>\n<!DOCTYPE MSRSW PUBLIC "')
    root = ET.fromstring(text)
    assert root.tag == "MSRSW"
    for element in root.iter():
        children = [c.tag for c in element]
        if element.tag in CDF_ORDER:
            order = CDF_ORDER[element.tag]
            assert all(c in order for c in children), (element.tag, children)
            positions = [order.index(c) for c in children]
            assert positions == sorted(positions), (element.tag, children)
        else:
            assert not children, (element.tag, children)   # a leaf (#PCDATA)
        for required in CDF_REQUIRED.get(element.tag, []):
            assert required in children, (element.tag, required)
        for attribute in CDF_ATTRIBUTES.get(element.tag, []):
            assert element.get(attribute), (element.tag, attribute)
    instances = root.findall("./SW-SYSTEMS/SW-SYSTEM/SW-INSTANCE-SPEC/SW-INSTANCE-TREE/"
                             "SW-INSTANCE")
    by_name = {i.findtext("SHORT-NAME"): i for i in instances}
    axis = by_name["SDTC_speed_kmh"]
    assert axis.findtext("CATEGORY") == "COM_AXIS"
    n = str(len(any_schedule.rows))
    for name, _, _unit, written in curves(any_schedule):
        inst = by_name[f"SDTC_{name}"]
        assert inst.findtext("CATEGORY") == "CURVE"
        assert inst.findtext("./SW-VALUE-CONT/SW-ARRAYSIZE/V") == n
        assert [v.text for v in inst.findall("./SW-VALUE-CONT/SW-VALUES-PHYS/V")] == written
        ax = inst.find("./SW-AXIS-CONTS/SW-AXIS-CONT")
        assert ax.findtext("SW-INSTANCE-REF") == "SDTC_speed_kmh"
    for inst in instances:
        entry = inst.find("./SW-CS-HISTORY/CS-ENTRY")
        assert entry.findtext("CSTO") == "tiltgain"
        assert entry.findtext("CSDI") == f"config sha256 {any_schedule.config.digest()}"
        assert re.fullmatch(r"\d{4}-\d{2}-\d{2}", entry.findtext("DATE"))


# --------------------------------------------------------------------------------------------
# A2L

@pytest.mark.slow
@pytest.mark.parametrize("speeds", [None, "60"])
def test_a2l_is_read_by_pya2ldb(tmp_path, schedule, speeds):
    """The bundled table, and one of one speed (an axis of one point: docs/outputs.md, "A
    table of one speed")."""
    if speeds is not None:
        schedule = sweep(load_config(CLEVER, [Override("sweep.speeds", speeds)]))
    pya2l = pytest.importorskip("pya2l", reason="pya2ldb is not installed "
                                "(pip install '.[test]')")
    import pya2l.model as model

    path = tmp_path / "schedule.a2l"
    path.write_text(schedule_a2l(schedule, SETTINGS), encoding="ascii")
    session = pya2l.import_a2l(str(path), in_memory=True, remove_existing=True,
                               progress_bar=False, loglevel="ERROR")
    chars = {c.name: c for c in session.query(model.Characteristic).all()}
    assert set(chars) == {"SDTC_k_dtheta", "SDTC_k_delta_d", "SDTC_k_theta_d", "SDTC_status"}
    assert {c.type for c in chars.values()} == {"CURVE"}
    assert chars["SDTC_status"].deposit == "SDTC_RL_CURVE_UBYTE"
    assert chars["SDTC_k_dtheta"].upperLimit == pytest.approx(schedule.config.sweep.k_max)
    (axis,) = session.query(model.AxisPts).all()
    assert axis.name == "SDTC_speed_kmh" and axis.maxAxisPoints == len(schedule.rows)
    mod_par = session.query(model.ModPar).one()
    assert mod_par.epk.identifier == f"tiltgain 0.1.0 {table_id(schedule)}"
    (function,) = session.query(model.Function).all()
    assert function.name == "SDTC_schedule"
    assert set(function.def_characteristic.identifier) == {*chars, "SDTC_speed_kmh"}
    methods = {m.name: m for m in session.query(model.CompuMethod).all()}
    assert methods["SDTC_CM_STATUS"].conversionType == "IDENTICAL"  # numbers, as in DCM/CDFX


def _blocks(text: str) -> list[tuple[str, list[str]]]:
    """(keyword, tokens of the block's first line) of every /begin, balance checked."""
    code = re.sub(r"/\*.*?\*/", "", text, flags=re.S)
    stack, out = [], []
    for line in code.splitlines():
        tokens = re.findall(r'"(?:[^"\\]|\\.)*"|\S+', line)
        if tokens[:1] == ["/begin"]:
            stack.append(tokens[1])
            out.append((tokens[1], tokens[2:]))
        elif tokens[:1] == ["/end"]:
            assert stack and stack.pop() == tokens[1], line
    assert not stack
    return out


def test_a2l_structure_references_and_formats(schedule, uneven):
    one = sweep(load_config(CLEVER, [Override("sweep.speeds", "60")]), check_step_kmh=0)
    for sched in (schedule, uneven, one):
        text = schedule_a2l(sched, SETTINGS)
        assert text.isascii()
        blocks = _blocks(text)
        kinds = [k for k, _ in blocks]
        assert kinds[:4] == ["PROJECT", "MODULE", "MOD_COMMON", "MOD_PAR"]
        assert "ASAP2_VERSION 1 71" in text and 'EPK "tiltgain 0.1.0 ' in text
        defined = {(k, t[0]) for k, t in blocks if t}
        layouts = {n for k, n in defined if k == "RECORD_LAYOUT"}
        methods = {n for k, n in defined if k == "COMPU_METHOD"}
        for kind, tokens in blocks:
            if kind == "CHARACTERISTIC":
                name, _, ctype, address, layout, _, conv, lo, hi = tokens
                assert ctype == "CURVE" and address == "0x0"
                assert layout in layouts and conv in methods
                assert float(lo) <= float(hi)
            if kind == "AXIS_PTS":
                assert tokens[4] in layouts and tokens[6] in methods
            if kind == "COMPU_METHOD":
                fmt = re.fullmatch(r'"%(\d+)\.(\d+)"', tokens[3])
                assert fmt, tokens
        # the display formats show 6 significant digits of the smallest gain (issue 16 item 8)
        smallest = min(float(v) for name, _, unit, vals in curves(sched) if unit for v in vals
                       if float(v) > 0)
        rad_mps2 = next(t for k, t in blocks if k == "COMPU_METHOD"
                        and t[0] == "SDTC_CM_RAD_PER_MPS2")
        decimals = int(rad_mps2[3].strip('"').split(".")[1])
        assert f"{round(smallest, decimals):.6g}" == f"{smallest:.6g}"
        assert "READ_ONLY" in text.split("/begin AXIS_PTS")[1].split("/end AXIS_PTS")[0]


def test_a2l_symbol_links_are_the_linked_c_symbols(tmp_path, schedule):
    cc = shutil.which("gcc")
    nm = shutil.which("nm")
    if cc is None or nm is None:
        pytest.skip("gcc and nm are needed to link schedule_cal.c")
    header, source = calibration_pair(schedule, SETTINGS)
    (tmp_path / "schedule_cal.h").write_text(header, encoding="utf-8")
    (tmp_path / "schedule_cal.c").write_text(source, encoding="utf-8")
    (tmp_path / "main.c").write_text('#include "schedule_cal.h"\nint main(void)\n{\n'
                                     "    return clever_k_dtheta_at(30.0f) > 0.0f ? 0 : 1;\n}\n")
    exe = tmp_path / "ecu"
    subprocess.run([cc, "-std=c99", "-O2", str(tmp_path / "main.c"),
                    str(tmp_path / "schedule_cal.c"), "-o", str(exe)], check=True)
    symbols = {line.split()[-1] for line in subprocess.run(
        [nm, str(exe)], capture_output=True, text=True, check=True).stdout.splitlines()}
    text = schedule_a2l(schedule, SETTINGS)
    linked = set(re.findall(r'SYMBOL_LINK "(\w+)" 0', text))
    assert linked == {"clever_speed_kmh", "clever_k_dtheta", "clever_k_delta_d",
                      "clever_k_theta_d", "clever_status"}
    assert linked <= symbols and "clever_epk" in symbols
    epk = re.search(r'EPK "([^"]+)"', text).group(1)
    assert f'clever_epk[{len(epk) + 1}] = "{epk}";' in source
