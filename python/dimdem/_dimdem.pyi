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

def run(scene: Scene, out: Optional[_Path], progress: bool, checkpoint_every: Optional[int],
        keep_checkpoints: int, vtk_every: Optional[int], vtk_unwrapped: bool, save_packing: bool,
        keep_state: bool) -> Result:
    """Runs ``scene`` with the GIL released; ``dimdem.run`` states the arguments' defaults."""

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

class Cell:
    """A periodic cell of spheres driven step by step: a scene's packing, or a run's final
    state, deformed call by call under a velocity gradient with chosen stress components held
    by the servo (FEM×DEM: one cell per Gauss point). Dimensionless: lengths L0, time T0,
    stresses E, compression positive as in the history. Pickles as its snapshot."""

    @staticmethod
    def from_scene(scene: Scene) -> Cell:
        """The cell of ``scene``'s packing (generated or read), prepared as a run's first step
        is; no stage is run."""
    @staticmethod
    def from_result(result: Result) -> Cell:
        """The cell of a finished run's final state (``result.snapshot``, kept by
        ``dimdem.run(..., keep_state=True)``), contacts and their histories included: it
        continues the run bit for bit. ``InputError`` when the run kept no state."""
    @staticmethod
    def from_packing(path: _Path, scene: Scene, cell: Optional[list[float]] = None) -> Cell:
        """The cell of the packing file at ``path`` (CSV or Yade text) with ``scene``'s
        material and numerics; ``cell`` = [lx, ly, lz] when the file states no ``# cell``."""
    @staticmethod
    def restore(data: bytes, name: str = "<snapshot>") -> Cell:
        """The cell of ``snapshot()``'s bytes (or a checkpoint file's), continuing bit for bit."""
    def deform(self, velocity_gradient: Optional[Any] = None, steps: Optional[int] = None, *,
               duration: Optional[float] = None, stress: Optional[dict[str, float]] = None,
               servo_max_rate: Optional[float] = None) -> int:
        """Deforms the cell under ``velocity_gradient`` (3×3, 1/T0, extension positive,
        v = L·x; default zero) for ``steps`` steps or a ``duration`` (T0), holding the
        components of ``stress`` ({"xx": σ̃, ..., "xy": σ̃}, units of E, compression positive)
        by the servo, at most ``servo_max_rate`` (default ten times L's largest rate, at
        least 1e-3). Returns the steps taken. The GIL is released while it steps. A loading
        given again continues where it was: calls of few steps give the bits of one long call.
        Raises ``InputError`` (nothing done), ``RunError`` (a refused step; the cell stays at
        its last good state) or, on Ctrl-C, ``Interrupted`` (after the current step)."""
    @property
    def stress(self) -> Any:
        """σ̃ (3×3 ndarray, units of E, compression positive)."""
    def measures(self) -> dict[str, Any]:
        """Every measure of the present state, named as the history's columns where they are
        one, with the stress, principal stresses, strains, cell matrix and deformation
        gradient as arrays."""
    def tangent(self) -> Any:
        """The homogenised contact stiffness (6×6 ndarray, Voigt xx, yy, zz, yz, xz, xy,
        engineering shear strains; units of E): docs/PHYSICS.md, "The cell's tangent"."""
    def particles(self) -> dict[str, Any]:
        """position, velocity, spin (N×3), radius (N), cell (3) and matrix (3×3)."""
    def set_damping_ratio(self, xi: float) -> None:
        """ξ of the steps to come (global mass damping α̃ = 2·ω̃_max·ξ)."""
    def set_local_damping(self, alpha: float) -> None:
        """Cundall's local damping α_l of the steps to come (0 <= α_l < 1; default 0), every
        force and torque component reduced by α_l·|F|·sgn(v), as Yade's
        NewtonIntegrator(damping=α_l)."""
    def set_restitution(self, e: float) -> None:
        """The restitution e of the contact dashpots of the steps to come (0 < e <= 1,
        1: none; the scene's [material] restitution at first): Tsuji et al. (1992) normal
        and tangential dashpots, as LIGGGHTS's model hertz and Yade's MindlinPhys(en=e)."""
    def reset_strain(self) -> None:
        """Strains counted from here on."""
    def snapshot(self) -> bytes:
        """The whole state as bytes (the checkpoint format)."""
    @property
    def steps(self) -> int: ...
    @property
    def time(self) -> float: ...
    @property
    def dt(self) -> float: ...
    def __len__(self) -> int: ...

def run_task(task: str) -> str:
    """One run of a sweep (its task as JSON), with the GIL released; its record as TOML.
    What ``dimdem.sweep`` and ``dimdem.advise`` send to the executor's workers."""

def sweep(scene: Scene, out: _Path, run_batch: Any, replicas: Optional[int] = None,
          knobs: Optional[str] = None) -> dict[str, Any]:
    """The host's sweep, its runs on ``run_batch(tasks) -> records``; use ``dimdem.sweep``."""

def advise(scene: Scene, tolerance: float, out: _Path, run_batch: Any, replicas: Optional[int] = None,
           from_dir: Optional[_Path] = None, sizes: bool = False) -> dict[str, Any]:
    """The host's advice, its runs on ``run_batch``; use ``dimdem.advise``."""
