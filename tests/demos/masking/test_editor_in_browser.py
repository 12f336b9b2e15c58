"""The mask editor end to end in a real headless browser (Debian's chromium, driven by Playwright): load
the page, drop a proposed object, add one, paint it, rename it, save, and read the dataset back."""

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
    session = EditorSession(editor, dataset_saver(dataset, 0, confidence), "grasp, episode 0")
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
