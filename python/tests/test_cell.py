"""dimdem.Cell: a cell driven step by step continues a run bit for bit, chunks and snapshots
change nothing, and its contact stiffness is the analytic one on a lattice."""

from __future__ import annotations

import math
import pickle

import numpy as np
import pytest

import dimdem
from conftest import SMALL

SCENE = dimdem.Scene.load(SMALL)
D = SCENE.to_dict()
ISOTROPIC, TRIAXIAL = D["stage"]
RATE = TRIAXIAL["strain_rate"]           # compression positive: L_zz = -RATE
SIGMA = ISOTROPIC["stress"]              # the triaxial stage holds the lateral stress at it
L_TRIAXIAL = [[0.0, 0.0, 0.0], [0.0, 0.0, 0.0], [0.0, 0.0, -RATE]]
LATERAL = {"xx": SIGMA, "yy": SIGMA}


@pytest.fixture(scope="module")
def consolidated():
    """The run of the isotropic stage alone: its final state is where the triaxial stage of
    the whole scene starts."""
    return dimdem.run(SCENE.replace({"stage": [ISOTROPIC]}), keep_state=True)


@pytest.fixture(scope="module")
def whole():
    return dimdem.run(SCENE)


def bits(a):
    return np.ascontiguousarray(a, dtype=np.float64).view(np.uint64).tolist()


def test_a_cell_driven_as_a_triaxial_stage_gives_the_runs_bits(consolidated, whole):
    steps = whole.summary["stages"][1]["steps"]
    assert whole.summary["stages"][1]["kind"] == "triaxial" and steps > 100
    cell = dimdem.Cell.from_result(consolidated)
    assert len(cell) == 125 and cell.steps == consolidated.steps
    cell.set_damping_ratio(D["numerics"]["damping_ratio"])
    cell.reset_strain()
    # in uneven chunks: the servo keeps its state from call to call
    done = 0
    for chunk in (1, 7, 100, steps):
        done += cell.deform(L_TRIAXIAL, steps=min(chunk, steps - done), stress=LATERAL)
    assert done == steps and cell.steps == whole.steps
    got, want = cell.particles(), whole.final_packing
    for k in ("position", "velocity", "spin", "radius"):
        assert bits(got[k]) == bits(want[k]), k
    m = cell.measures()
    assert bits([m["p"], m["q_over_p"], m["eps_a"]]) == bits([whole.history[c][-1] for c in ("p", "q_over_p", "eps_a")])
    assert bits(np.diag(cell.stress)) == bits([whole.history[c][-1] for c in ("s11", "s22", "s33")])


# (a stage's own damping key, its value, values the cell refuses). Restitution 0.7: at 0.3 the
# dashpots bring the bound below this scene's 0.4 dt_c, and the stage is, rightly, refused.
STAGE_DAMPING = [
    ("local_damping", 0.25, (1.0, -0.1, math.nan)),
    ("restitution", 0.7, (0.0, 1.5, math.nan)),
]


@pytest.mark.parametrize("key, value, refused", STAGE_DAMPING, ids=[k for k, _, _ in STAGE_DAMPING])
def test_a_cell_damped_by_hand_gives_the_bits_of_a_stage_with_its_own_damping(consolidated, key, value, refused):
    # the triaxial stage with its own local damping or dashpots (and no mass damping), and the
    # same stage driven as a cell whose damping is set by hand (Cell.set_<key>): the same
    # bits; refused values change nothing; and the damping did act
    stage = dict(TRIAXIAL, damping_ratio=0.0, **{key: value})
    whole = dimdem.run(SCENE.replace({"stage": [ISOTROPIC, stage]}))
    assert whole.summary["inputs"]["dimensionless"]["stages"][1][key] == value
    cell = dimdem.Cell.from_result(consolidated)
    set_it = getattr(cell, f"set_{key}")
    before = cell.snapshot()
    for bad in refused:
        with pytest.raises(dimdem.InputError, match=key):
            set_it(bad)
    assert cell.snapshot() == before
    cell.set_damping_ratio(0.0)
    set_it(value)
    cell.reset_strain()
    steps = whole.summary["stages"][1]["steps"]
    assert cell.deform(L_TRIAXIAL, steps=steps, stress=LATERAL) == steps
    got, want = cell.particles(), whole.final_packing
    for k in ("position", "velocity", "spin"):
        assert bits(got[k]) == bits(want[k]), k
    undamped = dimdem.run(SCENE.replace({"stage": [ISOTROPIC, dict(TRIAXIAL, damping_ratio=0.0)]}))
    assert bits(undamped.final_packing["velocity"]) != bits(want["velocity"])


def test_snapshots_and_pickles_continue_bit_for_bit(consolidated):
    a = dimdem.Cell.from_result(consolidated)
    a.deform(L_TRIAXIAL, steps=50, stress=LATERAL)
    saved = a.snapshot()
    b = dimdem.Cell.restore(saved)
    c = pickle.loads(pickle.dumps(a))
    for cell in (a, b, c):
        cell.deform(L_TRIAXIAL, steps=120, stress=LATERAL)
    assert a.snapshot() == b.snapshot() == c.snapshot()
    assert a.snapshot() != saved and a.steps == b.steps == consolidated.steps + 170
    with pytest.raises(dimdem.InputError, match="checksum"):
        dimdem.Cell.restore(saved[:-9] + bytes([saved[-9] ^ 1]) + saved[-8:])


def test_a_refused_loading_changes_nothing(consolidated):
    cell = dimdem.Cell.from_result(consolidated)
    before = cell.snapshot()
    bad = [
        dict(velocity_gradient=[[math.nan, 0, 0], [0, 0, 0], [0, 0, 0]], steps=10),
        dict(velocity_gradient=L_TRIAXIAL, steps=10, duration=1.0),
        dict(velocity_gradient=L_TRIAXIAL),
        dict(velocity_gradient=L_TRIAXIAL, steps=10, stress={"xx": -1e-4}),
        dict(velocity_gradient=L_TRIAXIAL, steps=10, stress={"qq": 1e-4}),
        dict(velocity_gradient=[[0, 0, 0], [0, 0, 0], [0, 0, 1.0]], steps=10),
    ]
    for kwargs in bad:
        with pytest.raises(dimdem.InputError):
            cell.deform(**kwargs)
    assert cell.snapshot() == before


def test_duration_and_steps_agree_for_a_fixed_step(consolidated):
    a = dimdem.Cell.from_result(consolidated)
    b = dimdem.Cell.from_result(consolidated)
    n = a.deform(L_TRIAXIAL, steps=40, stress=LATERAL)
    m = b.deform(L_TRIAXIAL, duration=40 * b.dt * (1 - 1e-9), stress=LATERAL)
    assert n == m == 40 and a.snapshot() == b.snapshot()


def fcc(m: int, r: float, overlap: float):
    """An FCC lattice of m³ cubes (4 m³ spheres of radius r), neighbours at 2r(1 - overlap)."""
    d = 2 * r * (1 - overlap)
    a = d * math.sqrt(2)
    basis = [(0, 0, 0), (0.5, 0.5, 0), (0.5, 0, 0.5), (0, 0.5, 0.5)]
    pts = [((i + bx) * a, (j + by) * a, (k + bz) * a)
           for i in range(m) for j in range(m) for k in range(m) for bx, by, bz in basis]
    return a, pts


def test_the_contact_stiffness_of_an_fcc_lattice_is_analytic(tmp_path):
    r, overlap, nu, m = 0.5, 1e-3, 0.3, 4
    a, pts = fcc(m, r, overlap)
    side = m * a
    path = tmp_path / "fcc.csv"
    path.write_text(f"# cell {side!r} {side!r} {side!r}\nx,y,z,r\n"
                    + "".join(f"{x!r},{y!r},{z!r},{r!r}\n" for x, y, z in pts))
    scene = dimdem.Scene.from_dict({
        "material": {"poisson": nu, "friction": 0.5},
        "particles": {"packing": str(path)},
        "stage": [{"kind": "relax", "ufr_below": 0.01}],
    })
    cell = dimdem.Cell.from_packing(path, scene)
    assert len(cell) == 4 * m ** 3 and cell.measures()["contacts"] == 24 * m ** 3
    c = cell.tangent()
    # k_n = 2 E* sqrt(R* delta), k_t = 8 G* sqrt(R* delta): docs/PHYSICS.md, section 4
    delta, r_star = 2 * r * overlap, r / 2
    e_star, g_star = 1 / (2 * (1 - nu ** 2)), 1 / (2 * (1 + nu)) / (2 * (2 - nu))
    k_n, k_t = 2 * e_star * math.sqrt(r_star * delta), 8 * g_star * math.sqrt(r_star * delta)
    want = np.zeros((6, 6))
    want[:3, :3] = (k_n - k_t) / a
    np.fill_diagonal(want[:3, :3], 2 * (k_n + k_t) / a)
    want[3:, 3:] = np.diag([(k_n + k_t) / a] * 3)
    # round-off only: the lattice positions and the overlap carry ~1e-16 relative each, the
    # stiffness goes as sqrt(delta), so delta's relative round-off (~1e-16 / overlap) doubles back
    assert np.allclose(c, want, rtol=1e-10, atol=1e-10 * want.max())
    # a frictionless lattice has no tangential springs: the Cauchy relation C12 = C44
    smooth = dimdem.Cell.from_packing(path, scene.replace({"material": {"friction": 0.0}}))
    s = smooth.tangent()
    assert np.isclose(s[0, 1], s[3, 3], rtol=1e-10) and np.isclose(s[0, 0], 2 * k_n / a, rtol=1e-10)


def test_a_result_keeps_its_end_state_only_when_asked():
    res = dimdem.run(SCENE.replace({"stage": [ISOTROPIC]}))
    assert res.snapshot is None
    with pytest.raises(dimdem.InputError, match="keep_state=True"):
        dimdem.Cell.from_result(res)
