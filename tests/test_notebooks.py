"""Every notebook in notebooks/ runs top to bottom and shows something.

Each notebook is executed with nbclient on a ``python3`` kernel that runs this very
interpreter (the venv's: a kernelspec written to a temporary folder names
``sys.executable``, so no other Python on the machine can be picked up), with a short
horizon (``GTCTLC_NOTEBOOK_DURATION=0.5``), the Agg matplotlib backend and a temporary
working directory. The stored notebooks carry no outputs.
"""

from __future__ import annotations

import json
import os
import sys
from pathlib import Path

import nbformat
import pytest
from jupyter_client.kernelspec import KernelSpecManager
from jupyter_client.manager import AsyncKernelManager
from nbclient import NotebookClient

ROOT = Path(__file__).resolve().parents[1]
NOTEBOOKS = sorted((ROOT / "notebooks").glob("*.ipynb"))
EXPECTED = ("01_quick_start", "02_paper_reproduction", "03_your_own_arm", "04_fuzzy_layer",
            "05_your_own_controller")
PROBE = "import sys; print('KERNEL-PYTHON=' + sys.executable)"


@pytest.fixture(scope="module")
def kernel_dirs(tmp_path_factory) -> list[str]:
    """A folder holding a ``python3`` kernelspec that launches sys.executable."""
    root = tmp_path_factory.mktemp("kernels")
    spec = root / "python3"
    spec.mkdir()
    (spec / "kernel.json").write_text(json.dumps({
        "argv": [sys.executable, "-m", "ipykernel_launcher", "-f", "{connection_file}"],
        "display_name": "Python 3 (gtctlc tests)",
        "language": "python",
    }))
    return [str(root)]


def test_the_notebooks_are_there():
    assert [p.stem for p in NOTEBOOKS] == list(EXPECTED)


def test_what_the_notebooks_write_is_ignored_by_git():
    import subprocess

    done = subprocess.run(["git", "check-ignore", "-q", "notebooks/out/my_ur3.toml"], cwd=ROOT)
    assert done.returncode == 0  # ignored


@pytest.mark.parametrize("path", NOTEBOOKS, ids=lambda p: p.stem)
def test_stored_without_outputs(path):
    nb = nbformat.read(path, as_version=4)
    nbformat.validate(nb)
    assert nb.nbformat == 4
    assert nb.metadata["kernelspec"]["name"] == "python3"
    for cell in nb.cells:
        if cell.cell_type == "code":
            assert cell.outputs == [] and cell.execution_count is None, path.name
    first_code = next(c for c in nb.cells if c.cell_type == "code")
    assert "GTCTLC_NOTEBOOK_DURATION" in first_code.source


@pytest.mark.no_cover  # what the notebooks call, the other tests measure (conftest)
@pytest.mark.parametrize("path", NOTEBOOKS, ids=lambda p: p.stem)
def test_notebook_runs(path, tmp_path, kernel_dirs):
    nb = nbformat.read(path, as_version=4)
    nb.cells.append(nbformat.v4.new_code_cell(PROBE))
    km = AsyncKernelManager(kernel_name="python3",
                            kernel_spec_manager=KernelSpecManager(kernel_dirs=kernel_dirs))
    env = {**os.environ, "GTCTLC_NOTEBOOK_DURATION": "0.5", "MPLBACKEND": "Agg"}
    client = NotebookClient(nb, km=km, timeout=120, kernel_name="python3",
                            resources={"metadata": {"path": str(tmp_path)}})
    before = set(tmp_path.iterdir())
    client.execute(env=env)  # raises CellExecutionError on the first failing cell
    # issue 30 saw notebook 03 leave my_ur3.toml in notebooks/: each writes under out/ only
    assert set(tmp_path.iterdir()) - before <= {tmp_path / "out"}

    outputs = [o for c in nb.cells if c.cell_type == "code" for o in c.outputs]
    assert not [o for o in outputs if o.output_type == "error"]
    probe = "".join(o.get("text", "") for o in nb.cells[-1].outputs)
    assert f"KERNEL-PYTHON={sys.executable}" in probe
    shown = [o for o in outputs if o.output_type in ("execute_result", "display_data")]
    assert shown, f"{path.name} displayed nothing (no table, figure or animation)"
    if path.stem == "01_quick_start":  # the inline Meshcat animation
        assert any("<iframe" in o.data.get("text/html", "") for o in shown)
