"""The documentation site builds with warnings as errors, offline, and says what the code says.

One build per module (``sphinx-build -W -b html`` into a temporary folder, the
notebooks not executed: ``GTCTLC_DOCS_EXECUTE=off``), as ``make docs`` runs it. Skipped,
saying so, where the ``docs`` extra is not installed (``make test`` installs it).
"""

from __future__ import annotations

import dataclasses
import importlib.util
import os
import pkgutil
import re
import subprocess
import sys
import tomllib
import typing
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
DOCS = ROOT / "docs"
NEEDED = ("sphinx", "myst_parser", "myst_nb", "furo", "jupyter_server_mathjax")
MISSING = [m for m in NEEDED if importlib.util.find_spec(m) is None]

pytestmark = [
    pytest.mark.skipif(bool(MISSING), reason=f"the docs extra is not installed (no "
                       f"{', '.join(MISSING)}): pip install -e '.[docs]'"),
    pytest.mark.no_cover,  # the build imports every module; the other tests measure them
]


@pytest.fixture(scope="module")
def site(tmp_path_factory) -> Path:
    """The built site (a fresh build: no doctree or output from an earlier one)."""
    out = tmp_path_factory.mktemp("docs")
    env = {**os.environ, "GTCTLC_DOCS_EXECUTE": "off", "MPLBACKEND": "Agg"}
    done = subprocess.run(
        [sys.executable, "-m", "sphinx", "-W", "--keep-going", "-q", "-b", "html",
         "-d", str(out / "doctrees"), str(DOCS), str(out / "html")],
        cwd=ROOT, env=env, capture_output=True, text=True, timeout=900)
    assert done.returncode == 0, done.stderr[-4000:]
    assert "WARNING" not in done.stderr and "ERROR" not in done.stderr, done.stderr[-4000:]
    return out / "html"


def _text(page: Path) -> str:
    """A page's text without tags (entities as the browser shows the few used here)."""
    html = page.read_text(encoding="utf-8")
    text = re.sub(r"<[^>]+>", "", html)
    return text.replace("&#8220;", "“").replace("&quot;", '"').replace("&amp;", "&")


def test_every_registry_family_is_on_the_families_page_with_its_gains(site):
    from gtctlc.controllers.registry import FAMILIES

    text = _text(site / "generated" / "families.html")
    for fam in FAMILIES:
        assert f"\n{fam.type}" in text, fam.type  # its own section heading
        for key in fam.gain_keys:
            # the unit as the row declares it, read here, not through the generator
            unit = next(g.unit for g in fam.gains if g.key == key)
            assert re.search(rf"\b{key}\s*\[{re.escape(unit)}\]", text), (fam.type, key, unit)
    ctlc = text[text.index("\nCTLC"):text.index("\nGTFSMC")]
    assert "input_scale [N·m]" in ctlc  # CTLC's fuzzy input is a torque


def _schema_keys(cls, prefix: str) -> set[str]:
    """Every config key of a schema dataclass as table.key, read from its dataclass
    fields and type hints here (not through the docs' generator)."""
    hints = typing.get_type_hints(cls)
    keys: set[str] = set()
    for f in dataclasses.fields(cls):
        if not f.metadata.get("config", True) or f.name in ("source", "own_duration"):
            continue
        tp = hints[f.name]
        if dataclasses.is_dataclass(tp):
            keys |= _schema_keys(tp, f"{prefix}{f.name}.")
        else:
            keys.add(f"{prefix}{f.name}")
    return keys


def _config_tables(page: Path) -> dict[str, set[str]]:
    """The config page's keys by table heading ('[robot]', 'Top level' …): the first
    cell of each row of the table under each heading."""
    html = page.read_text(encoding="utf-8")
    tables = {}
    for chunk in html.split("<h2>")[1:]:
        heading = re.sub(r"<[^>]+>", "", chunk[:chunk.index("</h2>")]).rstrip("¶")
        tables[heading] = set(re.findall(
            r'<tr class="row-\w+"><td><p><code[^>]*><span class="pre">([^<]+)</span>', chunk))
    return tables


def test_every_config_key_is_on_the_config_reference(site):
    from gtctlc.config.schema import Config

    tables = _config_tables(site / "generated" / "config.html")
    keys = _schema_keys(Config, "")
    assert len(keys) > 80
    for key in keys:
        table, _, name = key.rpartition(".")
        assert name in tables["Top level" if not table else f"[{table}]"], key


def _toml_keys(table: dict, prefix: str = "") -> set[str]:
    """A TOML document's keys as dotted paths (a table of values by joint, such as
    robot.locked, is one key)."""
    out = set()
    for k, v in table.items():
        if isinstance(v, dict) and k != "locked":
            out |= _toml_keys(v, f"{prefix}{k}.")
        else:
            out.add(f"{prefix}{k}")
    return out


def test_every_key_a_shipped_config_uses_is_documented(site):
    from gtctlc.controllers.registry import FAMILIES

    page = site / "generated" / "config.html"
    documented = set().union(*_config_tables(page).values())
    # and the keys its prose names ([controllers]' order and gains, a controller's type)
    documented |= set(re.findall(r'<span class="pre">([^<]+)</span>', page.read_text("utf-8")))
    families_page = _text(site / "generated" / "families.html")
    gain_keys = {k for fam in FAMILIES for k in fam.gain_keys}
    for path in sorted((ROOT / "gtctlc" / "config" / "shipped").glob("*.toml")):
        data = tomllib.loads(path.read_text(encoding="utf-8"))
        for key in _toml_keys(data):
            name = key.rpartition(".")[2]
            if key.startswith("controllers.") and name in gain_keys:
                assert name in families_page, (path.name, key)
            elif not key.startswith("fuzzy."):
                assert name in documented, (path.name, key)


def test_every_command_and_option_is_on_the_cli_page(site):
    import argparse

    from gtctlc.cli import COMMANDS, parser

    text = _text(site / "generated" / "cli.html")
    top = parser()
    subs = next(a for a in top._actions if isinstance(a, argparse._SubParsersAction))
    assert sorted(subs.choices) == sorted(COMMANDS)
    for name, sub in subs.choices.items():
        assert f"gtctlc {name}" in text, name
        for action in sub._actions:
            for option in action.option_strings:
                assert option in text, (name, option)


def test_the_site_needs_no_network(site):
    pages = sorted(site.rglob("*.html"))
    assert len(pages) > 100  # the pages and one per module
    remote = re.compile(r"""<(?:script|link|img|iframe)\b[^>]*\b(?:src|href)=["']"""
                        r"""(?:https?:)?//""", re.I)
    for page in pages:
        html = page.read_text(encoding="utf-8")
        assert not remote.search(html), (page, remote.search(html))
    mathjax = site / "_static" / "mathjax"
    assert (mathjax / "MathJax.js").is_file()
    assert (mathjax / "config" / "TeX-AMS-MML_HTMLorMML-full.js").is_file()
    assert any((mathjax / "fonts" / "HTML-CSS" / "STIX-Web" / "woff").glob("*.woff"))
    html = (site / "controllers.html").read_text(encoding="utf-8")
    assert 'src="_static/mathjax/MathJax.js?config=TeX-AMS-MML_HTMLorMML-full"' in html
    assert r"\begin{aligned}" in html  # the typeset laws reach MathJax as TeX


def test_the_notebooks_and_every_public_module_have_a_page(site):
    import gtctlc

    for nb in sorted((ROOT / "notebooks").glob("*.ipynb")):
        assert (site / "generated" / "notebooks" / f"{nb.stem}.html").is_file(), nb.name
    modules = ["gtctlc"] + [m.name for m in pkgutil.walk_packages(gtctlc.__path__, "gtctlc.")]
    public = [m for m in modules if not any(p.startswith("_") for p in m.split("."))]
    assert len(public) > 150
    for name in public:
        assert (site / "generated" / "api" / f"{name}.html").is_file(), name
    text = _text(site / "generated" / "api" / "gtctlc.controllers.ctc.html")
    assert "Computed-torque control" in text and "ctc_damping_for_overshoot" in text


def test_design_md_is_the_short_map_with_both_recipes(site):
    design = (ROOT / "DESIGN.md").read_text(encoding="utf-8")
    assert len(design.splitlines()) <= 200
    for heading in ("## Data flow", "## Recipe: add a controller family",
                    "## Recipe: add a scenario"):
        assert heading in design
    extend = _text(site / "recipes" / "extend.html")
    assert "Recipe: add a controller family" in extend and "Recipe: add a scenario" in extend
    # every docs page DESIGN.md points to exists
    for page in set(re.findall(r"`docs/([\w/-]+\.md)`", design)):
        assert (DOCS / page).is_file() or page.startswith("generated/"), page


def test_every_scenario_preset_and_bench_criterion_has_its_generated_page(site):
    """Issue 30: a page per scenario, the realism presets and the bench protocol, read
    here from the registries and the preset files themselves."""
    from gtctlc.bench.criteria import CRITERIA
    from gtctlc.config.realism import realism_presets
    from gtctlc.config.scenario_registry import registered_scenarios

    scenarios = _text(site / "generated" / "scenarios.html")
    for row in registered_scenarios():
        assert f"\n{row.name}" in scenarios and row.heading in scenarios, row.name
    presets = _text(site / "generated" / "presets.html")
    for name, path in realism_presets().items():
        data = tomllib.loads(path.read_text(encoding="utf-8"))
        assert f"\n{name}" in presets
        assert presets.count("\n" + data["assumptions"][0][:30]) >= 1, name
    bench = _text(site / "generated" / "bench.html")
    for c in CRITERIA:
        assert c.name in bench and c.title.split("'")[0] in bench, c.name  # smart quotes
