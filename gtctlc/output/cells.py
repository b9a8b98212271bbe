"""Table cells that a spreadsheet or a Markdown viewer cannot turn into code.

Joint names come from the URDF and labels from the user; they reach ``metrics.csv``,
``sweep.csv``, ``summary.csv``, ``plants.csv``, ``tune.csv`` and the Markdown tables.
Every CSV and Markdown table gtctlc writes passes its cells through here:

* :func:`csv_cell`: a text cell that starts with ``=``, ``+``, ``-``, ``@``, a tab or a
  carriage return is a formula to Excel, LibreOffice and Google Sheets
  (``=HYPERLINK(…)``, ``+cmd|…``); it gets a leading single quote, OWASP's rule for CSV
  injection, which the spreadsheet shows as text. Numbers stay numbers: a number (a
  float, or text that reads as a decimal number, ``-0.25``, ``+1e-3``) is not quoted.
* :func:`markdown_cell`: ``|`` is escaped (it would end the cell), line breaks become
  spaces (they would end the row), and a ``<`` that would open an HTML tag, comment or
  declaration (followed by a letter, ``/``, ``!`` or ``?``, as the HTML tokenizer and
  CommonMark read raw HTML) becomes ``&lt;``, so that ``<img src=x onerror=…>`` in a
  joint name is shown, not run. A ``<`` before a space or a digit (``1.32 % < 6.44 %``)
  is text already and stays as written.
"""

from __future__ import annotations

import re

__all__ = ["FORMULA_START", "csv_cell", "markdown_cell"]

#: First characters that make a spreadsheet read a cell as a formula (OWASP).
FORMULA_START = ("=", "+", "-", "@", "\t", "\r")
_NUMBER = re.compile(r"[-+]?(\d+(\.\d*)?|\.\d+)([eE][-+]?\d+)?")
_TAG_OPEN = re.compile(r"<(?=[A-Za-z/!?])")


def csv_cell(value):
    """A CSV cell's value: text that a spreadsheet would run as a formula gets a leading
    ``'``; everything else (numbers, other text) is returned unchanged."""
    if isinstance(value, str) and value.startswith(FORMULA_START) and not _NUMBER.fullmatch(
            value):
        return "'" + value
    return value


def markdown_cell(text: str) -> str:
    """A Markdown table cell's text (see the module docstring)."""
    text = re.sub(r"[\r\n]+", " ", str(text))
    return _TAG_OPEN.sub("&lt;", text).replace("|", "\\|")
