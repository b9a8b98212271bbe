"""Table cells (gtctlc.output.cells) against a spreadsheet's and an HTML tokenizer's reading."""

from __future__ import annotations

import csv
import html.parser
import io

import pytest

from gtctlc.output.cells import FORMULA_START, csv_cell, markdown_cell


@pytest.mark.parametrize("text", ['=HYPERLINK("http://x","y")', "+cmd|' /C calc'!A0", "-2+3",
                                  "@SUM(A1:A2)", "\t=1+1", "\r=1", "-", "--1", "+", "=1"])
def test_a_formula_is_quoted_with_a_single_quote(text):
    assert csv_cell(text) == "'" + text


@pytest.mark.parametrize("value", ["-1.5", "+1e-3", "-0.25E+10", "-.5", "-3", "1.5", "joint1",
                                   "CTC", "", "a=b", -1.5, 3, None, float("nan")], ids=repr)
def test_numbers_and_harmless_text_are_unchanged(value):
    assert csv_cell(value) is value or csv_cell(value) == value


def _first_chars_a_spreadsheet_runs(cell: str) -> bool:
    """A reference reading of OWASP's rule, written apart: a text cell that starts with one
    of = + - @ TAB CR and is not a plain decimal number."""
    if not cell or cell[0] not in "=+-@\t\r":
        return False
    try:
        float(cell)
    except ValueError:
        return True
    return not all(c in "0123456789+-.eE" for c in cell)  # 'inf', '1_0' are not numbers


@pytest.mark.parametrize("cell", ["=1", "-1", "-1e5", "-inf", "+nan", "-1_0", "@", "\t-1",
                                  "x", "-0x10", "+.e1", "-1.", "-1.2.3"])
def test_every_quoted_cell_is_one_a_spreadsheet_would_run(cell):
    assert (csv_cell(cell) != cell) == _first_chars_a_spreadsheet_runs(cell)
    assert set(FORMULA_START) == set("=+-@\t\r")


def test_quoted_cells_round_trip_through_a_csv_reader_as_text():
    buf = io.StringIO()
    csv.writer(buf).writerow([csv_cell(v) for v in ["=A1", "-1.5", "x,y", '"q"']])
    assert next(csv.reader(io.StringIO(buf.getvalue()))) == ["'=A1", "-1.5", "x,y", '"q"']


class _Tags(html.parser.HTMLParser):
    def __init__(self) -> None:
        super().__init__()
        self.tags: list[str] = []

    def handle_starttag(self, tag, attrs):
        self.tags.append(tag)

    def handle_endtag(self, tag):
        self.tags.append("/" + tag)

    def handle_comment(self, data):
        self.tags.append("!--")

    def handle_decl(self, decl):
        self.tags.append("!")

    def handle_pi(self, data):
        self.tags.append("?")


@pytest.mark.parametrize("text", ["<img src=x onerror=alert(1)>", "</td><script>x</script>",
                                  "<!-- hidden -->", "<?php x ?>", "<!DOCTYPE x>",
                                  "<a href='javascript:x'>j</a>", "<https://x.org>"])
def test_no_markdown_cell_opens_html(text):
    parser = _Tags()
    parser.feed(f"<p>{markdown_cell(text)}</p>")
    parser.close()
    assert parser.tags == ["p", "/p"]
    assert "<" not in markdown_cell(text).replace("&lt;", "")


@pytest.mark.parametrize("text, expected", [
    ("1.32 % < 6.44 %", "1.32 % < 6.44 %"),  # text already: kept byte for byte
    ("a|b", "a\\|b"), ("line\nbreak", "line break"), ("a\r\nb", "a b"), ("x<2", "x<2"),
    ("x > y", "x > y"), ("&amp;", "&amp;")])
def test_markdown_cells_keep_text_that_is_text(text, expected):
    assert markdown_cell(text) == expected
