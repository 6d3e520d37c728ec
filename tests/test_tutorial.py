"""docs/tutorial.ipynb runs from top to bottom (nbclient, a fresh kernel), so the tutorial cannot rot.

The notebook asserts its own numbers (the gravity torque of seed 000 §3.3, the inverse-dynamics
final error); this test also checks that every code cell produced its output without an error and
that the plot and the inline animation came out.
"""
from __future__ import annotations

from pathlib import Path

import pytest

nbformat = pytest.importorskip("nbformat", reason="nbformat/nbclient run the tutorial")
nbclient = pytest.importorskip("nbclient", reason="nbformat/nbclient run the tutorial")
pytest.importorskip("ipykernel", reason="the tutorial runs on an ipykernel")

NOTEBOOK = Path(__file__).resolve().parents[1] / "docs" / "tutorial.ipynb"


@pytest.mark.slow
def test_tutorial_notebook_runs(tmp_path: Path) -> None:
    nb = nbformat.read(NOTEBOOK, as_version=4)
    client = nbclient.NotebookClient(nb, timeout=300, kernel_name="python3",
                                     resources={"metadata": {"path": str(tmp_path)}})
    client.execute()
    outputs = [out for cell in nb.cells if cell.cell_type == "code" for out in cell.outputs]
    assert not [o for o in outputs if o.output_type == "error"]
    kinds = {mime for o in outputs for mime in o.get("data", {})}
    assert "image/png" in kinds, "the plot cells drew no figure"
    html = [o["data"]["text/html"] for o in outputs if "text/html" in o.get("data", {})]
    assert any("<iframe srcdoc=" in h and "meshcat" in h for h in html), "no inline meshcat animation"
