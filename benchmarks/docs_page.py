"""The docs' performance page's generated section: `make bench`'s results as a table.

``python -m benchmarks`` (a full run, or any run with ``--page``) rewrites the part of
``docs/performance.md`` between :data:`BEGIN` and :data:`END` from its results (the
dict it writes to ``benchmarks/results/latest.json``): when and where it ran (date,
CPU, Python, load average at the start and the end), the machine's floor (a Python
loop of one run's Pinocchio calls, from ``bench_control_step``; two pure-Python
processes against one after the other, from ``bench_sweep``), then one table row per
verdict that a benchmark's report prints (its measurement, the target it names, met
or missed), and every report in full. The hand-written text around it is kept as is.
"""

from __future__ import annotations

import re
from pathlib import Path

__all__ = ["BEGIN", "END", "PAGE", "render", "verdict_rows", "write_page"]

#: The page, and the markers around its generated section.
PAGE = Path(__file__).resolve().parent.parent / "docs" / "performance.md"
BEGIN = "<!-- make bench writes from here (benchmarks/docs_page.py); edits below are lost -->"
END = "<!-- make bench writes up to here -->"

#: A verdict as the reports print it (benchmarks.verdict and its like).
_VERDICT = re.compile(r"(?<!\w)(?:MISSED(?: by \d+(?:\.\d+)?×)?(?: \((?:wall|CPU)\))?|ok|met)"
                      r"(?![\w-])")
#: A target as the reports name it: "target ≤ 10 s", "target: import gtctlc ≤ 0.1 s",
#: "target ≥ 1.8× on 2 workers …", "verdicts (B=64 ≤ 0.7, own ≤ 1.5, B=1 ≤ today)", "≤ 1".
_TARGET = re.compile(r"target:?[^;:)≤≥]*[≤≥][^;:)]*|verdicts \([^)]*[≤≥][^)]*\)")
#: A bare comparison ("= 1.61× ≤ 2"): the target only on a line that names none of the above
#: (elsewhere "≥ 1.29 s" is a measurement's bound).
_BARE_TARGET = re.compile(r"(?:≤|≥) [\d.]+ ?×?(?: the floor| today)?")


def _target(line: str) -> str:
    """The target a line names: "target …" or "verdicts (…)", else a bare "≤ x"; ""."""
    found = _TARGET.search(line) or _BARE_TARGET.search(line)
    return found.group(0).strip() if found else ""


def _without(text: str, target: str) -> str:
    """``text`` without ``target``, its parentheses kept balanced: "(target)" goes whole,
    "(target; more)" keeps "(more)", "(more; target)" keeps "(more)"."""
    t = re.escape(target)
    text = re.sub(r"\(\s*" + t + r"\s*\)", "", text)
    text = re.sub(r"\(\s*" + t + r"\s*;\s*", "(", text)
    text = re.sub(r"\s*;\s*" + t + r"\s*\)", ")", text)
    return re.sub(r"[,;]?\s*" + t, "", text)


def _cell(text: str) -> str:
    """A table cell: one line, pipes escaped."""
    return " ".join(text.split()).replace("|", "\\|")


def verdict_rows(name: str, report: str) -> list[dict]:
    """One row per report line that prints a verdict: the measurement (the line without
    its verdicts), the target (named on the line, else on the last line above it that
    names one and prints no verdict: a heading), the verdicts; a report without any
    gives one row of its first line, verdict "—"."""
    lines = [ln for ln in report.splitlines() if ln.strip()]
    if not lines:
        return [{"benchmark": name, "measured": "(no report)", "target": "", "verdict": "—"}]
    rows, heading = [], ""
    for line in lines:
        verdicts, own = _VERDICT.findall(line), _target(line)
        if not verdicts:
            heading = own or heading
            continue
        measured = _VERDICT.sub("", line)
        if own:  # the line's own target goes to its column
            measured = _without(measured, own)
        measured = re.sub(r"\s*\(\s*[,;]?\s*\)", "", measured)  # a verdict's "(ok)" gone
        rows.append({"benchmark": name, "measured": re.sub(r"\s+([;,])", r"\1",
                                                           measured).strip(" ,;"),
                     "target": own or heading, "verdict": ", ".join(verdicts)})
    return rows or [{"benchmark": name, "measured": lines[0].strip(), "target": "",
                     "verdict": "—"}]


def _floor(results: dict) -> list[str]:
    """The machine's floor and 2-process ceiling, from the benchmarks that measure them."""
    by_name = {b.get("name"): b for b in results.get("benchmarks", [])}
    out = []
    step = by_name.get("control_step")
    floors = [r["floor_us"] for r in (step or {}).get("rows", []) if "floor_us" in r]
    if floors:
        out.append(f"- The floor, a Python loop of one run's Pinocchio calls (PUMA, 1 kHz "
                   f"RK4; `bench_control_step`): {min(floors):.2f}–{max(floors):.2f} µs per "
                   f"run-step over the {len(floors)} laws.")
    else:
        out.append("- The floor (`bench_control_step`): not measured in this run.")
    machine = (by_name.get("sweep") or {}).get("machine")
    if machine:
        out.append(f"- This machine's own 2-process ceiling, two copies of a pure-Python "
                   f"task on 2 processes against one after the other (`bench_sweep`): "
                   f"{machine['pure_python_speedup_median']:.2f}× (median; best "
                   f"{machine['pure_python_speedup_best']:.2f}×).")
    else:
        out.append("- The 2-process ceiling (`bench_sweep`): not measured in this run.")
    return out


def render(results: dict) -> str:
    """The generated section's text (without the markers), from a results dict."""
    load = results.get("load_start"), results.get("load_end")
    loads = ("load average (1 min) "
             + (f"{load[0]:.1f} at the start and {load[1]:.1f} at the end"
                if None not in load else "not recorded"))
    ran = ", ".join(b.get("name", "?") for b in results.get("benchmarks", [])) or "none"
    args = " ".join(results.get("args", []))
    command = f"`python -m benchmarks {args}`" if args else "`python -m benchmarks` (a full run)"
    parts = ["## The latest `make bench`", "",
             f"Run {results.get('started', results.get('time', '?'))} – "
             f"{results.get('finished', '?')} UTC, {command}; benchmarks: {ran}.", "",
             f"Machine: {results.get('cpu', '?')}, {results.get('cpus', '?')} CPUs, "
             f"{results.get('system', results.get('machine', '?'))}; Python "
             f"{results.get('python', '?')}; {loads}. Wall times and 2-worker speed-ups "
             "depend on that load; the CPU-time ratios much less.", "",
             *_floor(results), "",
             "| benchmark | measured | target | verdict |", "|---|---|---|---|"]
    for b in results.get("benchmarks", []):
        for r in verdict_rows(b.get("name", "?"), b.get("report", "")):
            parts.append(f"| {_cell(r['benchmark'])} | {_cell(r['measured'])} | "
                         f"{_cell(r['target'])} | {_cell(r['verdict'])} |")
    parts += ["", "Every report as printed:", ""]
    for b in results.get("benchmarks", []):
        parts += ["```text", b.get("report", "(no report)").rstrip("\n"), "```", ""]
    return "\n".join(parts).rstrip("\n") + "\n"


def write_page(results: dict, page: Path = PAGE) -> Path:
    """Replace the page's generated section (between :data:`BEGIN` and :data:`END`) by
    :func:`render` of ``results``; the rest of the page is kept byte for byte.

    Raises:
        ValueError: the page lacks the markers, or has them out of order.
    """
    text = page.read_text(encoding="utf-8")
    start, end = text.find(BEGIN), text.find(END)
    if start < 0 or end < start or text.count(BEGIN) != 1 or text.count(END) != 1:
        raise ValueError(f"{page}: expected one {BEGIN!r} line and then one {END!r} line "
                         "around the generated section")
    page.write_text(text[:start + len(BEGIN)] + "\n\n" + render(results) + "\n"
                    + text[end:], encoding="utf-8")
    return page
