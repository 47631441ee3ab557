# Yade's cost per step of a periodic cell of spheres, for bench/fem_dem_cost.py: the packing of
# a Yade text file (x y z r per line, with a "# cell lx ly lz" comment) in a periodic cell, Hertz-Mindlin
# contacts with Coulomb friction (Ip2_FrictMat_FrictMat_MindlinPhys: the contact law of
# dimdem's kernel), strained at a constant velocity gradient (O.cell.velGrad, as a Gauss
# point's cell is), no damping; it runs STEPS steps and prints the wall seconds.
#
#   yade -j 1 -n -x bench/yade_cell.py PACKING.txt STEPS DT_FRACTION STRAIN_PER_STEP
#
# Units: E = 1e8 Pa, nu = 0.3, rho = 2650 kg/m3, the packing's lengths in metres; the step is
# DT_FRACTION of Yade's PWaveTimeStep().
import sys
import time

from yade import O, utils
from yade.wrapper import (ForceResetter, InsertionSortCollider, Bo1_Sphere_Aabb, InteractionLoop,
                          Ig2_Sphere_Sphere_ScGeom, Ip2_FrictMat_FrictMat_MindlinPhys,
                          Law2_ScGeom_MindlinPhys_Mindlin, NewtonIntegrator, FrictMat)
from yade._utils import PWaveTimeStep
from yade import Matrix3

path, steps, fraction, per_step = sys.argv[1], int(sys.argv[2]), float(sys.argv[3]), float(sys.argv[4])
lines = open(path).read().splitlines()
cell = [float(x) for x in next(line for line in lines if line.startswith("# cell")).split()[2:5]]
O.periodic = True
O.cell.setBox(*cell)
mat = O.materials.append(FrictMat(young=1e8, poisson=0.3, density=2650, frictionAngle=0.4636))
for line in lines[1:]:
    if line.strip() and not line.startswith("#"):
        x, y, z, r = (float(v) for v in line.split()[:4])
        O.bodies.append(utils.sphere((x, y, z), r, material=mat))
O.engines = [
    ForceResetter(),
    InsertionSortCollider([Bo1_Sphere_Aabb()], verletDist=-0.1),
    InteractionLoop([Ig2_Sphere_Sphere_ScGeom()], [Ip2_FrictMat_FrictMat_MindlinPhys()],
                    [Law2_ScGeom_MindlinPhys_Mindlin()]),
    NewtonIntegrator(damping=0.0),
]
O.dt = fraction * PWaveTimeStep()
rate = per_step / O.dt
O.cell.velGrad = Matrix3(0, 0, 0, 0, 0, 0, 0, 0, -rate)
O.run(10, True)          # the collider's first sort and the first contacts, not timed
start = time.time()
O.run(steps, True)
wall = time.time() - start
print(f"yade {len(O.bodies)} spheres {steps} steps {wall:.3f} s {O.interactions.countReal()} contacts")
