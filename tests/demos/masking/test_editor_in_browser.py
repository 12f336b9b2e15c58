"""The mask editor end to end in a real headless browser (Debian's chromium, driven by Playwright): load
the page, see the proposal's confidence, drop a proposed object, add one, paint it, undo and redo the stroke
(button and keys), rename it, save, and read the dataset back."""

import json
import os
import shutil
from pathlib import Path

import numpy as np
import pytest

from fcbt.demos.dataset import load_demo
from fcbt.demos.masking.editor import MaskEditor
from fcbt.demos.masking.editor_server import EditorSession, dataset_saver, editor_url, start_editor
from fcbt.demos.masking.propose import propose_masks
from fcbt.demos.parquet_reader import load_demo_parquet

CHROMIUM = shutil.which("chromium") or "/usr/bin/chromium"
GRASP = Path(__file__).parents[3] / "datasets" / "grasp"

if not Path(CHROMIUM).exists() and not os.environ.get("CI"):
    pytest.skip("Debian's chromium is not installed (setup.sh installs it)", allow_module_level=True)


@pytest.fixture
def served(tmp_path):
    dataset = tmp_path / "grasp"
    shutil.copytree(GRASP, dataset)
    info, frames = load_demo(dataset, 0)
    proposal = propose_masks(info, frames)
    editor = MaskEditor(info, frames, proposal.masks, list(proposal.object_names))
    confidence = {name: proposal.confidence[:, i].tolist() for i, name in enumerate(proposal.object_names)}
    session = EditorSession(editor, dataset_saver(dataset, 0, confidence), "grasp, episode 0", confidence=confidence)
    server = start_editor(session)
    yield dataset, session, editor_url(server)
    server.shutdown()


def test_drop_add_paint_rename_and_save_in_the_browser(served):
    from playwright.sync_api import sync_playwright

    dataset, session, url = served
    truth = load_demo_parquet(GRASP, 0)[1]
    ys, xs = np.nonzero(truth[0].mask == 1)
    x, y = int(xs.mean()), int(ys.mean())
    with sync_playwright() as playwright:
        browser = playwright.chromium.launch(executable_path=CHROMIUM, headless=True, args=["--no-sandbox"])
        page = browser.new_page()
        page.goto(url)
        page.wait_for_selector("body[data-ready=yes]", timeout=60_000)
        assert page.locator("#objects li").count() == 1
        assert "frame 0: confidence 0." in page.locator("#objects li .confidence").inner_text()
        assert page.locator("#undo").is_disabled() and page.locator("#redo").is_disabled()
        view = page.locator("#view")
        page.check("input[name=tool][value=drop]")
        view.click(position={"x": 2 * x + 1, "y": 2 * y + 1})
        page.wait_for_function("document.querySelectorAll('#objects li').length === 0")
        page.fill("#new-name", "red block")
        page.click("#add")
        page.wait_for_function("document.querySelectorAll('#objects li').length === 1")
        page.check("input[name=tool][value=paint]")
        page.fill("#radius", "4")
        box = view.bounding_box()
        page.mouse.move(box["x"] + 2 * x - 4, box["y"] + 2 * y)
        page.mouse.down()
        page.mouse.move(box["x"] + 2 * x + 4, box["y"] + 2 * y)
        page.mouse.up()
        page.wait_for_function("document.getElementById('status').textContent.startsWith('painted')")
        painted = session.editor.masks.copy()
        assert (painted[0] == 1).sum() > 20
        page.click("#undo")
        page.wait_for_function("document.getElementById('status').textContent.startsWith('undid paint')")
        assert not (session.editor.masks == 1).any() and page.locator("#redo").is_enabled()
        assert "(by hand)" in page.locator("#objects li .confidence").inner_text()  # the added object
        page.keyboard.press("Control+Shift+KeyZ")
        page.wait_for_function("document.getElementById('status').textContent.startsWith('redid paint')")
        assert np.array_equal(session.editor.masks, painted) and page.locator("#redo").is_disabled()
        page.keyboard.press("Control+KeyZ")
        page.wait_for_function("document.getElementById('status').textContent.startsWith('undid paint')")
        page.click("#redo")
        page.wait_for_function("document.getElementById('status').textContent.startsWith('redid paint')")
        page.uncheck("#tint")  # outlines alone: the image under the mask shows through
        page.check("#tint")
        page.locator("#objects li .name").fill("block")
        page.click("#objects li .rename")
        page.wait_for_function("document.getElementById('status').textContent.startsWith('renamed')")
        page.click("#save")
        page.wait_for_function("document.getElementById('status').textContent.startsWith('saved')", timeout=120_000)
        browser.close()
    info, frames = load_demo(dataset, 0)
    assert info.object_names == ("block",)
    painted = frames[0].mask == 1
    assert painted.sum() > 20 and (painted & (truth[0].mask == 1)).sum() == painted.sum()
    assert (frames[2].mask == 1).any()  # carried to another frame of the open interval
    report = json.loads((dataset / "meta" / "fcbt_masks.json").read_text())
    assert [e["edit"] for e in report["episodes"][0]["edits"]] == ["drop", "add", "paint", "rename"]


ATTACK_PAGE = """<!doctype html><html><body><form id="f" method="POST" enctype="text/plain" target="sink"
action="EDITOR/api/save"><input name='{"a":"' value='"}'></form><iframe name="sink"></iframe><script>
const editor = "EDITOR", results = {};
async function attempt(name, url, options) {
  try { const r = await fetch(url, options); results[name] = "status " + r.status + " " + r.type; }
  catch (error) { results[name] = "blocked: " + error.message; }
}
(async () => {
  const rename = JSON.stringify({edit: "rename", object: 1, name: "stolen"});
  await attempt("no-cors rename", editor + "/api/edit", {method: "POST", mode: "no-cors", body: rename,
    headers: {"Content-Type": "text/plain"}});
  await attempt("no-cors quit", editor + "/api/quit", {method: "POST", mode: "no-cors", body: "{}"});
  await attempt("json rename with a guessed token", editor + "/api/edit", {method: "POST", body: rename,
    headers: {"Content-Type": "application/json", "X-FCBT-Token": "guess"}});
  await attempt("read the page", editor + "/", {});
  await attempt("read the state", editor + "/api/state", {});
  document.getElementById("f").submit();
  await new Promise(resolve => setTimeout(resolve, 1000));
  document.body.dataset.done = "yes";
})();
</script></body></html>"""


def _digest(root: Path) -> dict:
    import hashlib

    return {
        str(p.relative_to(root)): hashlib.sha256(p.read_bytes()).hexdigest() for p in root.rglob("*") if p.is_file()
    }


@pytest.fixture
def attacker(served):
    """A page on another origin (another port of this machine) that attacks the editor when opened."""
    import threading
    from http.server import BaseHTTPRequestHandler, ThreadingHTTPServer

    page = ATTACK_PAGE.replace("EDITOR", served[2].rstrip("/")).encode()

    class Attacker(BaseHTTPRequestHandler):
        def log_message(self, *args) -> None:
            """Quiet."""

        def do_GET(self) -> None:  # noqa: N802  (the base class's name)
            self.send_response(200)
            self.send_header("Content-Type", "text/html")
            self.send_header("Content-Length", str(len(page)))
            self.end_headers()
            self.wfile.write(page)

    server = ThreadingHTTPServer(("127.0.0.1", 0), Attacker)
    threading.Thread(target=server.serve_forever, daemon=True).start()
    yield f"http://127.0.0.1:{server.server_address[1]}/"
    server.shutdown()


def test_another_origin_and_a_rebound_host_change_nothing_in_the_browser(served, attacker):
    from playwright.sync_api import sync_playwright

    dataset, session, url = served
    port = url.rstrip("/").rsplit(":", 1)[1]
    before, names = _digest(dataset), list(session.editor.names)
    rules = "--host-resolver-rules=MAP rebound.test 127.0.0.1"
    with sync_playwright() as playwright:
        browser = playwright.chromium.launch(executable_path=CHROMIUM, headless=True, args=["--no-sandbox", rules])
        page = browser.new_page()
        page.goto(attacker)
        page.wait_for_selector("body[data-done=yes]", state="attached", timeout=60_000)
        results = page.evaluate("results")
        rebound = page.goto(f"http://rebound.test:{port}/")  # DNS rebinding: the editor's port under another name
        rebound_status = rebound.status
        posted = page.evaluate(
            """async () => (await fetch("/api/quit", {method: "POST", body: "{}",
                headers: {"Content-Type": "application/json", "X-FCBT-Token": "guess"}})).status"""
        )
        page.goto(url)  # the editor's own page still works after it all
        page.wait_for_selector("body[data-ready=yes]", timeout=60_000)
        browser.close()
    assert results["no-cors rename"] == "status 0 opaque" and results["no-cors quit"] == "status 0 opaque"
    assert all(results[name].startswith("blocked") for name in ("read the page", "read the state")), results
    assert results["json rename with a guessed token"].startswith("blocked"), results  # its preflight refused
    assert rebound_status == 421 and posted == 421
    assert session.refused >= 6  # the two no-cors posts, the preflight, the form, the rebound page and post
    assert session.editor.names == names and not session.editor.log and not session.finished.is_set()
    assert _digest(dataset) == before
