"""The ranking under the ideal loop and a preset: by hand on made-up records, and the
run folder's section and realism.csv recomputed from run_realism_pair's two sets."""

from __future__ import annotations

import csv
import html
import re
import warnings

import pytest

from gtctlc.analysis.realism_ranking import controller_status, realism_ranking, tagged_records
from gtctlc.config import load_config
from gtctlc.study.realism_pair import run_realism_pair, with_realism


def _rec(ctrl, joint, rms, ess=0.0, effort=1.0, status="ok", scenario="step"):
    return {"scenario": scenario, "controller": ctrl, "joint": joint, "rms_error_rad": rms,
            "steady_state_error_rad": ess, "overshoot_pct": 1.0, "effort": effort,
            "chattering": 0.1, "status": status}


def test_ranked_by_the_worst_joints_rms_error_and_a_diverged_run_last():
    ideal = [_rec("A", "j1", 0.2), _rec("A", "j2", 0.5), _rec("B", "j1", 0.3),
             _rec("B", "j2", 0.1), _rec("C", "j1", 0.9, ess=-0.4), _rec("C", "j2", 0.1),
             _rec("A", "j1", 0.0, scenario="model_error")]  # another scenario: not seen
    real = [_rec("A", "j1", 0.2), _rec("A", "j2", 0.5, effort=2.0), _rec("B", "j1", 0.05),
            _rec("B", "j2", 0.01, status="diverged"), _rec("C", "j1", 0.6, ess=-0.3),
            _rec("C", "j2", 0.1, status="flagged")]
    rows = realism_ranking(ideal, real, ("ideal", "p"))
    by = {r["controller"]: r for r in rows}
    # ideal: worst joints A 0.5, B 0.3, C 0.9 -> B 1, A 2, C 3
    assert [by[c]["rank (ideal)"] for c in "ABC"] == [2, 1, 3]
    # p: B diverged (last despite 0.05), A 0.5, C 0.6 -> A 1, C 2, B 3
    assert [by[c]["rank (p)"] for c in "ABC"] == [1, 3, 2]
    assert [by[c]["rank change"] for c in "ABC"] == [1, -2, 1]
    assert by["C"]["steady_state_error_rad (ideal)"] == 0.4  # |e_ss| on the worst joint
    assert by["A"]["effort (p)"] == 3.0 and by["A"]["effort (ideal)"] == 2.0  # the sum
    assert [by[c]["status (p)"] for c in "ABC"] == ["ok", "diverged", "flagged"]
    assert controller_status([]) == "ok"
    with pytest.raises(ValueError, match="different controllers"):
        realism_ranking(ideal, real[:2])


def test_tagged_records_put_each_loops_name_first():
    out = tagged_records({"ideal": [{"a": 1}], "p": [{"a": 2}, {"a": 3}]})
    assert out == [{"realism": "ideal", "a": 1}, {"realism": "p", "a": 2},
                   {"realism": "p", "a": 3}]
    assert list(out[0]) == ["realism", "a"]


def _cells(page: str) -> list[list[str]]:
    """The rows of the realism section's table, as the page shows them."""
    section = page[page.index("id='realism'"):]
    body = section[section.index("<tbody>"):section.index("</tbody>")]
    return [[html.unescape(c) for c in re.findall(r"<td[^>]*>(.*?)</td>", row)]
            for row in re.findall(r"<tr[^>]*>(.*?)</tr>", body)]


def test_the_run_folders_ranking_is_the_two_record_sets(tmp_path):
    """gtctlc run of a config with a preset (its name HTML, escaped): the section's
    numbers and ranks recomputed here from run_realism_pair's records (worst joint's RMS
    error, sorted), realism.csv holding both sets, the ideal one today's."""
    from gtctlc.study.run import run_and_write

    loop = {"preset": "puma-1khz", "name": "<i>puma&1k</i>"}
    base = load_config("paper").with_duration(0.3).with_controllers(["CTC", "SMC", "FSMC"])
    cfg = with_realism(base, loop)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        result, folder = run_and_write(cfg, tmp_path / "run", scenarios=["step"], workers=1,
                                       figures=False, animations=False)
        pair = run_realism_pair(base, "ideal", loop, scenarios=["step"], workers=1)
    ideal, real = pair.records
    assert list(result.realism_records) == ["ideal", "<i>puma&1k</i>"]
    assert result.realism_records["ideal"] == ideal and result.records == real
    page = (folder / "report.html").read_text(encoding="utf-8")
    assert "&lt;i&gt;puma&amp;1k&lt;/i&gt;" in page and "<i>puma" not in page
    worst = [{c: max(r["rms_error_rad"] for r in recs if r["controller"] == c)
              for c in ("CTC", "SMC", "FSMC")} for recs in (ideal, real)]
    ranks = [{c: i for i, c in enumerate(sorted(w, key=w.get), 1)} for w in worst]
    rows = _cells(page)
    assert [r[0] for r in rows] == ["CTC", "SMC", "FSMC"]
    for row in rows:
        c = row[0]
        assert float(row[1]) == pytest.approx(worst[0][c], rel=5e-4)  # 4 digits shown
        assert float(row[8]) == pytest.approx(worst[1][c], rel=5e-4)
        assert (int(row[7]), int(row[14])) == (ranks[0][c], ranks[1][c])
        assert int(row[15]) == ranks[0][c] - ranks[1][c]
    assert worst[0] != worst[1]  # the preset's friction and encoders change the errors
    with (folder / "realism.csv").open(encoding="utf-8") as f:
        table = list(csv.DictReader(f))
    assert [r["realism"] for r in table] == ["ideal"] * len(ideal) + [
        "<i>puma&1k</i>"] * len(real)
    for got, want in zip(table, [*ideal, *real], strict=True):
        assert (got["controller"], got["joint"]) == (want["controller"], want["joint"])
        assert float(got["rms_error_rad"]) == want["rms_error_rad"]  # repr: exact


def test_an_ideal_config_has_no_ranking(tmp_path):
    from gtctlc.study.run import run_and_write

    cfg = load_config("paper").with_duration(0.2).with_controllers(["CTC"])
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        result, folder = run_and_write(cfg, tmp_path / "run", scenarios=["step"], workers=1,
                                       figures=False, animations=False)
    assert result.realism_records == {}
    assert not (folder / "realism.csv").exists()
    assert "id='realism'" not in (folder / "report.html").read_text(encoding="utf-8")
