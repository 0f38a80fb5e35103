"""The real browser of the page tests (tests/test_report_page.py, tests/test_campaign_html.py).

The system's Chromium (Debian's ``chromium`` package, installed by ``.ci/run``) driven by
playwright pointed at that executable; playwright never downloads a browser here. The page is
opened with every request outside it refused and recorded, and every console error collected.
"""

import contextlib
import io
import os
import shutil

import numpy as np
import pytest

CHROMIUM_NAMES = ("chromium", "chromium-browser", "google-chrome", "google-chrome-stable")


def chromium_executable():
    """The system's Chromium (AUVSIM_CHROMIUM overrides), or None."""
    explicit = os.environ.get("AUVSIM_CHROMIUM")
    if explicit:
        return explicit if os.access(explicit, os.X_OK) else None
    for name in CHROMIUM_NAMES:
        found = shutil.which(name)
        if found:
            return found
    return None


def require_browser():
    """(playwright's sync API, the Chromium executable), or skip the test saying what is missing."""
    sync_api = pytest.importorskip("playwright.sync_api", reason="playwright is not installed (pip install playwright)")
    exe = chromium_executable()
    if exe is None:
        pytest.skip("no system Chromium found (apt-get install chromium; .ci/run tries): the page was not rendered")
    return sync_api, exe


@contextlib.contextmanager
def offline_page(sync_api, exe, path, viewport=(1400, 1000)):
    """Open the file ``path`` in headless Chromium: yields (page, console errors, refused requests)."""
    errors, outside = [], []
    with sync_api.sync_playwright() as pw:
        # root in CI: no sandbox; WebGL (the 3-D plots, scattergl) through SwiftShader, as there is no GPU
        browser = pw.chromium.launch(executable_path=exe, headless=True,
                                     args=["--no-sandbox", "--enable-unsafe-swiftshader", "--use-angle=swiftshader"])
        try:
            page = browser.new_page(viewport={"width": viewport[0], "height": viewport[1]})
            page.on("console", lambda m: errors.append(f"console {m.type}: {m.text}") if m.type == "error" else None)
            page.on("pageerror", lambda e: errors.append(f"page error: {e}"))

            def route(r):  # the page must need no network
                if r.request.url.startswith(("file:", "data:", "blob:")):
                    r.continue_()
                else:
                    outside.append(r.request.url)
                    r.abort()

            page.route("**/*", route)
            page.goto(path.as_uri())
            yield page, errors, outside
        finally:
            browser.close()


def content(png_bytes):
    """Fraction of the pixels that differ from the image's background (its commonest colour), and the pixels."""
    from PIL import Image  # noqa: PLC0415

    rgb = np.asarray(Image.open(io.BytesIO(png_bytes)).convert("RGB")).astype(int)
    colours, counts = np.unique(rgb.reshape(-1, 3), axis=0, return_counts=True)
    background = colours[np.argmax(counts)]
    return float(np.mean(np.any(np.abs(rgb - background) > 30, axis=2))), rgb


def coloured(rgb):
    """Pixels of a saturated colour (curves, the path), not grey (axes, grid, text)."""
    return int(np.sum(rgb.max(axis=2) - rgb.min(axis=2) > 60))
