"""Packaging: every module of the source tree ships, and CI tests the installed copy.

``.ci/run`` installs the project non-editable and sets ``TILTGAIN_TEST_INSTALLED=1``; pytest
runs with ``--import-mode=importlib`` from the console script, so neither the repository root
nor ``tests/`` is on ``sys.path`` and ``import tiltgain`` finds the installed package. A wheel
that left a subpackage out would fail here (and in every test that imports it).
"""

from __future__ import annotations

import importlib
import os
import re
from pathlib import Path

import pytest

import tiltgain

ROOT = Path(__file__).resolve().parents[1]
SOURCE = ROOT / "tiltgain"


def test_every_source_module_is_in_the_imported_package():
    package = Path(tiltgain.__file__).resolve().parent
    modules = sorted(p.relative_to(SOURCE) for p in SOURCE.rglob("*.py"))
    assert len(modules) > 40
    for rel in modules:
        assert (package / rel).is_file(), f"{rel} is missing from {package}"
        name = ".".join(("tiltgain", *rel.with_suffix("").parts)).removesuffix(".__init__")
        if name == "tiltgain.__main__":
            continue
        module = importlib.import_module(name)
        assert Path(module.__file__).resolve() == package / rel


INSTALLED = "site-packages" in Path(tiltgain.__file__).resolve().parts


@pytest.mark.skipif(os.environ.get("TILTGAIN_TEST_INSTALLED") != "1" and not INSTALLED,
                    reason="tiltgain is imported from the source tree (an editable install, "
                           "as in a developer's .venv); the README's test command and .ci/run "
                           "install it non-editable, and there this test runs")
def test_ci_imports_the_installed_package_not_the_source_tree():
    imported = Path(tiltgain.__file__).resolve()
    assert "site-packages" in imported.parts, imported
    assert SOURCE.resolve() not in imported.parents, imported


def _readme_test_command() -> str:
    blocks = re.findall(r"```bash\n(.*?)\n```", (ROOT / "README.md").read_text(encoding="utf-8"),
                        flags=re.S)
    return blocks[1].strip()


def test_ci_runs_the_readme_test_command():
    """README's second set-up command is .ci/run's install line, then its test line."""
    lines = (ROOT / ".ci" / "run").read_text(encoding="utf-8").splitlines()
    install = lines[lines.index("# install:") + 1]
    test = lines[lines.index("# test:") + 1]
    assert _readme_test_command() == f"{install} && {test}"
