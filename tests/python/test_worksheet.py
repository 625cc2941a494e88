# worksheet(): elgen's HTML page standing alone (figures, KaTeX and its fonts inlined), shown in a
# notebook in a frame; in a real browser (Chromium, where installed) it typesets its math and
# animates the mechanism from the inlined data.
import json
import os
import re
import shutil
import subprocess

import pytest

import elgen
from conftest import model_path


def test_the_worksheet_stands_alone_and_shows_inline():
    w = elgen.Model(model_path("seated_swing")).worksheet()
    assert "<html" in w.html and "Seated swinger" in w.html
    assert 'src="katex/' not in w.html and 'href="katex/' not in w.html  # KaTeX inlined
    assert '<img src="seated_swing_' not in w.html and "data:image/svg+xml;base64," in w.html
    assert "font/woff2" in w.html and "mechanism" in w.html  # KaTeX's fonts; the animation's data
    shown = w._repr_html_()
    assert shown.startswith("<iframe") and "<script" not in shown  # the page is the frame's, escaped


def chromium():
    for name in (os.environ.get("ELGEN_CHROMIUM"), "/usr/bin/chromium", "/usr/bin/chromium-browser"):
        if name and shutil.which(name):
            return name
    return None


def test_the_standalone_page_typesets_and_animates_in_a_browser(tmp_path):
    browser = chromium()
    if not browser:
        pytest.skip("Chromium is not installed: the page is not opened in a browser")
    page = tmp_path / "page.html"
    elgen.Model(model_path("seated_swing")).worksheet().save(page)
    assert sorted(os.listdir(tmp_path)) == ["page.html"]  # nothing beside it: it stands alone
    dom = subprocess.run([browser, "--headless", "--no-sandbox", "--disable-gpu", "--hide-scrollbars",
                          "--window-size=1000,900", "--virtual-time-budget=20000", "--dump-dom",
                          f"file://{page}#selftest"], capture_output=True, timeout=120).stdout.decode()
    found = re.search(r'<pre id="selftest">(.*?)</pre>', dom, re.S)
    assert found, "the page did not check itself"
    result = json.loads(found.group(1))
    assert result["math"] > 20 and result["katex_errors"] == 0
    (mechanism,) = result["mechanisms"]
    first, second = mechanism["samples"]
    assert first["t"] != second["t"] and first["drawn"] != second["drawn"]  # it moves
