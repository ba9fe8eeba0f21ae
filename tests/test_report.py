"""The design report (``tiltgain report``, ``sweep/compare --report``, ``check --report
FILE.html``): parsed back, its structure, every image decoding to the PNG in the folder, every
number the one in the JSON, nothing fetched from the network; rendered by a headless browser
where one is installed."""

from __future__ import annotations

import base64
import html
import io
import json
import shlex
import shutil
import subprocess
from html.parser import HTMLParser
from pathlib import Path

import pytest
from typer.testing import CliRunner

from tiltgain.cli.app import app

ROOT = Path(__file__).resolve().parents[1]
CLEVER = ROOT / "configs" / "clever.yaml"
TYRES = ROOT / "configs" / "variants" / "rear-tyres.yaml"
SPEEDS = "15,20,30,60"
PNG = b"\x89PNG\r\n\x1a\n"


def cli(*args):
    return CliRunner().invoke(app, [str(a) for a in args])


class Parsed(HTMLParser):
    """The parts of a report page the tests look at: tables (data-key of each heading, the
    data-value and text of each cell), images, sections, scripts and every URL."""

    def __init__(self, text: str):
        super().__init__(convert_charrefs=True)
        self.tables: dict[str, dict] = {}
        self.images: list[dict[str, str]] = []
        self.sections: list[str] = []
        self.scripts: list[dict[str, str]] = []
        self.urls: list[str] = []
        self.meta: list[dict[str, str]] = []
        self.tags: list[str] = []
        self._table: dict | None = None
        self._cell: dict | None = None
        self._row: list | None = None
        self._in_head = False
        self.feed(text)
        self.close()

    def handle_starttag(self, tag, attrs):
        a = {k: v or "" for k, v in attrs}
        self.tags.append(tag)
        for key in ("src", "href", "action", "data", "poster"):
            if key in a:
                self.urls.append(a[key])
        if tag == "section":
            self.sections.append(a.get("id", "").removeprefix("section-"))
        elif tag == "table":
            self._table = {"keys": [], "rows": [], "numeric": []}
            self.tables[a.get("id", "")] = self._table
        elif tag == "th" and self._table is not None:
            self._table["keys"].append(a.get("data-key"))
            self._table["numeric"].append("num" in a.get("class", "").split())
        elif tag == "tr" and self._table is not None:
            self._row = []
        elif tag == "td" and self._row is not None:
            self._cell = {"value": a.get("data-value"), "text": ""}
        elif tag == "img":
            self.images.append(a)
        elif tag == "script":
            self.scripts.append(a)
        elif tag == "meta":
            self.meta.append(a)

    def handle_endtag(self, tag):
        if tag == "td" and self._cell is not None and self._row is not None:
            self._row.append(self._cell)
            self._cell = None
        elif tag == "tr" and self._row is not None and self._table is not None:
            if self._row:
                self._table["rows"].append(self._row)
            self._row = None
        elif tag == "table":
            self._table = None

    def handle_data(self, data):
        if self._cell is not None:
            self._cell["text"] += data


def _png_from(img: dict[str, str]) -> bytes:
    src = img["src"]
    assert src.startswith("data:image/png;base64,")
    return base64.b64decode(src.split(",", 1)[1], validate=True)


def _decodes(data: bytes) -> tuple[int, ...]:
    """The PNG read by matplotlib (and by PIL where installed): its array shape."""
    import matplotlib.image as mpimg

    assert data[:8] == PNG
    shape = mpimg.imread(io.BytesIO(data), format="png").shape
    assert len(shape) == 3 and shape[0] > 100 and shape[1] > 100
    try:
        from PIL import Image
    except ImportError:
        return tuple(shape)
    with Image.open(io.BytesIO(data)) as im:
        im.verify()
    return tuple(shape)


def _self_contained(page: Parsed, text: str) -> None:
    assert all(u.startswith(("data:", "#")) for u in page.urls), page.urls
    assert "link" not in page.tags and "iframe" not in page.tags
    assert all("src" not in s for s in page.scripts)
    csp = [m for m in page.meta if m.get("http-equiv") == "Content-Security-Policy"]
    assert csp and "default-src 'none'" in csp[0]["content"]
    assert "http://" not in text and "https://" not in text


def _table_equals_json(table: dict, records: list[dict]) -> int:
    """Every cell with a number holds exactly the record's value, and shows it; returns how
    many numbers were compared."""
    assert len(table["rows"]) == len(records)
    n = 0
    for row, record in zip(table["rows"], records, strict=True):
        for key, numeric, cell in zip(table["keys"], table["numeric"], row, strict=True):
            value = record.get(key)
            if isinstance(value, (int, float)) and not isinstance(value, bool):
                assert numeric, key
                assert cell["value"] is not None, key
                assert float(cell["value"]) == value, (key, cell, value)
                assert float(cell["text"]) == value, (key, cell, value)  # shown as in the JSON
                n += 1
            elif value is not None:
                assert cell["text"] == str(value), (key, cell, value)
    return n


@pytest.fixture(scope="module")
def swept(tmp_path_factory):
    out = tmp_path_factory.mktemp("report") / "sweep"
    result = cli("sweep", CLEVER, "--speeds", SPEEDS, "--out", out, "--report")
    assert result.exit_code == 0, result.output
    return out


@pytest.mark.slow
def test_sweep_report_structure_images_and_numbers(swept):
    text = (swept / "report.html").read_text(encoding="utf-8")
    page = Parsed(text)
    _self_contained(page, text)
    for section in ("schedule", "boundary", "between", "load-transfer", "bode", "parameters",
                    "provenance"):
        assert section in page.sections
    doc = json.loads((swept / "schedule.json").read_text(encoding="utf-8"))
    rows = doc["rows"]
    # every number of the schedule, the load transfer and the failing stretches is the JSON's
    assert _table_equals_json(page.tables["schedule"], rows) >= 8 * len(rows)
    assert _table_equals_json(page.tables["load-transfer"], rows) >= 6 * len(rows)
    stretches = doc["between_breakpoints"]["failing_stretches"]
    assert stretches   # the bundled vehicle fails below V*
    assert _table_equals_json(page.tables["failing-stretches"], stretches) == 4 * len(stretches)
    # the status of every row, as a class the page styles
    statuses = [r[page.tables["schedule"]["keys"].index("status")]["text"]
                for r in page.tables["schedule"]["rows"]]
    assert statuses == [r["status"] for r in rows]
    # every image decodes, and is the PNG of the folder it names
    names = sorted(p.name for p in swept.glob("*.png"))
    assert sorted(img["data-name"] for img in page.images) == names
    for img in page.images:
        data = _png_from(img)
        assert data == (swept / img["data-name"]).read_bytes()
        _decodes(data)
    # provenance: the digests and the settings, as recorded
    prov = {r[0]["text"]: r[1]["text"] for r in page.tables["provenance"]["rows"]}
    assert doc["config_sha256"] in " ".join(prov.values())
    assert doc["settings"] in " ".join(prov.values())
    assert f"{doc['tool']} {doc['version']}" in prov.values()
    # V*: the sweep's own statement of it
    assert "V* = " in text and "feasibility boundary" in text


def test_sweep_report_markdown_is_the_page_without_images(swept):
    md = (swept / "report.md").read_text(encoding="utf-8")
    doc = json.loads((swept / "schedule.json").read_text(encoding="utf-8"))
    assert md.startswith(f"### tiltgain sweep: {doc['vehicle']}\n")
    assert "data:image" not in md and "<" not in md.replace("<=", "")
    for r in doc["rows"]:
        assert f"| {r['speed_kmh']:g} | {r['K_dtheta']:g} |" in md
    assert "| from [km/h] | to [km/h] |" in md


def test_report_command_gives_the_same_files_as_sweep_report(swept, tmp_path):
    html, md = tmp_path / "r.html", tmp_path / "r.md"
    result = cli("report", swept, "--html", html, "--markdown", md)
    assert result.exit_code == 0, result.output
    assert html.read_bytes() == (swept / "report.html").read_bytes()
    assert md.read_bytes() == (swept / "report.md").read_bytes()
    printed = cli("report", swept, "--html", tmp_path / "s.html", "--markdown", "-", "-q")
    assert printed.exit_code == 0
    assert printed.stdout == md.read_text(encoding="utf-8")


def test_sweep_report_without_json_or_plots(tmp_path):
    """--format csv --no-plots: the report still has the schedule (from the JSON text the
    sweep gives it) and says there are no Bode plots."""
    out = tmp_path / "csv"
    result = cli("sweep", CLEVER, "--speeds", SPEEDS, "--format", "csv", "--no-plots",
                 "--out", out, "--report")
    assert result.exit_code == 0, result.output
    assert sorted(p.name for p in out.iterdir() if p.name != ".tiltgain-manifest.json") == [
        "report.html", "report.md", "schedule.csv", "schedule.meta.json"]
    page = Parsed((out / "report.html").read_text(encoding="utf-8"))
    assert not page.images
    assert len(page.tables["schedule"]["rows"]) == len(SPEEDS.split(","))
    assert "No Bode plots" in (out / "report.md").read_text(encoding="utf-8")


def test_report_of_a_folder_that_is_not_one(tmp_path):
    result = cli("report", tmp_path)
    assert result.exit_code == 2
    assert result.output.count("\n") == 1 and "holds neither schedule.json" in result.output
    (tmp_path / "schedule.json").write_text('{"tool": "other"}', encoding="utf-8")
    result = cli("report", tmp_path)
    assert result.exit_code == 2 and "not a document tiltgain wrote" in result.output
    for constant in ("NaN", "Infinity", "-Infinity"):   # Python's json reads them
        (tmp_path / "schedule.json").write_text(
            '{"tool": "tiltgain", "rows": [{"K_dtheta": ' + constant + '}]}', encoding="utf-8")
        result = cli("report", tmp_path)
        assert result.exit_code == 2, result.output
        assert result.output.count("\n") == 1 and "schedule.json:1:" in result.output


def test_report_refuses_a_damaged_document_naming_it(tmp_path):
    """The documents of a folder are read by the strict reader ``check --against`` uses
    (io.formats.table_values.load_json) and the schedule's values must be of their types: an
    edit is exit 2, one line naming schedule.json (and the line and column of a number),
    never an internal error nor garbage in the report."""
    good = tmp_path / "good"
    result = cli("sweep", CLEVER, "--speeds", "50,60", "--no-plots", "-q", "--out", good)
    assert result.exit_code == 0, result.output
    text = (good / "schedule.json").read_text(encoding="utf-8")
    start = text.index('"K_dtheta": ', text.index('"rows"'))
    end = text.index(",", start)
    line = text.count("\n", 0, start) + 1
    for name, value, says in (("inf", "1e999", f"schedule.json:{line}:"),
                              ("big", "7" * 5000, f"schedule.json:{line}:"),
                              ("deep", "[" * 100000 + "]" * 100000, "schedule.json: not valid"),
                              ("text", '"x"', "K_dtheta is \"x\", not a number"),
                              ("list", "[1]", "K_dtheta is [1], not a number"),
                              ("bool", "true", "K_dtheta is true, not a number"),
                              ("null", "null", "K_dtheta is null, not a number")):
        folder = tmp_path / name
        shutil.copytree(good, folder)
        (folder / "schedule.json").write_text(text[:start] + '"K_dtheta": ' + value
                                              + text[end:], encoding="utf-8")
        result = cli("report", folder)
        assert result.exit_code == 2, (name, result.output[-500:])
        assert result.output.count("\n") == 1 and "internal error" not in result.output
        assert str(folder / "schedule.json") in result.output and says in result.output, \
            (name, result.output)
        assert not (folder / "report.md").exists()


@pytest.mark.slow
def test_compare_report_every_file_with_its_settings(tmp_path):
    """A variant swept with another criterion: the page gives each file's settings (not only
    the base's), every number of the gain table is compare.json's, and 'worst' is on the
    load-transfer table only."""
    variant = tmp_path / "monotone-tyres.yaml"
    variant.write_text(f"extends: {TYRES}\nname: rear tyres, monotone\nsweep:\n"
                       "  criterion: monotone\n", encoding="utf-8")
    out = tmp_path / "cmp"
    result = cli("compare", CLEVER, TYRES, variant, "--speeds", "20,30,60", "--out", out,
                 "--report", "--actuator", "first-order")
    assert result.exit_code == 0, result.output
    doc = json.loads((out / "compare.json").read_text(encoding="utf-8"))
    assert [f["sweep"]["criterion"] for f in doc["files"]] == ["no-rise", "no-rise",
                                                               "monotone"]
    text = (out / "report.html").read_text(encoding="utf-8")
    page = Parsed(text)
    _self_contained(page, text)
    files = page.tables["files"]
    settings = [r[files["keys"].index("sweep")]["text"] for r in files["rows"]]
    assert settings[0].startswith("no-rise criterion") and settings[1] == "as the base"
    assert settings[2].startswith("monotone criterion")
    labels = [f["label"] for f in doc["files"]]
    gain = page.tables["gain"]
    assert "worst" not in gain["keys"] and "worst" in page.tables["load-transfer"]["keys"]
    for row, speed in zip(gain["rows"], doc["speeds"], strict=True):
        assert float(row[0]["value"]) == speed["speed_kmh"]
        for label, cell in zip(labels, row[1:], strict=True):
            assert float(cell["value"]) == speed["files"][label]["K_dtheta"]
    for img in page.images:
        assert _png_from(img) == (out / img["data-name"]).read_bytes()
        _decodes(_png_from(img))
    assert len(page.images) == 2
    md = (out / "compare.md").read_text(encoding="utf-8")
    assert "different settings" in md and "Sweep: " not in md
    assert "| worst |" not in md.split("#### Steering gain")[1].split("####")[0]


@pytest.mark.slow
def test_check_report_html_and_the_update_command(tmp_path):
    """A vehicle-file change: the first lines say what changed and give the command that
    updates; the HTML page lists the changed values per speed as the committed and new
    tables hold them; running the command given makes the check pass."""
    tables = tmp_path / "tables"
    shutil.copytree(ROOT / "tables" / "clever", tables)
    edited = tmp_path / "clever.yaml"
    edited.write_text(CLEVER.read_text(encoding="utf-8").replace("m: 408 kg", "m: 409 kg"),
                      encoding="utf-8")
    assert edited.read_text(encoding="utf-8") != CLEVER.read_text(encoding="utf-8")
    report = tmp_path / "check.html"
    result = cli("check", edited, "--against", tables, "--report", report)
    assert result.exit_code == 1
    lines = result.stdout.splitlines()
    assert "stale: the vehicle file changed" in lines[0]
    assert "values changed at 12 speeds" in lines[1]
    update = lines[2].split("update the committed tables with: ", 1)[1]
    assert lines[3] == "details:"
    text = report.read_text(encoding="utf-8")
    page = Parsed(text)
    _self_contained(page, text)
    assert "changed" in page.tables and not page.images
    committed = {r.split(",")[0]: r.split(",") for r in
                 (ROOT / "tables" / "clever" / "schedule.csv").read_text().splitlines()[1:]}
    header = (ROOT / "tables" / "clever" / "schedule.csv").read_text().splitlines()[0].split(",")
    for row in page.tables["changed"]["rows"]:
        speed, column, old = row[0]["text"], row[1]["text"], row[2]["value"]
        assert float(old) == float(committed[speed][header.index(column)])
    argv = shlex.split(update)
    assert argv[:2] == ["tiltgain", "check"] and argv[-1] == "--update"
    assert cli(*argv[1:]).exit_code == 0
    assert cli("check", edited, "--against", tables).exit_code == 0


def _browser() -> str | None:
    for name in ("chromium", "chromium-browser", "google-chrome", "chrome"):
        path = shutil.which(name)
        if path:
            return path
    return None


@pytest.mark.slow
def test_renders_in_a_headless_browser_without_console_errors(swept, tmp_path):
    browser = _browser()
    if browser is None:
        reason = ("no headless browser installed (apt-get install chromium gives one); the "
                  "page was checked by parsing only")
        print(f"SKIP: {reason}")
        pytest.skip(reason)
    page = swept / "report.html"
    run = subprocess.run([browser, "--headless", "--no-sandbox", "--disable-gpu",
                          "--enable-logging=stderr", "--v=0", f"--user-data-dir={tmp_path}",
                          "--virtual-time-budget=5000", "--dump-dom", page.as_uri()],
                         capture_output=True, text=True, timeout=120)
    assert run.returncode == 0, run.stderr[-2000:]
    console = [line for line in run.stderr.splitlines() if "CONSOLE" in line
               or "Uncaught" in line]
    assert not console, console
    # the sorting script ran: it makes every heading focusable
    dom = Parsed(run.stdout)
    assert "schedule" in dom.tables
    assert run.stdout.count('tabindex="0"') >= len(dom.tables["schedule"]["keys"])


@pytest.mark.slow
def test_study_report_summary_is_the_json(tmp_path):
    study = tmp_path / "study.yaml"
    study.write_text(f"name: small\nvehicle: {CLEVER}\nmethod: sobol\nsamples: 16\nseed: 7\n"
                     "parameters:\n  lateral.sigma_f: {uniform: [0.1 m, 0.25 m]}\n"
                     "  hydraulics.K_xv: {normal: [0.8 1/rad, 0.05 1/rad]}\n",
                     encoding="utf-8")
    out = tmp_path / "st"
    result = cli("study", study, "--out", out, "--jobs", "1", "--report", "-q")
    assert result.exit_code == 0, result.output
    doc = json.loads((out / "study.json").read_text(encoding="utf-8"))
    text = (out / "report.html").read_text(encoding="utf-8")
    page = Parsed(text)
    _self_contained(page, text)
    speeds = doc["statistics"]["speeds"]
    records = [{"speed_kmh": v, **speeds[k]}
               for k, v in zip(speeds, doc["speeds_kmh"], strict=True)]
    assert _table_equals_json(page.tables["study"], records) == 7 * len(records)
    assert [img["data-name"] for img in page.images] == ["study.png"]
    assert _png_from(page.images[0]) == (out / "study.png").read_bytes()
    _decodes(_png_from(page.images[0]))
    assert doc["study_sha256"] in text
    again = cli("report", out, "--html", tmp_path / "r.html", "--markdown", tmp_path / "r.md")
    assert again.exit_code == 0
    assert (tmp_path / "r.html").read_bytes() == (out / "report.html").read_bytes()


def test_the_feasibility_boundary_of_schedule_json_is_shown_exactly(swept):
    """schedule.json's ``feasibility_boundary`` (V*, K*, its state and its text) reaches the
    page's boundary section exactly."""
    from tiltgain.io.reports.design_report import sweep_page
    from tiltgain.io.reports.page import page_html

    doc = json.loads((swept / "schedule.json").read_text(encoding="utf-8"))
    fb = doc["feasibility_boundary"]
    assert fb["state"] == "found"
    text = page_html(sweep_page(doc))
    page = Parsed(text)
    shown = {r[0]["text"]: r[1] for r in page.tables["boundary"]["rows"]}
    assert float(shown["feasible_from_kmh"]["value"]) == fb["feasible_from_kmh"]
    assert float(shown["feasible_from_K_dtheta"]["value"]) == fb["feasible_from_K_dtheta"]
    assert shown["state"]["text"] == "found"
    assert html.escape(fb["text"], quote=False) in text


