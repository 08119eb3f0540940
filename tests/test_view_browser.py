"""The interactive view in a real browser: headless Chromium driven by Selenium.

Outside CI the test skips, with the reason, where Chromium, chromedriver or
Selenium is missing; with the environment variable CI set it fails instead.
GOURSAT_SYM_WRITE_SCREENSHOT=1 also writes the screenshot to docs/view.png.
"""

from __future__ import annotations

import io
import os
import shutil
import tempfile
import warnings
from pathlib import Path

import numpy as np
import pytest

import goursat_sym as gs
from goursat_sym.atomic import write_atomic

ROOT = Path(__file__).resolve().parents[1]
README_BANANA = dict(R1=1.0, alpha1=0.7752, alpha2=0.7752, b=1.0, c=10.0, d=10.0, v0=0.94, fold="jun1")
CHROMIUM_FLAGS = (
    "--headless",
    "--no-sandbox",
    "--disable-gpu",
    "--disable-quic",
    "--no-first-run",
    "--disable-background-networking",
    "--disable-component-update",
    "--disable-sync",
    # WebGL on the CPU (SwiftShader) without a GPU; newer Chromium asks for it explicitly.
    "--enable-unsafe-swiftshader",
    "--window-size=1400,900",
)
GD = "document.querySelector('.js-plotly-plot')"


def _missing(reason: str) -> None:
    """Skip outside CI; fail in CI (the browser test must run there)."""
    if os.environ.get("CI"):
        pytest.fail(
            f"{reason} (CI is set, so the browser test must run: apt-get install -y chromium "
            "chromium-driver; pip install selenium)"
        )
    pytest.skip(reason)


@pytest.fixture()
def driver(tmp_path, monkeypatch):
    chromium = shutil.which("chromium")
    chromedriver = shutil.which("chromedriver") or (
        "/usr/bin/chromedriver" if Path("/usr/bin/chromedriver").exists() else None
    )
    if chromium is None:
        _missing("Chromium is not installed (shutil.which('chromium') is None)")
    if chromedriver is None:
        _missing("chromedriver is not installed")
    try:
        from selenium import webdriver
        from selenium.webdriver.chrome.service import Service
    except ImportError:
        _missing("selenium is not installed (pip install selenium)")
    monkeypatch.setenv("SE_OFFLINE", "true")  # Selenium Manager must not download anything
    opts = webdriver.ChromeOptions()
    opts.binary_location = chromium
    for flag in (*CHROMIUM_FLAGS, f"--user-data-dir={tempfile.mkdtemp(dir=tmp_path, prefix='chromium-')}"):
        opts.add_argument(flag)
    opts.set_capability("goog:loggingPrefs", {"browser": "ALL"})
    d = webdriver.Chrome(service=Service(executable_path=chromedriver), options=opts)
    d.set_page_load_timeout(120)
    try:
        yield d
    finally:
        d.quit()


def _wait(d, script: str, timeout: float = 60.0):
    from selenium.webdriver.support.ui import WebDriverWait

    return WebDriverWait(d, timeout, poll_frequency=0.1).until(lambda drv: drv.execute_script(script))


def _unique_colours(png: bytes, box: dict[str, float]) -> int:
    """Distinct coloured (not grey: text, grid lines and background are grey) RGB values inside ``box``."""
    from PIL import Image

    img = np.asarray(Image.open(io.BytesIO(png)).convert("RGB")).astype(np.int16)
    s = box["scale"]
    x0, y0 = max(int(box["left"] * s), 0), max(int(box["top"] * s), 0)
    crop = img[y0 : y0 + int(box["height"] * s), x0 : x0 + int(box["width"] * s)].reshape(-1, 3)
    coloured = crop[crop.max(axis=1) - crop.min(axis=1) > 24]
    return int(np.unique(coloured, axis=0).shape[0])


def _crop_to_plot(d, png: bytes) -> bytes:
    """The screenshot cut to the plot's box (for docs/view.png)."""
    from PIL import Image

    r = d.execute_script(
        f"var r = {GD}.getBoundingClientRect(), s = window.devicePixelRatio; "
        "return [r.left * s, r.top * s, r.right * s, r.bottom * s];"
    )
    buf = io.BytesIO()
    Image.open(io.BytesIO(png)).crop(tuple(int(round(x)) for x in r)).save(buf, format="PNG", optimize=True)
    return buf.getvalue()


@pytest.mark.slow
def test_view_opens_moves_and_draws_in_chromium(driver, tmp_path) -> None:
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", gs.errors.RestShapeWarning)
        shell = gs.banana(**README_BANANA)
    sv = gs.view(shell, out=tmp_path / "shell.html")  # the default: 24 frames, 64 x 64, mirror, E(h) panel
    fig = sv.figure
    driver.get(sv.path.resolve().as_uri())
    # the plot, its 24 frames and the WebGL scene are there
    _wait(
        driver,
        f"var gd = {GD}; return !!(gd && gd._fullLayout && gd._fullLayout.scene && "
        "gd._fullLayout.scene._scene && gd._fullData.length === 6 && gd._transitionData && "
        "gd._transitionData._frames.length === 24 && gd.querySelector('.gl-container canvas'));",
    )
    n = driver.execute_script(f"var t = {GD}._fullData[0]; return [t.x.length, t.i.length, t.type];")
    assert n == [len(fig.data[0].x), len(fig.data[0].i), "mesh3d"] and n[0] == 2 * 64 * 64
    x_js = f"return Array.from({GD}._fullData[0].x);"
    before = driver.execute_script(x_js)
    np.testing.assert_array_equal(np.array(before, dtype=np.float32), fig.data[0].x)
    # the file holds one half; the page's script drew the mirror image: y -> -y, triangles reversed
    assert len(sv.page.data[0].x) == 64 * 64
    ijk = driver.execute_script(f"var t = {GD}._fullData[0]; return [t.i, t.j, t.k].map(a => Array.from(a));")
    np.testing.assert_array_equal(np.array(ijk), np.stack([fig.data[0].i, fig.data[0].j, fig.data[0].k]))
    y_js = f"return Array.from({GD}._fullData[0].y);"
    np.testing.assert_array_equal(np.array(driver.execute_script(y_js), dtype=np.float32), fig.data[0].y)

    # move the slider to its last step: click the right end of the rail, as a user would
    from selenium.webdriver.common.action_chains import ActionChains
    from selenium.webdriver.common.by import By

    rail = driver.find_element(By.CSS_SELECTOR, ".slider-rail-touch-rect")
    ActionChains(driver).move_to_element_with_offset(rail, rail.size["width"] // 2 - 2, 0).click().perform()
    _wait(driver, f"return {GD}._fullLayout.sliders[0].active === 23;")
    _wait(driver, f"var x = {GD}._fullData[0].x; return x[0] !== {before[0]!r};")
    after = np.array(driver.execute_script(x_js), dtype=np.float32)
    assert not np.array_equal(after, np.array(before, dtype=np.float32))
    np.testing.assert_array_equal(after, fig.frames[-1].data[0].x)  # the last frame's vertices are drawn
    y = np.array(driver.execute_script(y_js), dtype=np.float32)
    np.testing.assert_array_equal(y, fig.frames[-1].data[0].y)  # with the mirror image
    np.testing.assert_array_equal(y[64 * 64 :], -y[: 64 * 64])
    fold_y = driver.execute_script(f"return Array.from({GD}._fullData[1].y);")
    assert len(fold_y) == 2 * 64 + 1 and fold_y[64] is None  # the fold line, a gap, its image
    np.testing.assert_allclose(np.array(fold_y[65:]), -np.array(fold_y[:64]), rtol=0, atol=0)
    marker_h = driver.execute_script(f"return {GD}._fullData[5].x[0];")
    assert marker_h == pytest.approx(0.99 * shell.h_max, rel=1e-12)  # the E(h) marker followed

    # no JavaScript errors, nothing fetched from the network
    severe = [e for e in driver.get_log("browser") if e["level"] == "SEVERE"]
    assert severe == [], severe
    fetched = driver.execute_script("return performance.getEntriesByType('resource').map(e => e.name);")
    assert [u for u in fetched if not u.startswith(("file:", "data:", "blob:"))] == []

    # the screenshot of the 3-D scene is not blank
    box = driver.execute_script(f"""var gd = {GD}, r = gd.getBoundingClientRect(), s = gd._fullLayout._size,
        d = gd._fullLayout.scene.domain;
        return {{left: r.left + s.l + d.x[0] * s.w, top: r.top + s.t + (1 - d.y[1]) * s.h,
                width: (d.x[1] - d.x[0]) * s.w, height: (d.y[1] - d.y[0]) * s.h, scale: window.devicePixelRatio}};""")
    png = driver.get_screenshot_as_png()
    colours = _unique_colours(png, box)
    print(f"\n{colours} distinct colours in the 3-D scene")
    assert colours > 200, f"only {colours} colours in the scene: a blank plot?"
    if os.environ.get("GOURSAT_SYM_WRITE_SCREENSHOT") == "1":
        write_atomic(ROOT / "docs" / "view.png", _crop_to_plot(driver, png))


def test_a_missing_browser_skips_outside_ci_and_fails_in_ci(monkeypatch) -> None:
    monkeypatch.setenv("CI", "1")
    with pytest.raises(pytest.fail.Exception, match="CI is set, so the browser test must run"):
        _missing("Chromium is not installed")
    monkeypatch.delenv("CI")
    with pytest.raises(pytest.skip.Exception, match="Chromium is not installed"):
        _missing("Chromium is not installed")
