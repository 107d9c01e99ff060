"""Finding a Vulkan driver SAPIEN can render with, before ``sapien`` is imported.

On these CPU machines the driver is Mesa's lavapipe (``lvp_icd.json``), and only Mesa 25
or newer works (older ones lack descriptorBindingPartiallyBound; scripts/setup.sh
installs it from bookworm-backports). SAPIEN otherwise points the loader at its own
NVIDIA ICD file, so ``VK_ICD_FILENAMES`` must be set first. A user-set value wins.
"""

from __future__ import annotations

import os
import subprocess
import sys
from pathlib import Path

from pipeline.errors import AssemMateError

ICD_DIRS = ("/usr/share/vulkan/icd.d", "/etc/vulkan/icd.d")
SOFTWARE_ICD = "lvp_icd.json"


class RenderDeviceError(AssemMateError):
    """No Vulkan driver that SAPIEN can render with."""


def _icd_files() -> list[Path]:
    files = [p for d in ICD_DIRS if Path(d).is_dir() for p in sorted(Path(d).glob("*.json"))]
    # A GPU driver first where the machine has one; lavapipe as the fallback.
    return sorted(files, key=lambda p: p.name == SOFTWARE_ICD)


def _renders(icd: Path) -> bool:
    """Whether SAPIEN can create its render device with ``icd`` (in a child process: a
    failing driver can abort the process that tries it)."""
    probe = "import sapien; sapien.render.RenderSystem()"
    env = {**os.environ, "VK_ICD_FILENAMES": str(icd)}
    try:
        done = subprocess.run([sys.executable, "-c", probe], env=env, capture_output=True, timeout=120)
    except subprocess.TimeoutExpired:
        return False
    return done.returncode == 0


def ensure_vulkan() -> str:
    """Set ``VK_ICD_FILENAMES`` to a working driver (probing each installed one) and return it.

    Raises :class:`RenderDeviceError` with what to install when none works.
    """
    chosen = os.environ.get("VK_ICD_FILENAMES")
    if chosen:
        if _renders(Path(chosen)):
            return chosen
        raise RenderDeviceError(f"SAPIEN cannot render with VK_ICD_FILENAMES={chosen}; unset it to let the "
                                "stage find a working driver")
    for icd in _icd_files():
        if _renders(icd):
            os.environ["VK_ICD_FILENAMES"] = str(icd)
            return str(icd)
    found = ", ".join(str(p) for p in _icd_files()) or "none"
    raise RenderDeviceError(
        "SAPIEN found no Vulkan driver it can render with (installed ICD files: "
        f"{found}). On Debian 12 run scripts/setup.sh, which installs Mesa 25's lavapipe "
        "from bookworm-backports (mesa-vulkan-drivers, libvulkan1); Mesa 22 is too old.")
