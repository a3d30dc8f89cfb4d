"""Headless Chromium for the viewer tests: screenshots of pages, a browser left open on a URL.

Chromium renders WebGL in software (SwiftShader through ANGLE); ``--use-gl=swiftshader``
would give a blank page. Every browser gets a fresh profile directory and its own
process group, which is ended (by its id) when the test is done.
"""

from __future__ import annotations

import contextlib
import os
import shutil
import signal
import subprocess
import tempfile
from collections.abc import Iterator
from pathlib import Path

import numpy as np
from PIL import Image

FLAGS = (
    "--headless",
    "--no-sandbox",
    "--use-angle=swiftshader",
    "--enable-unsafe-swiftshader",
    "--disable-gpu",
    "--disable-background-networking",
    "--no-first-run",
)
# No network at all: any http(s) request goes to a closed local port and
# every host name fails to resolve, so a page that needs the network breaks.
OFFLINE = ("--proxy-server=127.0.0.1:9", "--host-resolver-rules=MAP * ~NOTFOUND")


def chromium() -> str | None:
    """Path of the chromium executable, or None."""
    for name in ("chromium", "chromium-browser"):
        found = shutil.which(name)
        if found:
            return found
    return None


def screenshot(
    url: str, size: tuple[int, int] = (800, 600), budget_ms: int = 4000, offline: bool = True
) -> np.ndarray:
    """Load ``url`` headless and return its screenshot as RGB, shape (H, W, 3), uint8."""
    executable = chromium()
    if executable is None:
        raise RuntimeError("chromium is not installed")
    with tempfile.TemporaryDirectory(prefix="uvms-chromium-") as tmp:
        shot = Path(tmp) / "shot.png"
        command = [
            executable,
            *FLAGS,
            *(OFFLINE if offline else ()),
            f"--user-data-dir={tmp}/profile",
            f"--screenshot={shot}",
            f"--window-size={size[0]},{size[1]}",
            f"--virtual-time-budget={budget_ms}",
            url,
        ]
        subprocess.run(
            command, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL, timeout=90, check=True
        )
        with Image.open(shot) as image:
            return np.asarray(image.convert("RGB"))


@contextlib.contextmanager
def browser_on(url: str, size: tuple[int, int] = (800, 600)) -> Iterator[subprocess.Popen]:
    """Keep a headless Chromium showing ``url`` for the duration of the block."""
    executable = chromium()
    if executable is None:
        raise RuntimeError("chromium is not installed")
    profile = tempfile.mkdtemp(prefix="uvms-chromium-")
    process = subprocess.Popen(
        [
            executable,
            *FLAGS,
            f"--user-data-dir={profile}",
            f"--window-size={size[0]},{size[1]}",
            url,
        ],
        stdout=subprocess.DEVNULL,
        stderr=subprocess.DEVNULL,
        start_new_session=True,
    )
    try:
        yield process
    finally:
        with contextlib.suppress(ProcessLookupError):
            os.killpg(process.pid, signal.SIGTERM)
        try:
            process.wait(timeout=10)
        except subprocess.TimeoutExpired:
            with contextlib.suppress(ProcessLookupError):
                os.killpg(process.pid, signal.SIGKILL)
            process.wait(timeout=10)
        shutil.rmtree(profile, ignore_errors=True)
