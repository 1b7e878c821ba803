"""``tailor gallery OUT`` in a real headless Chromium (Debian's, driven by its chromedriver through
Selenium), opened from disk: every card shows, the filters hide the right ones, a card's 3D view
renders the avatar's GLB, and the browser logs no error. Its screenshots (the cards, a 3D view) go to
the test's own folder, or to docs/gallery.png and docs/gallery-3d.png with TAILOR_DOCS_SCREENSHOTS=1
(so that a test run leaves the tree as it was)."""

from __future__ import annotations

import base64
import io
import json
import os
import shutil
import time
from pathlib import Path

import numpy as np
import pytest

from tailor_warp.cli import main

CHROMIUM, CHROMEDRIVER = shutil.which("chromium"), shutil.which("chromedriver")
DOCS = Path(__file__).parent.parent / "docs"

AVATARS = {  # name -> prompt, garments, failed checks
    "000-tee": ("a woman in a red t-shirt <b>bold</b>", ["tshirt"], []),
    "001-tee-trousers": ("a man in a t-shirt and trousers", ["tshirt", "trousers"], ["tshirt: peak_strain = 0.15, limit 0.08"]),
    "002-trousers": ("a child in trousers", ["trousers"], []),
}


@pytest.fixture(scope="module")
def batch(tmp_path_factory) -> Path:
    """Three avatar folders as a batch leaves them: USD, a contact sheet, report.json, a manifest."""
    from tailor_warp.body import build_body, write_avatar
    from tailor_warp.garments import build_garment
    from tailor_warp.preview import avatar_meshes, render_previews
    from tailor_warp.usd.garment import write_garment_layer

    body = build_body()
    garments = {t: build_garment(t, body, edge_length=0.05) for t in ("tshirt", "trousers")}
    colors = {"tshirt": (0.8, 0.15, 0.1), "trousers": (0.1, 0.2, 0.6)}
    out = tmp_path_factory.mktemp("batch")
    manifest = []
    first = write_avatar(tmp_path_factory.mktemp("body"), body).parent
    for index, (name, (prompt, templates, failures)) in enumerate(AVATARS.items()):
        avatar = shutil.copytree(first, out / name) / "avatar.usda"  # the same body: written once
        for template in templates:
            write_garment_layer(avatar, garments[template], color=colors[template])
        meshes = avatar_meshes(body, [garments[t] for t in templates], [colors[t] for t in templates])
        render_previews(meshes, out / name / "previews", width=160, height=240)
        verdict = "NOT READY" if failures else "READY"
        report = {"prompt": prompt, "ready": not failures, "spec": {"garments": [{"template": t} for t in templates]},
                  "simcheck": {"verdict": verdict, "failures": failures}, "seconds": {"fit": 1.0, "simcheck": 2.5}}
        (out / name / "report.json").write_text(json.dumps(report))
        manifest.append({"name": name, "status": "done", "prompt": prompt, "seed": index, "seconds": 10.0 + index})
    (out / "manifest.jsonl").write_text("".join(json.dumps(r) + "\n" for r in manifest))
    (out / ".001-tee-trousers.tmp-1-abcdef12").mkdir()  # a killed job's scratch: no card
    return out


def test_gallery_cards_from_the_reports(batch, capsys):
    from tailor_warp.gallery import gallery_cards

    assert main(["gallery", str(batch)]) == 0
    assert "3 avatars, 2 READY" in capsys.readouterr().out
    cards = {c.name: c for c in gallery_cards(batch)}
    assert sorted(cards) == sorted(AVATARS)
    assert cards["001-tee-trousers"].failures == AVATARS["001-tee-trousers"][2] and cards["001-tee-trousers"].seconds == 11.0
    assert cards["000-tee"].garments == ["tshirt"] and cards["000-tee"].preview == "000-tee/previews/preview_sheet.png"
    for name in AVATARS:
        assert (batch / name / "avatar.glb").stat().st_size > 0 and (batch / "gallery" / f"{name}.glb.js").is_file()
    assert (batch / "gallery" / "model-viewer.min.js").stat().st_size > 100_000
    assert main(["gallery", str(batch / "missing")]) == 2


@pytest.mark.skipif(CHROMIUM is None or CHROMEDRIVER is None, reason="needs Debian's chromium and chromium-driver (.ci/run installs them)")
def test_gallery_in_headless_chromium(batch, tmp_path):
    from PIL import Image
    from selenium import webdriver
    from selenium.webdriver.chrome.service import Service
    from selenium.webdriver.common.by import By
    from selenium.webdriver.support.ui import Select, WebDriverWait

    assert main(["gallery", str(batch)]) == 0
    options = webdriver.ChromeOptions()
    options.binary_location = CHROMIUM
    for flag in ("--headless=new", "--no-sandbox", "--disable-gpu", "--disable-quic", "--no-first-run",
                 "--disable-background-networking", "--disable-component-update", "--disable-sync",
                 "--enable-unsafe-swiftshader", "--use-angle=swiftshader", "--window-size=1280,900",
                 f"--user-data-dir={tmp_path / 'profile'}"):
        options.add_argument(flag)
    options.set_capability("goog:loggingPrefs", {"browser": "ALL"})
    driver = webdriver.Chrome(service=Service(CHROMEDRIVER), options=options)
    try:
        driver.get((batch / "index.html").resolve().as_uri())
        cards = driver.find_elements(By.CSS_SELECTOR, ".card")
        assert [c.get_attribute("data-name") for c in cards] == sorted(AVATARS) and all(c.is_displayed() for c in cards)
        # the prompt is text: markup in it is shown, not parsed
        assert driver.find_element(By.CSS_SELECTOR, '[data-name="000-tee"] .prompt').text == AVATARS["000-tee"][0]
        assert "peak_strain" in driver.find_element(By.CSS_SELECTOR, '[data-name="001-tee-trousers"] .failures').text

        def visible() -> list[str]:
            return [c.get_attribute("data-name") for c in driver.find_elements(By.CSS_SELECTOR, ".card") if c.is_displayed()]

        Select(driver.find_element(By.ID, "verdict-filter")).select_by_value("NOT READY")
        assert visible() == ["001-tee-trousers"]
        Select(driver.find_element(By.ID, "verdict-filter")).select_by_value("READY")
        Select(driver.find_element(By.ID, "garment-filter")).select_by_value("trousers")
        assert visible() == ["002-trousers"]
        Select(driver.find_element(By.ID, "verdict-filter")).select_by_value("")
        assert visible() == ["001-tee-trousers", "002-trousers"]
        Select(driver.find_element(By.ID, "garment-filter")).select_by_value("")

        shots = DOCS if os.environ.get("TAILOR_DOCS_SCREENSHOTS") == "1" else tmp_path
        driver.save_screenshot(str(shots / "gallery.png"))
        driver.find_element(By.CSS_SELECTOR, '[data-name="001-tee-trousers"] .view-3d').click()
        WebDriverWait(driver, 120).until(
            lambda d: d.execute_script("return window.tailorGallery.shown || window.tailorGallery.errors.length"))
        assert driver.execute_script("return window.tailorGallery.errors") == []
        assert driver.execute_script("return window.tailorGallery.shown") == "001-tee-trousers"
        deadline = time.monotonic() + 60
        while not driver.execute_script("return document.getElementById('viewer').modelIsVisible"):
            assert time.monotonic() < deadline, "model-viewer loaded the GLB but never showed it"
            time.sleep(0.2)
        time.sleep(1.0)  # a few frames after the first
        # the viewer's own render: the avatar covers part of it, in more than the background's colour
        rendered = driver.execute_script("return document.getElementById('viewer').toDataURL('image/png')")
        pixels = np.asarray(Image.open(io.BytesIO(base64.b64decode(rendered.split(",", 1)[1]))).convert("RGB")).astype(int)
        background = pixels[2, 2]
        covered = (np.abs(pixels - background).sum(axis=2) > 30).mean()
        assert 0.02 < covered < 0.9, covered
        errors = [entry for entry in driver.get_log("browser") if entry["level"] == "SEVERE"]
        assert errors == []
        driver.save_screenshot(str(shots / "gallery-3d.png"))
    finally:
        driver.quit()
