"""Render the HTML in headless Chromium and check the screenshot is not blank."""

from __future__ import annotations

import html as html_lib
import json
import re
import shutil
import tempfile
from collections.abc import Iterator
from pathlib import Path

import numpy as np
import pytest
from chromium_support import Browser
from report_support import quick_files

CHROMIUM = next(
    (b for b in ("chromium", "chromium-browser", "google-chrome") if shutil.which(b)), None
)


@pytest.fixture(scope="module")
def browser() -> Iterator[Browser]:
    """One headless Chromium for every test of this file (closed, and waited for, by the
    last one's teardown)."""
    assert CHROMIUM is not None
    session = Browser(CHROMIUM, Path(tempfile.mkdtemp(prefix="vimcert-chromium-profile-")))
    yield session
    session.close()


@pytest.mark.chromium
@pytest.mark.skipif(CHROMIUM is None, reason="no chromium binary (apt-get install chromium)")
def test_screenshot_is_not_blank(tmp_path: Path, browser: Browser) -> None:
    import matplotlib.image

    png = tmp_path / "report.png"
    browser.screenshot(quick_files()["html"], png, 1200, 3000)
    assert png.is_file(), "chromium wrote no screenshot"
    pixels = matplotlib.image.imread(str(png))[..., :3]
    ink = np.mean(np.any(pixels < 0.6, axis=-1))  # dark pixels: text, rules, plots
    colours = len(np.unique((pixels * 255).astype(np.uint8).reshape(-1, 3), axis=0))
    assert ink > 0.01, f"screenshot nearly blank: {ink:.4f} of pixels dark"
    assert colours > 50, f"screenshot has only {colours} colours"


@pytest.mark.chromium
@pytest.mark.skipif(CHROMIUM is None, reason="no chromium binary (apt-get install chromium)")
def test_blank_page_fails_the_same_check(tmp_path: Path, browser: Browser) -> None:
    import matplotlib.image

    blank = tmp_path / "blank.html"
    blank.write_text("<!DOCTYPE html><html><body></body></html>")
    png = tmp_path / "blank.png"
    browser.screenshot(blank, png, 1200, 600)
    pixels = matplotlib.image.imread(str(png))[..., :3]
    assert np.mean(np.any(pixels < 0.6, axis=-1)) <= 0.01


_MEASURE = """<script>
window.addEventListener('load', () => {
  const main = document.querySelector('main').getBoundingClientRect();
  const out = [];
  for (const eq of document.querySelectorAll('.equation')) {
    const body = eq.querySelector('.body');
    const tag = eq.querySelector('.tag').getBoundingClientRect();
    out.push([eq.id, Math.round(body.scrollWidth), Math.round(body.clientWidth),
              Math.round(tag.right), Math.round(main.right)].join(' '));
  }
  const pre = document.createElement('pre');
  pre.id = 'measure';
  pre.textContent = out.join('\\n');
  document.body.appendChild(pre);
});
</script>"""


_LAYOUT_JS = Path(__file__).parent / "data" / "report_layout.js"
#: The rules the reviewed report had: matrix cells without horizontal padding and table
#: cells that break anywhere (inside numbers). A page with them must fail the checks.
_OLD_RULES = (
    "<style>.equation mtd { padding: .15rem 0 !important; }"
    " td, td .n, td.num { white-space: normal !important; overflow-wrap: anywhere !important;"
    " word-break: break-all !important; }</style>"
)
#: The probes' own output stays out of the layout they measure (it is still in the DOM).
_HIDE_PROBES = "<style>#measure, #vimcert-measure { display: none !important; }</style>"


def _dump_dom(browser: Browser, page: str, width: int, where: Path) -> str:
    """The DOM of ``page`` after loading at ``width`` px in headless Chromium, once both
    probes have written their findings."""
    probe = where / f"probe-{width}.html"
    probe.write_text(page, encoding="utf-8")
    ready = "document.getElementById('measure') && document.getElementById('vimcert-measure')"
    return browser.dom(probe, width, 2000, ready)


def _probed(page: str) -> str:
    """``page`` with both probes: the equation measure and the layout script."""
    script = _LAYOUT_JS.read_text(encoding="utf-8")
    page = page.replace("</head>", _HIDE_PROBES + "</head>")
    return page.replace("</body>", f"<script>{script}</script>{_MEASURE}</body>")


_DOMS: dict[int, str] = {}


def _report_dom_1280(browser: Browser) -> str:
    """The quick report's DOM at 1280 px with both probes: one page load for two tests."""
    if 1280 not in _DOMS:
        page = quick_files()["html"].read_text(encoding="utf-8")
        where = Path(tempfile.mkdtemp(prefix="vimcert-chromium-"))
        _DOMS[1280] = _dump_dom(browser, _probed(page), 1280, where)
    return _DOMS[1280]


def _findings(dom: str) -> dict[str, object]:
    """The layout probe's findings in a dumped DOM."""
    match = re.search(r'<pre id="vimcert-measure">(.*?)</pre>', dom, re.S)
    assert match is not None, dom[-500:]
    found: dict[str, object] = json.loads(html_lib.unescape(match.group(1)))
    return found


@pytest.mark.chromium
@pytest.mark.skipif(CHROMIUM is None, reason="no chromium binary (apt-get install chromium)")
def test_no_equation_is_wider_than_its_column(browser: Browser) -> None:
    """At 1280 px every equation fits its column (it breaks, it does not even need its
    scroll bar) and its tag stays inside the page. Measured in a copy of the page with a
    measuring script: the body's scroll width exceeds its width exactly when it overflows."""
    dom = _report_dom_1280(browser)
    match = re.search(r'<pre id="measure">(.*?)</pre>', dom, re.S)
    assert match is not None, dom[-500:]
    rows = [line.split() for line in match.group(1).strip().splitlines()]
    assert len(rows) > 40
    too_wide = [r[0] for r in rows if int(r[1]) > int(r[2]) + 1]
    clipped_tags = [r[0] for r in rows if int(r[3]) > int(r[4])]
    assert too_wide == [], too_wide
    assert clipped_tags == [], clipped_tags


def _layout(browser: Browser, page: str, width: int, tmp_path: Path) -> dict[str, object]:
    """The layout probe's findings for ``page`` at ``width`` px (headless Chromium)."""
    if width == 1280 and page == quick_files()["html"].read_text(encoding="utf-8"):
        return _findings(_report_dom_1280(browser))
    return _findings(_dump_dom(browser, _probed(page), width, tmp_path))


@pytest.mark.chromium
@pytest.mark.skipif(CHROMIUM is None, reason="no chromium binary (apt-get install chromium)")
@pytest.mark.parametrize("width", [1280, 800])
def test_matrices_equations_and_numbers_lay_out(
    tmp_path: Path, width: int, browser: Browser
) -> None:
    """Every matrix keeps a gap between its columns, no equation needs its scroll bar at
    800 px, the page never scrolls sideways, and no number in a table cell is split across
    two lines."""
    found = _layout(browser, quick_files()["html"].read_text(encoding="utf-8"), width, tmp_path)
    assert found["collapsed"] == [], found["collapsed"]
    assert found["broken"] == [], found["broken"]
    assert found["overflow"] == [], found["overflow"]
    assert int(str(found["page_overflow"])) <= 0


@pytest.mark.chromium
@pytest.mark.skipif(CHROMIUM is None, reason="no chromium binary (apt-get install chromium)")
def test_the_layout_probe_catches_the_old_rules(tmp_path: Path, browser: Browser) -> None:
    page = quick_files()["html"].read_text(encoding="utf-8")
    found = _layout(browser, page.replace("</head>", _OLD_RULES + "</head>"), 800, tmp_path)
    assert found["collapsed"], "collapsed matrix columns not detected"
    assert found["broken"], "numbers broken across lines not detected"
