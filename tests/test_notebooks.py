"""The notebooks of docs/notebooks/: stored without outputs, executed as a user runs them
(nbclient, a real kernel, from their own folder), and one of them exported to HTML
(nbconvert) and opened in headless Chromium, where its inline view must draw and animate."""

import json
import time

import browser
import pytest
from conftest import ROOT

pytestmark = pytest.mark.xdist_group("notebooks")
"""The tests share one execution of the notebooks (a module fixture): on one worker, not twice."""

NOTEBOOKS = sorted((ROOT / "docs" / "notebooks").glob("*.ipynb"))
needs_chromium = pytest.mark.skipif(browser.chromium() is None, reason="Chromium not installed")


def test_there_are_three_stored_without_outputs():
    assert len(NOTEBOOKS) >= 3
    for path in NOTEBOOKS:
        cells = json.loads(path.read_text())["cells"]
        code = [c for c in cells if c["cell_type"] == "code"]
        assert code and all(not c["outputs"] and c["execution_count"] is None for c in code), path


@pytest.fixture(scope="module")
def executed():
    """Each notebook executed once: (notebook node, seconds)."""
    import nbformat
    from nbclient import NotebookClient

    out = {}
    for path in NOTEBOOKS:
        nb = nbformat.read(path, as_version=4)
        started = time.perf_counter()
        client = NotebookClient(nb, timeout=300, kernel_name="python3",
                                resources={"metadata": {"path": str(path.parent)}})  # fmt: skip
        client.execute()
        out[path.name] = (nb, time.perf_counter() - started)
    return out


@pytest.mark.parametrize("name", [p.name for p in NOTEBOOKS])
def test_notebook_runs_without_error(executed, name):
    """nbclient raises on the first cell that fails (the notebooks assert what they show)."""
    nb, seconds = executed[name]
    outputs = [o for c in nb.cells if c.cell_type == "code" for o in c.outputs]
    assert not [o for o in outputs if o.output_type == "error"]
    assert any("text/html" in o.get("data", {}) or "image/png" in o.get("data", {})
               for o in outputs)  # fmt: skip
    print(f"{name}: executed in {seconds:.1f} s")


def test_the_summary_is_html(executed):
    nb, _ = executed["01_paper_first_experiment.ipynb"]
    html = [o["data"]["text/html"] for c in nb.cells if c.cell_type == "code"
            for o in c.outputs if "text/html" in o.get("data", {})]  # fmt: skip
    assert "pfollow-recording" in html[0] and "<table>" in html[0] and "a5" in html[0]
    assert "data:image/png;base64" in html[0]
    page = html[1]
    assert page.startswith("<iframe srcdoc=") and 1e6 < len(page) < 6e6  # the 100-s run


@needs_chromium
def test_exported_notebook_draws_and_animates(executed, tmp_path):
    from nbconvert import HTMLExporter

    nb, _ = executed["01_paper_first_experiment.ipynb"]
    body, _ = HTMLExporter(template_name="lab").from_notebook_node(nb)
    page = tmp_path / "notebook.html"
    page.write_text(body)
    size = (1000, 2600)  # the inline view lies below the summary
    a = browser.screenshot(page.as_uri(), tmp_path / "a.png", 3000, size)
    b = browser.screenshot(page.as_uri(), tmp_path / "b.png", 9000, size)
    assert browser.orange_pixels(a) > 300 and browser.orange_pixels(b) > 300  # the RTR's link 3
    assert browser.changed_pixels(a, b).sum() > 300  # it moves
