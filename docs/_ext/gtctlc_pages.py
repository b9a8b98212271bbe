"""Pages of the docs generated from the code, so that they cannot drift from it.

Written into ``docs/generated/`` when the build starts (Sphinx's ``builder-inited``),
each only when its text changed (so an unchanged page is not rebuilt):

* ``families.md`` from :data:`gtctlc.controllers.registry.FAMILIES` (type, role, module,
  gain keys with their units, what ``gtctlc tune`` may change, the law's module docstring);
* ``config.md`` from the schema's dataclasses (:mod:`gtctlc.config.schema`: every table,
  key, type and default, the description from the dataclass's ``Attributes:``);
* ``cli.md`` from :func:`gtctlc.cli.parser` (every sub-command's ``--help``);
* ``scenarios.md``, ``presets.md``, ``bench.md`` from the scenario registry, the shipped
  realism presets and the bench's criteria (:mod:`gtctlc_protocol_pages`).

The registry is read through :func:`family_gains` alone: where the registry learns more
per gain key (a default, a rule), that one function changes.

Also copies the notebooks (``notebooks/*.ipynb``, outside the source folder) into
``docs/generated/notebooks/`` and ships MathJax from the ``jupyter-server-mathjax``
package into the built site (:func:`copy_mathjax`): the HTML opens with no network.
"""

from __future__ import annotations

import argparse
import contextlib
import dataclasses
import inspect
import io
import os
import re
import shutil
import types
import typing
from pathlib import Path
from typing import Any

ROOT = Path(__file__).resolve().parents[2]
GENERATED = ROOT / "docs" / "generated"
#: MathJax 2's folders the site needs (its localisations and a11y add 2 MB, unused).
MATHJAX_PARTS = ("MathJax.js", "config", "extensions", "fonts", "jax", "LICENSE")
#: Fields of Config that are not config keys (the file read, a --duration override).
NOT_CONFIG_KEYS = ("source", "own_duration")


# ---------------------------------------------------------------------------- families
def family_gains(fam) -> list[dict[str, str]]:
    """One row per gain of a registry family, from its declarations (``Family.gains``):
    key, unit, tunable, default, and whether the family's rule derives it."""
    rows = []
    for g in fam.gains:
        derived = ("when asked (`= \"auto\"`)" if g.asked else
                   "yes" if g.auto and fam.has_rule else "no")
        rows.append({"key": g.key, "unit": g.unit, "tunable": "yes" if g.tunable else "no",
                     "default": "" if g.default is None else str(g.default),
                     "auto": derived})
    return rows


def families_page() -> str:
    """The controller families table, and one section per family."""
    from gtctlc.controllers.registry import FAMILIES

    lines = [
        "# Controller families (generated)",
        "",
        "Generated from {py:data}`gtctlc.controllers.registry.FAMILIES` when the docs are "
        "built: a family added to the registry appears here. Every gain a config does not "
        "give and its rule derives is automatic (see [Gains](../gains.md)). Each unit and "
        "default is the family's own declaration (its row's `Gain`s).",
        "",
        "| type | role | model at run time | class | gain keys [unit] | tunable by `gtctlc tune` |",
        "|---|---|---|---|---|---|",
    ]
    for fam in FAMILIES:
        gains = ", ".join(f"`{g['key']}` [{g['unit']}]" for g in family_gains(fam))
        lines.append(
            f"| {fam.type} | {fam.role or '—'} | {'M and N' if fam.uses_model else 'none'} "
            f"| {{py:class}}`~{fam.module}.{fam.class_name or fam.type}` | {gains} "
            f"| {', '.join(f'`{k}`' for k in fam.tunable)} |")
    for fam in FAMILIES:
        rule = f"`{fam.rule}`" if fam.rule else "none (a config gives every gain)"
        lines += ["", f"## {fam.type}", "",
                  f"Config: `type = \"{fam.type}\"` (any case). Class "
                  f"{{py:class}}`{fam.module}.{fam.class_name or fam.type}`, figure colour `{fam.color}`, "
                  f"role in the paper's comparison: {fam.role or 'none'}, automatic gain rule: "
                  f"{rule}.", "",
                  "| gain key | unit | tunable | default | automatic |", "|---|---|---|---|---|"]
        lines += [f"| `{g['key']}` | {g['unit']} | {g['tunable']} | "
                  f"{g['default'] or '—'} | {g['auto']} |" for g in family_gains(fam)]
        lines += ["", "The law, from its module's docstring:", "", "```{eval-rst}",
                  f".. automodule:: {fam.module}", "   :no-index:", "```"]
    return "\n".join(lines) + "\n"


# ----------------------------------------------------------------------------- config
def _attribute_docs(cls) -> dict[str, str]:
    """The ``Attributes:`` section of a Google-style class docstring, by name."""
    doc = inspect.cleandoc(cls.__doc__ or "")
    out: dict[str, str] = {}
    match = re.search(r"^Attributes:\n((?:[ \t]+.*\n?|\n)*)", doc, re.M)
    if not match:
        return out
    name = None
    for line in match.group(1).splitlines():
        head = re.match(r"^ {4}(\w+)(?: \([^)]*\))?:\s*(.*)$", line)
        if head:
            name = head.group(1)
            out[name] = head.group(2)
        elif name and line.strip():
            out[name] += " " + line.strip()
    return out


def _type_text(tp: Any) -> str:
    """A type hint as a config user reads it: ``float | list[float] | None``."""
    origin, args = typing.get_origin(tp), typing.get_args(tp)
    if origin in (typing.Union, types.UnionType):
        return " | ".join(_type_text(a) for a in args)
    if origin is not None:
        name = getattr(origin, "__name__", str(origin))
        inner = ", ".join("..." if a is Ellipsis else _type_text(a) for a in args)
        return f"{name}[{inner}]"
    if tp is type(None):
        return "None"
    return getattr(tp, "__name__", str(tp))


def _dataclass_in(tp: Any) -> Any:
    """The dataclass a hint holds (itself, or inside list[…], … | None), else None."""
    if dataclasses.is_dataclass(tp):
        return tp
    for arg in typing.get_args(tp):
        found = _dataclass_in(arg)
        if found is not None:
            return found
    return None


_ROLE = re.compile(r":(class|mod|func|meth|data|attr|exc|obj):`")


def _myst(text: str) -> str:
    """A docstring's reStructuredText roles as MyST roles (``:class:`X``` → {py:class})."""
    return _ROLE.sub(lambda m: "{py:" + m.group(1) + "}`", text)


def _default_text(f: dataclasses.Field) -> str:
    if f.default is not dataclasses.MISSING:
        value = f.default
    elif f.default_factory is not dataclasses.MISSING:  # type: ignore[misc]
        value = f.default_factory()  # type: ignore[misc]
        if dataclasses.is_dataclass(value):
            return "(table)"
    else:
        return "required"
    return f"`{value!r}`" if value is not None else "none"


def _cell(text: str) -> str:
    return text.replace("|", "\\|").replace("\n", " ")


def config_tables(cls, prefix: str) -> list[tuple[str, type, list[tuple[str, str, str, str]]]]:
    """(table name, dataclass, [(key, type, default, description)]) for a schema
    dataclass and every table nested in it, depth first."""
    from gtctlc.config.schema import config_fields

    hints = typing.get_type_hints(cls)
    docs = _attribute_docs(cls)
    fields = {f.name: f for f in dataclasses.fields(cls)}
    rows, nested = [], []
    for name in config_fields(cls):
        if name in NOT_CONFIG_KEYS:
            continue
        tp = hints[name]
        inner = _dataclass_in(tp)
        if inner is not None and inner is tp:
            nested += config_tables(tp, f"{prefix}.{name}" if prefix else name)
            continue
        if inner is not None and name != "controllers":  # a list of tables
            nested += config_tables(inner, f"[{prefix}.{name}]")
        rows.append((name, _type_text(tp), _default_text(fields[name]),
                     _myst(docs.get(name, ""))))
    return [(prefix or "top level", cls, rows), *nested]


def config_page() -> str:
    """Every table and key of a config, from the schema."""
    from gtctlc.config.references import KIND_KEYS
    from gtctlc.config.schema import Config

    lines = [
        "# Config reference (generated)",
        "",
        "Generated from the schema's dataclasses ({py:mod}`gtctlc.config.schema` and the "
        "tables it re-exports) when the docs are built. A config is a TOML file; an "
        "unknown key is an error with a did-you-mean. Per-joint values are a scalar "
        "(broadcast) or one value per joint. `gtctlc config show FILE` prints a config "
        "with every default resolved. Units are in the descriptions.",
    ]
    for table, cls, rows in config_tables(Config, ""):
        title = table if table == "top level" else f"[{table}]"
        lines += ["", f"## `{title}`" if table != "top level" else "## Top level", "",
                  f"From {{py:class}}`{cls.__module__}.{cls.__qualname__}`.", "",
                  "| key | type | default | description |", "|---|---|---|---|"]
        lines += [f"| `{k}` | `{_cell(t)}` | {_cell(d)} | {_cell(text)} |"
                  for k, t, d, text in rows]
        if table == "reference":
            lines += ["", "The keys each `kind` reads (besides `kind` and "
                      "`velocity_limit_factor`):", ""]
            lines += [f"- `{kind}`: " + ", ".join(f"`{k}`" for k in keys)
                      for kind, keys in KIND_KEYS.items()]
    lines += ["", "## `[controllers]`", "",
              "`order`: the controllers' run order (names); `gains = \"auto\"`: every gain "
              "a controller does not give is automatic (the default). Without a "
              "`[controllers]` table a config runs every registered family.", "",
              "## `[controllers.NAME]`", "",
              "One controller ({py:class}`gtctlc.config.schema.ControllerConfig`): `type` "
              "(its family, default NAME, any case), `gains = \"auto\"`, `expected_flags` "
              "(health flags it is expected to raise), and its family's gain keys, which "
              "[Controller families](families.md) lists with their units.", "",
              "## `[fuzzy.tau]`, `[fuzzy.alpha]`", "",
              "The fuzzy systems, as {py:meth}`gtctlc.fuzzy.MamdaniSystem.from_dict` reads "
              "them; absent ones are the paper's Table 1 (`tau`) and the default supervisor "
              "(`alpha`)."]
    return "\n".join(lines) + "\n"


# -------------------------------------------------------------------------------- CLI
def _sub_parsers(parser: argparse.ArgumentParser) -> dict[str, argparse.ArgumentParser]:
    for action in parser._actions:  # argparse's own way to reach its sub-parsers
        if isinstance(action, argparse._SubParsersAction):
            return dict(action.choices)
    return {}


def _commands(parser, path=()) -> list[tuple[tuple[str, ...], argparse.ArgumentParser]]:
    out = [(path, parser)]
    for name, sub in _sub_parsers(parser).items():
        out += _commands(sub, (*path, name))
    return out


def cli_page() -> str:
    """Every sub-command's ``--help``, as the command prints it (80 columns)."""
    from gtctlc.cli import parser

    old = os.environ.get("COLUMNS")
    os.environ["COLUMNS"] = "80"
    try:
        lines = ["# Command line (generated)", "",
                 "Each command's `--help`, generated from {py:func}`gtctlc.cli.parser` when "
                 "the docs are built. Bad input prints one line `gtctlc: error: …` and exits "
                 "with status 2."]
        for path, sub in _commands(parser()):
            buf = io.StringIO()
            with contextlib.redirect_stdout(buf):
                sub.print_help()
            lines += ["", f"## `{' '.join(('gtctlc', *path))}`", "", "```text",
                      buf.getvalue().rstrip(), "```"]
    finally:
        if old is None:
            os.environ.pop("COLUMNS", None)
        else:
            os.environ["COLUMNS"] = old
    return "\n".join(lines) + "\n"


# ------------------------------------------------------------------------ the build
def write_if_changed(path: Path, text: str) -> None:
    """Write text to path unless it already holds it (Sphinx then keeps its page)."""
    path.parent.mkdir(parents=True, exist_ok=True)
    if not path.exists() or path.read_text(encoding="utf-8") != text:
        path.write_text(text, encoding="utf-8")


def generate(app=None) -> None:
    """Write the generated pages and copy the notebooks."""
    write_if_changed(GENERATED / "families.md", families_page())
    write_if_changed(GENERATED / "config.md", config_page())
    write_if_changed(GENERATED / "cli.md", cli_page())
    from gtctlc_protocol_pages import bench_page, presets_page, scenarios_page

    write_if_changed(GENERATED / "scenarios.md", scenarios_page())
    write_if_changed(GENERATED / "presets.md", presets_page())
    write_if_changed(GENERATED / "bench.md", bench_page())
    for nb in sorted((ROOT / "notebooks").glob("*.ipynb")):
        write_if_changed(GENERATED / "notebooks" / nb.name, nb.read_text(encoding="utf-8"))


def mathjax_source() -> Path:
    """MathJax 2's files, shipped by the jupyter-server-mathjax package."""
    import jupyter_server_mathjax

    return Path(jupyter_server_mathjax.__file__).parent / "static"


def copy_mathjax(app, exception) -> None:
    """Copy MathJax into the built site's ``_static/mathjax`` (once per build folder)."""
    if exception is not None or app.builder.format != "html":
        return
    target = Path(app.outdir) / "_static" / "mathjax"
    source = mathjax_source()
    for part in MATHJAX_PARTS:
        src, dst = source / part, target / part
        if dst.exists():
            continue
        dst.parent.mkdir(parents=True, exist_ok=True)
        if src.is_dir():
            shutil.copytree(src, dst)
        else:
            shutil.copy2(src, dst)


def setup(app) -> dict[str, Any]:
    app.connect("builder-inited", generate)
    app.connect("build-finished", copy_mathjax)
    return {"parallel_read_safe": True, "parallel_write_safe": True}
