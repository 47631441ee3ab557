"""Type stubs of the compiled core of dimdem (``dimdem._dimdem``); import ``dimdem``."""

from __future__ import annotations

import os
from typing import Any, Optional, Union

from .result import Result

__version__: str
COLUMNS: list[str]
"""The columns of history.csv, in order (the keys of ``Result.history``)."""

_Path = Union[str, "os.PathLike[str]"]

class Scene:
    """A checked scene, as ``dimdem run`` reads it: material, particles, numerics, output and
    stages, in the file's units (SI with ``units = "si"``, else the paper's dimensionless
    units). Immutable: ``replace`` returns a new scene. Pickles as its text."""

    @staticmethod
    def load(path: _Path) -> Scene:
        """Reads and checks the scene file at ``path`` (TOML); relative packing paths are found
        beside it. Raises ``dimdem.InputError`` with the file, line and key at fault."""
    @staticmethod
    def from_toml(text: str, name: str = "<string>", dir: Optional[_Path] = None) -> Scene:
        """A scene from TOML ``text``; ``name`` is the file its messages name, ``dir`` where
        relative packing paths are found (default: the working directory)."""
    @staticmethod
    def from_dict(d: dict[str, Any], dir: Optional[_Path] = None) -> Scene:
        """A scene from a dict of its tables, as ``to_dict`` returns them; its messages name
        the key and stage (file ``"<dict>"``, no line)."""
    @staticmethod
    def default() -> Scene:
        """The built-in default scene (``dimdem run`` without a scene file)."""
    def to_toml(self) -> str:
        """The scene's TOML text."""
    def to_dict(self) -> dict[str, Any]:
        """The scene's keys as a dict of tables."""
    def replace(self, changes: dict[str, Any]) -> Scene:
        """A new scene: these keys merged in (dicts key by key; anything else, ``stage`` lists
        included, replaced), checked anew."""
    @property
    def source(self) -> str:
        """The file (or description) the scene came from, as its messages name it."""
    @property
    def dir(self) -> str:
        """The directory relative packing paths are found in."""
    def __eq__(self, other: object) -> bool: ...

def run(scene: Scene, out: Optional[_Path] = None, *, progress: bool = False,
        checkpoint_every: Optional[int] = None, keep_checkpoints: int = 1, vtk_every: Optional[int] = None,
        vtk_unwrapped: bool = False, save_packing: bool = False) -> Result:
    """Runs ``scene`` with the GIL released; see ``dimdem.run``."""

def units(*, density: float, youngs: float, r_min: float, poisson: Optional[float] = None,
          r_max: Optional[float] = None, l0: Optional[float] = None, strain_rate: Optional[float] = None,
          stress: Optional[float] = None, xi: Optional[float] = None, alpha: Optional[float] = None,
          strain: Optional[float] = None, dt_fraction: Optional[float] = None) -> dict[str, Optional[float]]:
    """The paper's calculator (``dimdem units --json``), SI in: ``t0_s`` = L0·√(ρ/E),
    ``dt_c_s`` = 2·R_min·√(ρ/E), ``dt_c_dimensionless`` = 2·R_min/L0, and with their inputs
    ``strain_rate_dimensionless`` = ε̇·T0, ``alpha_dimensionless`` = α·T0, ``xi``,
    ``stress_dimensionless`` = σ/E, ``inertial_number`` = ε̇̃·d̃/√σ̃ (d = 2·R_min),
    ``steps_to_strain`` and ``size_ratio``. ``poisson`` defaults to 0.3, ``l0`` to 2·R_min,
    ``dt_fraction`` (Δt/Δt_c) to 1."""
