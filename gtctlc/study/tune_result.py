"""A tuning's result: the tuned gains, the before/after costs, and its files.

:meth:`TuneResult.write` (``gtctlc tune --out DIR``) writes ``tuned.toml`` (the
``[controllers.NAME]`` snippet), ``config_tuned.toml`` (the whole config with it merged,
which ``gtctlc run`` accepts), ``tune.md`` and ``tune.csv`` (the before/after table),
``tune.json``, ``tune_convergence.png`` (the best cost per generation) and
``report.html`` (all of it on one page). In Jupyter a TuneResult shows its table.
"""

from __future__ import annotations

import dataclasses
import json
import math
from dataclasses import dataclass, field
from pathlib import Path
from typing import TYPE_CHECKING, Any

from gtctlc.controllers.registry import family

if TYPE_CHECKING:
    from gtctlc.config import Config
    from gtctlc.study.tune import TuneSpec
    from gtctlc.study.tune_cost import CostBreakdown

__all__ = ["TUNED_BY", "TuneResult", "tuned_config_problem"]

#: The words in the first line of every config file ``gtctlc tune`` writes.
TUNED_BY = "tuned by `gtctlc tune`"


@dataclass
class TuneResult:
    """The outcome of :func:`gtctlc.study.tune.tune`.

    Attributes:
        config: The original config (full horizon).
        spec: What was tuned.
        ctype: The controller's family.
        start: Starting gains of the tuned keys, per joint.
        tuned: Tuned gains (6 significant digits), per joint; = start if not improved.
        before: Cost of the starting gains.
        after: Cost of the tuned gains.
        improved: The tuned gains beat the starting ones.
        factor_bounds: (key, joint or None, low, high) per dimension [factor].
        nfev: Cost evaluations.
        nit: DE generations.
        message: DE's message.
        history: Best J after each generation.
        seconds: Wall time [s].
        backend: Executor name × workers.
        interrupted: SIGINT/SIGTERM stopped the search: ``tuned`` are the best gains
            evaluated so far (not rounded, not re-evaluated: ``after`` holds only their
            J, its parts NaN and ``diverged`` −1).
    """

    config: Config
    spec: TuneSpec
    ctype: str
    start: dict[str, list[float]]
    tuned: dict[str, list[float]]
    before: CostBreakdown
    after: CostBreakdown
    improved: bool
    factor_bounds: list[tuple[str, int | None, float, float]]
    nfev: int = 0
    nit: int = 0
    message: str = ""
    history: list[float] = field(default_factory=list)
    seconds: float = 0.0
    backend: str = "serial×1"
    interrupted: bool = False

    def entry(self) -> dict[str, Any]:
        """The ``[controllers.NAME]`` table: type, the config's other gains, the tuned ones."""
        cc = self.config.controller(self.spec.controller)
        out: dict[str, Any] = {"type": cc.type, **cc.gains}
        for key, vals in self.tuned.items():
            out[key] = vals[0] if all(v == vals[0] for v in vals) else list(vals)
        return out

    def snippet(self) -> str:
        """The tuned gains as a TOML snippet to merge into the config."""
        import tomli_w

        name = self.spec.controller
        head = (f"# gtctlc tune {self.config.name} --controller {name}: cost "
                f"{self.before.J:.6g} -> {self.after.J:.6g} over {self.before.plants} "
                f"plant(s), horizon {self.horizon_s:g} s\n")
        if self.interrupted:
            head += ("# INTERRUPTED: the best gains evaluated before the interrupt, after "
                     f"{self.nfev} evaluations\n")
        return head + tomli_w.dumps({"controllers": {name: self.entry()}})

    def merged_config(self) -> dict:
        """The full config (its own horizon) with the tuned entry, as TOML-able data.

        A relative ``robot.urdf`` that resolves next to the config file is made absolute,
        so the merged file works from anywhere.
        """
        data = self.config.to_dict()
        data["controllers"][self.spec.controller] = self.entry()
        urdf = data["robot"].get("urdf")
        if urdf and self.config.source is not None:
            resolved = self.config.resolve_path(urdf)
            if resolved.is_file():
                data["robot"]["urdf"] = str(resolved.resolve())
        return data

    def write_config(self, path: str | Path, *, replace: bool = False) -> Path:
        """Write :meth:`merged_config` as TOML (checked by ``load_config``) to path.

        Args:
            path: The file.
            replace: Replace an existing file (the caller proved it gtctlc's, see
                :func:`tuned_config_problem`); otherwise an existing file is an error.

        Raises:
            RunFolderError: the file exists and ``replace`` is False (nothing written).
        """
        import tomli_w

        from gtctlc.config import load_config
        from gtctlc.errors import RunFolderError

        path = Path(path)
        path.parent.mkdir(parents=True, exist_ok=True)
        state = " (INTERRUPTED: the best gains so far)" if self.interrupted else ""
        body = tomli_w.dumps(self.merged_config())
        head = (f"# {self.config.name} with {self.spec.controller}'s gains {TUNED_BY}"
                f"{state} (see tune.md for the before/after table) {_digest(body)}\n")
        text = head + body
        try:
            with open(path, "w" if replace else "x", encoding="utf-8") as f:
                f.write(text)
        except FileExistsError:
            raise RunFolderError(f"config file {str(path)!r} already exists; it was not "
                                 "overwritten") from None
        load_config(path)  # it must round-trip
        return path

    def table(self) -> list[dict]:
        """Before/after rows: each tuned gain, then the cost and its parts."""
        def fmt(vals) -> str:
            vals = list(vals)
            if all(v == vals[0] for v in vals):
                return f"{vals[0]:.6g}"
            return "[" + ", ".join(f"{v:.6g}" for v in vals) + "]"

        fam = family(self.config.controller(self.spec.controller).type)
        rows = [{"item": key, "unit": fam.unit(key), "before": fmt(self.start[key]),
                 "after": fmt(self.tuned[key])} for key in self.tuned]
        for item, unit, attr in (("cost J", "", "J"), ("ITAE (Σ joints)", "rad·s²", "itae"),
                                 ("overshoot (Σ joints)", "%", "overshoot_pct"),
                                 ("chattering (Σ joints)", "N·m", "chattering"),
                                 ("diverged runs", "", "diverged")):
                rows.append({"item": item, "unit": unit,
                         "before": _fmt_num(getattr(self.before, attr)),
                         "after": _fmt_num(getattr(self.after, attr))})
        return rows

    def markdown(self) -> str:
        """:meth:`table` as Markdown (headed by a note when the tuning was interrupted)."""
        from gtctlc.output.cells import markdown_cell

        lines = ["| item | unit | before | after |", "|---|---|---|---|"]
        if self.interrupted:
            lines.insert(0, f"Interrupted after {self.nfev} evaluations: 'after' is the best "
                            "candidate so far, of which only J was kept.\n")
        lines += ["| " + " | ".join(markdown_cell(r[k]) for k in ("item", "unit", "before",
                                                                   "after")) + " |"
                  for r in self.table()]
        return "\n".join(lines) + "\n"

    def write(self, folder: str | Path, *, figures: bool = True) -> list[Path]:
        """Write tuned.toml, config_tuned.toml, tune.md, tune.csv, tune.json, the
        convergence curve (tune_convergence.png, unless ``figures`` is False) and
        report.html."""
        import csv
        import io

        from gtctlc.output.cells import csv_cell
        from gtctlc.output.study_reports import tune_report_html

        folder = Path(folder)
        folder.mkdir(parents=True, exist_ok=True)
        snippet = folder / "tuned.toml"
        snippet.write_text(self.snippet(), encoding="utf-8")
        full = self.write_config(folder / "config_tuned.toml")
        md = folder / "tune.md"
        md.write_text(self.markdown(), encoding="utf-8")
        buf = io.StringIO()
        w = csv.DictWriter(buf, fieldnames=["item", "unit", "before", "after"],
                           lineterminator="\n")
        w.writeheader()
        w.writerows({k: csv_cell(v) for k, v in row.items()} for row in self.table())
        table = folder / "tune.csv"
        table.write_text(buf.getvalue(), encoding="utf-8")
        meta = folder / "tune.json"
        meta.write_text(json.dumps(self._meta(), indent=1, default=str) + "\n")
        paths = [snippet, full, md, table, meta]
        if figures and self.history:
            from gtctlc.plots import save_figure

            paths += save_figure(self.plot(), folder, "tune_convergence", formats=("png",))
        report = folder / "report.html"
        report.write_text(tune_report_html(self, paths[-1].name if len(paths) > 5 else None),
                          encoding="utf-8")
        return [*paths, report]

    @property
    def horizon_s(self) -> float:
        """The simulated horizon of each evaluation [s]."""
        return self.spec.duration or self.config.simulation.duration

    def plot(self, axes=None):
        """The convergence curve (see :func:`gtctlc.plots.plot_convergence`)."""
        from gtctlc.plots import plot_convergence

        return plot_convergence(self.history, start=self.before.J, axes=axes,
                                title=f"Tuning {self.spec.controller}: convergence")

    def _repr_html_(self) -> str:
        """The before/after table, as Jupyter shows this result."""
        from gtctlc.output.study_reports import tune_result_html

        return tune_result_html(self)

    def _meta(self) -> dict:
        spec = dataclasses.asdict(self.spec)
        spec["bounds"] = {k: list(v) for k, v in self.spec.bounds.items()}
        return {
            "config": self.config.name, "controller": self.spec.controller,
            "type": self.ctype, "spec": spec, "horizon_s": self.horizon_s,
            "start": self.start, "tuned": self.tuned, "improved": self.improved,
            "before": dataclasses.asdict(self.before), "after": dataclasses.asdict(self.after),
            "factor_bounds": [list(b) for b in self.factor_bounds],
            "nfev": self.nfev, "nit": self.nit, "message": self.message,
            "history": self.history, "seconds": self.seconds, "backend": self.backend,
            "interrupted": self.interrupted,
        }


def _digest(body: str) -> str:
    """The mark of a written config's body, on its first line: ``[sha256 <16 hex>]``."""
    import hashlib

    return f"[sha256 {hashlib.sha256(body.encode('utf-8')).hexdigest()[:16]}]"


def tuned_config_problem(path: Path) -> str | None:
    """Why ``path`` is not a config file that ``gtctlc tune --write-config`` wrote and
    nobody edited since (None when it is: a regular file whose first line says so and
    ends with the digest of the rest), for :func:`gtctlc.output.runfolder.check_free`."""
    from gtctlc.checks import read_input_file
    from gtctlc.errors import GtctlcError

    if path.is_symlink() or not path.is_file():
        return "it is not a regular file"
    try:
        first, _, body = read_input_file(path, "config file").decode("utf-8").partition("\n")
    except (GtctlcError, UnicodeDecodeError):
        return "it cannot be read"
    if not (first.startswith("# ") and TUNED_BY in first):
        return "it is not a config file that gtctlc tune wrote"
    if not first.endswith(" " + _digest(body)):
        return "it was edited since gtctlc tune wrote it"
    return None


def _fmt_num(v) -> str:
    if isinstance(v, int):
        return str(v) if v >= 0 else "n/a"  # −1: not evaluated (an interrupted tuning)
    return "nan" if not math.isfinite(v) else f"{v:.6g}"
