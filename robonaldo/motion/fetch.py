"""Download the official RoboNaldo reference kick at a pinned commit, verify it and import it into the
cache as ``right_kick.npz`` (so ``motion=right_kick`` resolves)."""

from __future__ import annotations

import shutil
import tempfile
import urllib.error
import urllib.request
from pathlib import Path
from typing import Optional

from robonaldo.core.jsonio import sha256_of
from robonaldo.motion.importer import ImportReport, import_npz, write_motion
from robonaldo.motion.paths import cached_motion_path

OFFICIAL_REPO = "OpenDriveLab/RoboNaldo"
OFFICIAL_COMMIT = "370b9ac6bdcd51cbe12d59427dea2afe73c1335f"  # 370b9ac, the commit the reference notes cite
OFFICIAL_PATH = "motions/right_kick.npz"
OFFICIAL_URL = f"https://raw.githubusercontent.com/{OFFICIAL_REPO}/{OFFICIAL_COMMIT}/{OFFICIAL_PATH}"
OFFICIAL_SHA256 = "7bddff4e9339349b1fb7522a293dd89b457a8a55409871e94b01910cbcdfaba2"
OFFICIAL_ORDER = "isaaclab"
MOTION_NAME = "right_kick"
TIMEOUT_S = 60.0


class MotionFetchError(RuntimeError):
    """A download that failed or did not match its checksum; nothing was written."""


def download(url: str, dest: Path, sha256: str) -> Path:
    """``url`` (https or file) -> ``dest``, checked against ``sha256``; on any failure ``dest`` is removed."""
    try:
        with urllib.request.urlopen(url, timeout=TIMEOUT_S) as r, dest.open("wb") as f:
            shutil.copyfileobj(r, f)
    except (urllib.error.URLError, OSError, ValueError) as e:
        dest.unlink(missing_ok=True)
        raise MotionFetchError(f"download of {url} failed: {e}. Offline? Download the file on a connected machine "
                               f"and import it: robonaldo motion import right_kick.npz --order isaaclab") from None
    got = sha256_of(dest)
    if got != sha256.lower():
        lfs = dest.read_bytes()[:40].startswith(b"version https://git-lfs")
        dest.unlink()
        raise MotionFetchError(f"{url}: sha256 {got} does not match the expected {sha256}"
                               + (" (got a Git LFS pointer, not the file)" if lfs else "") + "; nothing written")
    return dest


def fetch_official_motion(url: str = OFFICIAL_URL, sha256: str = OFFICIAL_SHA256, out: Optional[Path] = None,
                          tau_kick: Optional[int] = None, kick_foot: Optional[str] = None,
                          soft_limit_factor: Optional[float] = None,
                          ball_radius: Optional[float] = None) -> tuple[Path, ImportReport]:
    """Download, verify, import (Isaac Lab order) and write ``<cache>/motions/right_kick.npz``."""
    out = Path(out) if out is not None else cached_motion_path(MOTION_NAME)
    with tempfile.TemporaryDirectory(prefix="robonaldo-fetch-") as tmp:
        raw = download(url, Path(tmp) / Path(OFFICIAL_PATH).name, sha256)
        report = import_npz(raw, OFFICIAL_ORDER, tau_kick=tau_kick, kick_foot=kick_foot, source=url,
                            soft_limit_factor=soft_limit_factor, ball_radius=ball_radius)
    return write_motion(report.motion, out), report
