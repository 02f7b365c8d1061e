"""Small data files shipped with sloshlab (see the README next to each set)."""

from __future__ import annotations

from importlib import resources
from pathlib import Path

__all__ = ["THESIS_FAMILY_START", "thesis_family_files", "thesis_family_of"]

#: Start configuration (a key of ``RobotModel.start_configurations`` of the Smart SiX)
#: of each thesis test family, thesis eq. 4.2-4.5.
THESIS_FAMILY_START = {
    "RotDec": "rotdec",
    "TranslRotDec": "translrotdec",
    "Lemniscate": "lemniscate",
    "Tilting": "tilting",
}


def thesis_family_files() -> list[Path]:
    """Return the 14 vendored thesis Chapter-4 EE trajectory files, sorted by name."""
    folder = resources.files("sloshlab.data") / "motions" / "thesis_families"
    return sorted(Path(str(p)) for p in folder.iterdir() if p.name.endswith(".csv"))


def thesis_family_of(path: str | Path) -> str:
    """Family (RotDec, TranslRotDec, Lemniscate, Tilting) of a thesis file by its name."""
    name = Path(path).name.lower()
    if name.startswith("trasl_rot_dec"):
        return "TranslRotDec"
    if name.startswith("distanza_asse"):
        return "RotDec"
    if name.startswith("lemniscata"):
        return "Lemniscate"
    if name.startswith("tilting"):
        return "Tilting"
    msg = f"{path}: not a thesis test-family file name"
    raise ValueError(msg)
