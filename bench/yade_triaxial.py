# Yade's drained triaxial test of a periodic packing with Cundall's local damping, the peer of
# dimdem's `local_damping` for bench/local_damping_yade.py (#29): the packing of a Yade text
# file (x y z r per line, "# cell lx ly lz" first, metres), Hertz-Mindlin contacts with Coulomb
# friction (Ip2_FrictMat_FrictMat_MindlinPhys, no dashpots: dimdem's contact law), the lateral
# stresses held by PeriTriaxController and the axial log strain raised at a constant rate,
# NewtonIntegrator(damping=ALPHA), no gravity, a fixed step.
#
#   yade -j 1 -n -x bench/yade_triaxial.py PACKING.txt OUT.csv ALPHA DT RATE UNTIL SIGMA \
#        YOUNG POISSON DENSITY FRICTION SERVO_RATE [PATH]
#
# PATH "triaxial" (default) holds the lateral stresses at SIGMA (PeriTriaxController with the
# cell's own dynamics, dynCell, its mass the particles'; the axial log strain at RATE to
# UNTIL); "isochoric" imposes the velocity gradient diag(RATE/2, RATE/2, -RATE) with no
# controller (the kinematics of both codes then the same: only the contact law, the damping
# and the integration differ).
#
# Writes OUT.csv: eps_a, eps_v, p, q, q_over_p every 20 steps (compression positive, log
# strains from the start, the stresses of the contacts as utils.getStress gives them).
import math
import sys
import time

from yade import O, utils
from yade.wrapper import (ForceResetter, InsertionSortCollider, Bo1_Sphere_Aabb, InteractionLoop,
                          Ig2_Sphere_Sphere_ScGeom, Ip2_FrictMat_FrictMat_MindlinPhys,
                          Law2_ScGeom_MindlinPhys_Mindlin, NewtonIntegrator, FrictMat,
                          PeriTriaxController)
from yade import Matrix3

(path, out, alpha, dt, rate, until, sigma, young, poisson, density, friction,
 servo_rate) = sys.argv[1], sys.argv[2], *map(float, sys.argv[3:13])
mode = sys.argv[13] if len(sys.argv) > 13 else "triaxial"
lines = open(path).read().splitlines()
cell = next(line for line in lines if line.startswith("# cell")).split()[2:5]
O.periodic = True
O.cell.setBox(*map(float, cell))
mat = O.materials.append(FrictMat(young=young, poisson=poisson, density=density,
                                  frictionAngle=math.atan(friction)))
for line in lines:
    if line.strip() and not line.startswith("#"):
        x, y, z, r = (float(v) for v in line.split()[:4])
        O.bodies.append(utils.sphere((x, y, z), r, material=mat))
# stresses negative in compression, strains log(F_ii): the lateral stresses held at -SIGMA,
# the axial strain driven to -UNTIL at RATE
servo = PeriTriaxController(goal=(-sigma, -sigma, -until), stressMask=3,
                            maxStrainRate=(servo_rate, servo_rate, rate), maxUnbalanced=1e-9,
                            dynCell=True, label="servo")
if mode == "isochoric":
    O.cell.velGrad = Matrix3(rate / 2, 0, 0, 0, rate / 2, 0, 0, 0, -rate)
O.engines = [
    ForceResetter(),
    InsertionSortCollider([Bo1_Sphere_Aabb()], verletDist=-0.1),
    InteractionLoop([Ig2_Sphere_Sphere_ScGeom()], [Ip2_FrictMat_FrictMat_MindlinPhys()],
                    [Law2_ScGeom_MindlinPhys_Mindlin()]),
] + ([servo] if mode == "triaxial" else []) + [
    NewtonIntegrator(damping=alpha),
]
O.dt = dt
size0 = O.cell.size
v0 = size0[0] * size0[1] * size0[2]
rows = []
start = time.time()
while True:
    O.run(20, True)
    s = utils.getStress()
    sig = [-s[0, 0], -s[1, 1], -s[2, 2]]
    p = sum(sig) / 3
    q = sig[2] - 0.5 * (sig[0] + sig[1])
    size = O.cell.size
    eps_a = -math.log(size[2] / size0[2])
    eps_v = -math.log(size[0] * size[1] * size[2] / v0)
    rows.append(f"{eps_a!r},{eps_v!r},{p!r},{q!r},{q / p!r}")
    if eps_a >= until * (1 - 1e-9) or not math.isfinite(p) or O.iter > 3 * until / (rate * dt):
        break
wall = time.time() - start
with open(out, "w") as f:
    f.write("eps_a,eps_v,p,q,q_over_p\n" + "\n".join(rows) + "\n")
print(f"yade {len(O.bodies)} spheres {O.iter} steps {wall:.3f} s")
