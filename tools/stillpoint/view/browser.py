"""Headless Chromium (Debian's `chromium` package, which tools/setup.sh installs) for what a
browser must check: the DOM of a page after its scripts ran, and a screenshot of it."""

from __future__ import annotations

import shutil
import subprocess
import tempfile
from pathlib import Path

from stillpoint.errors import StillpointError

BROWSERS = ("chromium", "chromium-browser", "google-chrome")
SCRIPT_TIME_MS = 15000  # virtual time the page's scripts get before the DOM is taken
TIMEOUT_S = 180.0
WINDOW = (1280, 2400)


def find_browser() -> str | None:
    for name in BROWSERS:
        if (found := shutil.which(name)) is not None:
            return found
    return None


def _run(page: Path, *arguments: str) -> subprocess.CompletedProcess:
    browser = find_browser()
    if browser is None:
        raise StillpointError("no Chromium found (Debian package `chromium`; tools/setup.sh installs it)")
    if not page.is_file():
        raise StillpointError(f"{page}: no such page")
    with tempfile.TemporaryDirectory(prefix="stillpoint-chromium-") as profile:
        command = [
            browser,
            "--headless",
            "--no-sandbox",  # root in containers and CI
            "--disable-gpu",
            "--enable-unsafe-swiftshader",  # software WebGL for 3-D plots
            f"--user-data-dir={profile}",
            f"--virtual-time-budget={SCRIPT_TIME_MS}",
            *arguments,
            page.resolve().as_uri(),
        ]
        try:
            result = subprocess.run(command, capture_output=True, text=True, timeout=TIMEOUT_S, check=False)
        except subprocess.TimeoutExpired:
            raise StillpointError(f"{browser} did not finish rendering {page} in {TIMEOUT_S:.0f} s") from None
    if result.returncode != 0:
        raise StillpointError(
            f"{browser} failed on {page} (exit {result.returncode}): {result.stderr[-800:]}"
        )
    return result


def rendered_dom(page: Path) -> str:
    """The page's DOM after its scripts ran."""
    return _run(page, "--dump-dom").stdout


def screenshot(page: Path, png: Path, window: tuple[int, int] = WINDOW) -> Path:
    png.parent.mkdir(parents=True, exist_ok=True)
    _run(page, f"--screenshot={png.resolve()}", f"--window-size={window[0]},{window[1]}", "--hide-scrollbars")
    if not png.is_file():
        raise StillpointError(f"{png}: Chromium wrote no screenshot")
    return png
