"""Headless Chromium for the viewer's tests: screenshots of pages, and pixel checks."""

from __future__ import annotations

import shutil
import subprocess
import tempfile
from pathlib import Path

import numpy as np
from PIL import Image

FLAGS = [
    "--headless",
    "--no-sandbox",
    "--disable-gpu",
    "--disable-quic",
    "--no-first-run",
    "--disable-background-networking",
    "--disable-component-update",
    "--disable-sync",
    "--hide-scrollbars",
]
SIZE = (900, 700)


def chromium() -> str | None:
    return shutil.which("chromium") or shutil.which("chromium-browser")


def screenshot(url: str, out: Path, budget_ms: int, size: tuple[int, int] = SIZE) -> np.ndarray:
    """Render ``url`` for ``budget_ms`` of virtual time in a window of ``size`` (width,
    height) and return the RGB pixels."""
    with tempfile.TemporaryDirectory() as profile:
        subprocess.run(
            [
                chromium(),
                *FLAGS,
                f"--user-data-dir={profile}",
                f"--window-size={size[0]},{size[1]}",
                f"--virtual-time-budget={budget_ms}",
                f"--screenshot={out}",
                url,
            ],
            capture_output=True,
            timeout=120,
            check=True,
        )
    return np.asarray(Image.open(out).convert("RGB"), dtype=int)


def colour_pixels(img: np.ndarray, rgb, tol: int = 40) -> int:
    """Number of pixels within ``tol`` (per channel) of the colour ``rgb``."""
    return int(np.all(np.abs(img - np.array(rgb)) <= tol, axis=-1).sum())


def orange_pixels(img: np.ndarray) -> int:
    """Pixels of the RTR's lit orange link 3 (hue about 25 deg, saturated)."""
    r, g, b = img[..., 0], img[..., 1], img[..., 2]
    return int(((r > 120) & (g > 0.35 * r) & (g < 0.75 * r) & (b < 0.35 * r)).sum())


def changed_pixels(a: np.ndarray, b: np.ndarray, threshold: int = 60) -> np.ndarray:
    """Mask of pixels whose colours differ by more than ``threshold`` (sum over channels)."""
    return np.abs(a - b).sum(axis=-1) > threshold
