"""FEM×DEM: the hierarchical multiscale method (Guo & Zhao 2014) on scikit-fem, a DEM cell as
the constitutive law of every Gauss point.

A plane-strain finite element model (scikit-fem: the mesh, the quadrature, the assembly, the
boundary conditions) hands each Gauss point's cell the increment of its displacement gradient
and takes back its stress and its tangent; the cells are 3D periodic cells held at zero
out-of-plane strain::

    model = dimdem.multiscale.Model(mesh, sample, rate=1e-3, executor=pool)
    f_conf = model.pressure(lateral_facets, p0)           # a confining pressure
    report = model.solve(dofs, values, external=f_conf)   # one load step, Newton iterations

**Units.** Stresses are the kernel's (units of E), tension positive in the FE model as in
solid mechanics (the cells' own stresses, :attr:`dimdem.Cell.stress`, are compression
positive: σ_FE = −σ_cell). Lengths are the mesh's, in any unit: a cell sees only strains.

**A load step** (:meth:`Model.solve`). The prescribed displacements are set; then, until the
residual ‖r_free‖ ≤ tol·‖reference‖ (the reference being the larger of the reactions and the
external forces):

1. at every Gauss point, ΔH = ∇u − ∇u_converged (the increment of the displacement gradient
   since the last converged step, the z row and column zero: plane strain);
2. each cell is restored from its last converged snapshot and deformed by ΔH, as a velocity
   gradient L = ΔH/τ held for τ = max|ΔH_ij|/rate (T0) (Guo & Zhao's roll-back: every iteration
   starts the cell from the converged state, so the response is that of the whole increment);
3. the internal forces f_int = ∫ Bᵀ σ dA and the tangent K = ∫ Bᵀ D B dA are assembled, D the
   plane-strain part (rows and columns xx, yy, xy) of the cell's homogenised contact stiffness
   (:meth:`dimdem.Cell.tangent`, an upper bound of the relaxed stiffness: the iterations are
   those of a modified Newton method);
4. r = f_int − f_ext, K_ff·δu_f = −r_f on the free degrees of freedom, and u_f += ω·δu_f with
   Aitken's factor ω (the tangent is stiffer than the cells' relaxed response, so the plain
   iteration converges linearly, by a factor of about 0.6 per iteration on the example; ω
   extrapolates along the corrections).

What travels to a worker in step 2 is an :class:`Increment`, the cell's snapshot bytes and ΔH;
what comes back is a :class:`Response`, the stress, the tangent and the new snapshot. The cells
run on any ``concurrent.futures.Executor`` (:func:`dimdem.map`): a process pool, Dask's
``Client.get_executor()``, ``mpi4py.futures.MPIPoolExecutor``, or a thread pool (the cells
release the GIL while they step). Every response is a function of its increment only and the
assembly is in a fixed order, so the displacements are the same bits whichever executor ran
the cells. A step that does not converge, or whose cell fails, leaves the model at its last
converged step (:class:`CellFailed`, :class:`NotConverged`): retry it with a smaller increment.
"""

from __future__ import annotations

import math
import time
from concurrent.futures import Executor
from dataclasses import dataclass, field
from typing import Optional, Sequence, Union

import numpy as np

from . import batch
from ._dimdem import Cell
from .errors import DimdemError, InputError

__all__ = ["Model", "Increment", "Response", "StepReport", "CellFailed", "NotConverged", "respond",
           "PLANE_VOIGT"]

#: the rows and columns xx, yy, xy of the cells' 6×6 Voigt tangent (xx, yy, zz, yz, xz, xy)
PLANE_VOIGT = (0, 1, 5)


class CellFailed(DimdemError):
    """The cell of a Gauss point failed during a load step (a refused step, a bad increment):
    the model stays at its last converged step.

    Attributes:
        element, point: where the cell is (element index, Gauss point index in the element).
        load_step: the load step (0-based) that was being solved.
        iteration: the Newton iteration (0-based).
        cause: the cell's exception (a :class:`dimdem.RunError` or :class:`dimdem.InputError`).
    """

    def __init__(self, message: str, element: int, point: int, load_step: int, iteration: int,
                 cause: BaseException):
        super().__init__(message)
        self.element, self.point, self.load_step, self.iteration, self.cause = \
            element, point, load_step, iteration, cause


class NotConverged(DimdemError):
    """Newton's iterations did not bring the residual below the tolerance: the model stays at
    its last converged step. ``report`` is the :class:`StepReport` of the failed attempt."""

    def __init__(self, message: str, report: "StepReport"):
        super().__init__(message)
        self.report = report


@dataclass(frozen=True)
class Increment:
    """What a Gauss point's cell is sent in one iteration.

    Attributes:
        snapshot: the cell's last converged state (:meth:`dimdem.Cell.snapshot` bytes).
        grad: ΔH, the increment of the displacement gradient since then (3×3 nested tuples,
            H_ij = ∂u_i/∂x_j, extension positive).
        rate: the largest strain rate |L_ij| the increment is applied at (1/T0).
    """

    snapshot: bytes
    grad: tuple
    rate: float


@dataclass(frozen=True)
class Response:
    """What a cell gives back for an :class:`Increment`.

    Attributes:
        stress: the cell's stress σ̃ (3×3, units of E, compression positive) at the end.
        tangent: its homogenised contact stiffness (6×6 Voigt, units of E).
        snapshot: its state at the end (bytes).
        steps: DEM steps taken.
        seconds: wall seconds of the DEM work (restore, deform, read).
    """

    stress: np.ndarray
    tangent: np.ndarray
    snapshot: bytes
    steps: int
    seconds: float


def respond(increment: Increment) -> Response:
    """The response of one cell to ``increment`` (the function the workers run): restored from
    its snapshot, deformed under L = ΔH/τ for τ = max|ΔH_ij|/rate, read. No step is taken for
    a zero increment."""
    start = time.perf_counter()
    cell = Cell.restore(increment.snapshot, "<gauss point>")
    grad = np.asarray(increment.grad, dtype=np.float64)
    size = float(np.max(np.abs(grad)))
    steps = 0
    if size > 0.0:
        duration = size / increment.rate
        steps = cell.deform((grad / duration).tolist(), duration=duration)
    return Response(np.asarray(cell.stress), np.asarray(cell.tangent()), cell.snapshot(), steps,
                    time.perf_counter() - start)


@dataclass
class StepReport:
    """How a load step went.

    Attributes:
        load_step: its number (0-based).
        converged: whether the residual fell below the tolerance.
        residuals: ‖r_free‖/‖reference‖ after each iteration's cells responded.
        dem_steps: per iteration, the DEM steps of each cell (mean and largest).
        wall: per iteration, wall seconds of the cells' batch and of the FE work (assembly and
            solve).
        dem_seconds: per iteration, the DEM seconds summed over the cells (the work the
            workers shared).
        shipped_bytes: per iteration, the snapshot bytes sent to and received from the workers.
        reaction: the internal forces at the prescribed degrees of freedom when it ended.
        relaxation: per iteration, the Aitken factor ω the correction was taken with.
    """

    load_step: int
    converged: bool = False
    residuals: list = field(default_factory=list)
    dem_steps: list = field(default_factory=list)
    wall: list = field(default_factory=list)
    dem_seconds: list = field(default_factory=list)
    shipped_bytes: list = field(default_factory=list)
    reaction: Optional[np.ndarray] = None
    relaxation: list = field(default_factory=list)

    @property
    def iterations(self) -> int:
        """Newton iterations (cell batches) taken."""
        return len(self.residuals)

    def summary(self) -> str:
        """One line: iterations, last residual, DEM steps per cell, wall time, its share of
        DEM work."""
        dem = sum(self.dem_seconds)
        wall = sum(a + b for a, b in self.wall)
        steps = np.mean([m for m, _ in self.dem_steps]) if self.dem_steps else 0.0
        return (f"load step {self.load_step}: {'converged' if self.converged else 'NOT converged'} in "
                f"{self.iterations} iterations, residual {self.residuals[-1]:.2e}, "
                f"{steps:.0f} DEM steps per cell per iteration, {wall:.2f} s wall "
                f"({dem:.2f} s of DEM work, {sum(self.shipped_bytes) / 1e6:.1f} MB of snapshots shipped)")


class Model:
    """A plane-strain finite element model with a DEM cell at every Gauss point.

    Args:
        mesh: a 2D scikit-fem mesh (``MeshQuad``, ``MeshTri``, ...), lengths in any unit.
        cells: the prepared sample every Gauss point starts from, as snapshot bytes
            (:meth:`dimdem.Cell.snapshot`, or ``dimdem.run(..., keep_state=True).snapshot``),
            or one snapshot per Gauss point in the order (element, point) — several samples,
            a weaker element as an imperfection.
        rate: the largest strain rate a cell is deformed at (1/T0, default 1e-3); the DEM steps
            of an increment follow from it (choose it as for a quasi-static element test:
            ``dimdem advise``).
        intorder: the quadrature order (default 2: 2×2 Gauss points on a quadrilateral).
        executor: runs the cells (any ``concurrent.futures.Executor``); ``None`` (default) runs
            them one after the other in this process.
    """

    def __init__(self, mesh, cells: Union[bytes, Sequence[bytes]], *, rate: float = 1e-3,
                 intorder: int = 2, executor: Optional[Executor] = None):
        from skfem import Basis, ElementVector

        if not (rate > 0.0 and math.isfinite(rate)):
            raise InputError(f"rate = {rate}: must be a positive, finite strain rate (1/T0)")
        self.mesh = mesh
        self.basis = Basis(mesh, ElementVector(mesh.elem()), intorder=intorder)
        self.shape = (mesh.nelements, self.basis.X.shape[1])
        count = self.shape[0] * self.shape[1]
        if isinstance(cells, (bytes, bytearray)):
            snapshots = [bytes(cells)] * count
        else:
            snapshots = [bytes(c) for c in cells]
            if len(snapshots) != count:
                raise InputError(f"cells: {len(snapshots)} snapshots for {count} Gauss points "
                                 f"({self.shape[0]} elements × {self.shape[1]} points)")
        self.rate, self.executor, self.intorder = float(rate), executor, intorder
        self.snapshots = snapshots
        self.u = np.zeros(self.basis.N)
        self.grad = np.zeros((count, 3, 3))
        self.load_steps = 0
        self.reports: list[StepReport] = []
        distinct = list(dict.fromkeys(snapshots))
        first = self._respond([Increment(s, _ZERO, self.rate) for s in distinct], -1, 0)
        by_snapshot = dict(zip(distinct, first))
        self._take([by_snapshot[s] for s in snapshots])

    # --- the state -----------------------------------------------------------------------
    def _take(self, responses: list) -> None:
        self.cell_stress = np.array([r.stress for r in responses])       # (G, 3, 3), compression +
        self.cell_tangent = np.array([r.tangent for r in responses])     # (G, 6, 6)

    @property
    def stress(self) -> np.ndarray:
        """The FE stress at every Gauss point of the last converged step, σ = −σ_cell (tension
        positive, units of E): shape (elements, points, 3, 3)."""
        return -self.cell_stress.reshape(*self.shape, 3, 3)

    @property
    def strain(self) -> np.ndarray:
        """The small strain ε = (H + Hᵀ)/2 at every Gauss point of the last converged step:
        shape (elements, points, 3, 3)."""
        h = self.grad.reshape(*self.shape, 3, 3)
        return 0.5 * (h + np.swapaxes(h, -1, -2))

    def points(self) -> np.ndarray:
        """The Gauss points' coordinates, shape (elements, points, 2)."""
        return np.moveaxis(self.basis.mapping.F(self.basis.X), 0, -1)

    # --- the finite element side ---------------------------------------------------------
    def pressure(self, facets: np.ndarray, p: float) -> np.ndarray:
        """The nodal forces of a pressure ``p`` (units of E, pushing inwards) on ``facets``
        (facet indices, e.g. ``mesh.facets_satisfying(lambda x: x[0] == 0)``):
        f = −p·∫ n·v ds."""
        from skfem import FacetBasis, LinearForm

        fb = FacetBasis(self.mesh, self.basis.elem, facets=facets, intorder=self.intorder)

        @LinearForm
        def load(v, w):
            return -p * (w.n[0] * v[0] + w.n[1] * v[1])

        return load.assemble(fb)

    def _gradients(self, u: np.ndarray) -> np.ndarray:
        """∇u at every Gauss point, the plane embedded in 3×3: shape (G, 3, 3)."""
        g = self.basis.interpolate(u).grad                    # (2, 2, elements, points)
        out = np.zeros((self.shape[0] * self.shape[1], 3, 3))
        out[:, :2, :2] = np.moveaxis(g.reshape(2, 2, -1), -1, 0)
        return out

    def _internal(self, cell_stress: np.ndarray) -> np.ndarray:
        from skfem import LinearForm
        from skfem.helpers import ddot, sym_grad

        s = -np.moveaxis(cell_stress[:, :2, :2], 0, -1).reshape(2, 2, *self.shape)

        @LinearForm
        def f_int(v, w):
            return ddot(w["s"], sym_grad(v))

        return f_int.assemble(self.basis, s=s)

    def _stiffness(self, cell_tangent: np.ndarray):
        from skfem import BilinearForm
        from skfem.helpers import sym_grad

        d = cell_tangent[:, PLANE_VOIGT][:, :, PLANE_VOIGT]
        d = np.moveaxis(d, 0, -1).reshape(3, 3, *self.shape)

        @BilinearForm
        def k(u, v, w):
            eu, ev = sym_grad(u), sym_grad(v)
            a = (eu[0, 0], eu[1, 1], 2.0 * eu[0, 1])
            b = (ev[0, 0], ev[1, 1], 2.0 * ev[0, 1])
            dd = w["d"]
            return sum(b[i] * dd[i, j] * a[j] for i in range(3) for j in range(3))

        return k.assemble(self.basis, d=d)

    # --- the cells -----------------------------------------------------------------------
    def _respond(self, increments: list, load_step: int, iteration: int) -> list:
        if self.executor is None:
            results = []
            for inc in increments:
                try:
                    results.append(respond(inc))
                except (DimdemError, ValueError) as e:
                    results.append(e)
        else:
            results = batch.map(respond, increments, self.executor, errors="return")
        for g, r in enumerate(results):
            if isinstance(r, BaseException):
                e, q = divmod(g, self.shape[1]) if load_step >= 0 else (-1, -1)
                where = f"element {e}, Gauss point {q}" if load_step >= 0 else "a sample"
                raise CellFailed(f"load step {load_step}, iteration {iteration}: the cell of {where} "
                                 f"failed: {type(r).__name__}: {r}", e, q, load_step, iteration, r) from r
        return results

    # --- a load step ---------------------------------------------------------------------
    def solve(self, dofs: np.ndarray, values: np.ndarray, *, external: Optional[np.ndarray] = None,
              tol: float = 1e-2, max_iter: int = 30) -> StepReport:
        """Solves one load step: the displacements ``values`` prescribed at the degrees of
        freedom ``dofs`` (e.g. ``basis.get_dofs(facets).nodal["u^2"]``), the forces
        ``external`` applied (a constant vector of nodal forces: :meth:`pressure`). Iterates
        until ‖r_free‖ ≤ tol·max(‖reaction‖, ‖external‖); on success the model moves to the
        new state and the step's :class:`StepReport` is returned (and kept in
        ``reports``). On :class:`CellFailed` or :class:`NotConverged` the model stays where
        it was."""
        from skfem import condense, solve

        dofs = np.asarray(dofs, dtype=np.int64)
        values = np.broadcast_to(np.asarray(values, dtype=np.float64), dofs.shape)
        f_ext = np.zeros(self.basis.N) if external is None else np.asarray(external, dtype=np.float64)
        free = np.setdiff1d(np.arange(self.basis.N), dofs)
        report = StepReport(self.load_steps)
        u = self.u.copy()
        u[dofs] = values
        omega, previous = 1.0, None
        for it in range(max_iter):
            grad = self._gradients(u)
            dgrad = grad - self.grad
            increments = [Increment(s, _nested(d), self.rate) for s, d in zip(self.snapshots, dgrad)]
            t0 = time.perf_counter()
            responses = self._respond(increments, self.load_steps, it)
            t1 = time.perf_counter()
            stress = np.array([r.stress for r in responses])
            f_int = self._internal(stress)
            r = f_int - f_ext
            reaction = f_int[dofs]
            ref = max(np.linalg.norm(reaction), np.linalg.norm(f_ext), np.finfo(float).tiny)
            res = float(np.linalg.norm(r[free]) / ref)
            steps = [x.steps for x in responses]
            report.residuals.append(res)
            report.dem_steps.append((float(np.mean(steps)), int(np.max(steps))))
            report.dem_seconds.append(float(sum(x.seconds for x in responses)))
            report.shipped_bytes.append(sum(len(i.snapshot) for i in increments)
                                        + sum(len(x.snapshot) for x in responses))
            report.reaction = reaction
            if res <= tol or free.size == 0:
                report.wall.append((t1 - t0, time.perf_counter() - t1))
                report.converged = True
                self.u, self.grad = u, grad
                self.snapshots = [x.snapshot for x in responses]
                self._take(responses)
                self.load_steps += 1
                self.reports.append(report)
                return report
            k = self._stiffness(np.array([x.tangent for x in responses]))
            du = solve(*condense(k, -r, I=free, expand=False))
            omega = _aitken(omega, previous, du)
            previous = du
            u = u.copy()
            u[free] += omega * du
            report.relaxation.append(omega)
            report.wall.append((t1 - t0, time.perf_counter() - t1))
        raise NotConverged(f"load step {self.load_steps}: residual {report.residuals[-1]:.3e} above "
                           f"tol = {tol} after {max_iter} iterations (retry with a smaller increment)",
                           report)


#: the bounds of the Aitken factor: the tangent over-estimates the stiffness (ω > 1 is the rule);
#: noise in the cells' responses must not make a correction vanish or run away
OMEGA_BOUNDS = (0.2, 5.0)


def _aitken(omega: float, previous: Optional[np.ndarray], du: np.ndarray) -> float:
    """Aitken's Δ² factor for the correction ``du`` after ``previous`` (Irons & Tuck; Küttler &
    Wall 2008): ω_k = −ω_{k−1}·δu_{k−1}·(δu_k − δu_{k−1})/|δu_k − δu_{k−1}|², within
    :data:`OMEGA_BOUNDS`; 1 for the first correction."""
    if previous is None:
        return 1.0
    diff = du - previous
    den = float(diff @ diff)
    if not den > 0.0:
        return omega
    return float(np.clip(-omega * float(previous @ diff) / den, *OMEGA_BOUNDS))


_ZERO = ((0.0, 0.0, 0.0), (0.0, 0.0, 0.0), (0.0, 0.0, 0.0))


def _nested(m: np.ndarray) -> tuple:
    return tuple(tuple(float(x) for x in row) for row in m)
