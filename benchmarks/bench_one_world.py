"""R hexapods in one PyBullet world against R worlds (clients) of one hexapod each.

    python benchmarks/bench_one_world.py

Which is faster for the batched runs? The robots stand passively (default
motors, 50 solver iterations, 10 ms steps), 5 m apart; both set-ups are stepped 400 times,
interleaved, best of 3. The package uses one client per run: it measures the same, and only
separate worlds keep each run's physics independent of the others, bit for bit.
"""

import os
import time

from hkrl_edu.hexapod_model import urdf_path
from hkrl_edu.hexapod_world import p

R, STEPS = 10, 400
def world(n_robots, spacing=5.0):
    cid = p.connect(p.DIRECT)
    p.setGravity(0, 0, -9.81, physicsClientId=cid)
    p.setPhysicsEngineParameter(fixedTimeStep=0.01, numSolverIterations=50, physicsClientId=cid)
    plane = p.createCollisionShape(p.GEOM_PLANE, physicsClientId=cid)
    p.createMultiBody(0, plane, physicsClientId=cid)
    for k in range(n_robots):
        p.loadURDF(str(urdf_path()), [k * spacing, 0, 0.15], physicsClientId=cid)
    return cid
def run(cids):
    t = time.perf_counter()
    for _ in range(STEPS):
        for c in cids:
            p.stepSimulation(physicsClientId=c)
    return (time.perf_counter() - t) / STEPS * 1e6
one = [world(R)]
many = [world(1) for _ in range(R)]
a, b = [], []
for rep in range(3):
    a.append(run(one))
    b.append(run(many))
print(f"load {os.getloadavg()[0]:.2f}; {R} robots in one world: {min(a):.0f} us per physics step; {R} worlds of one robot: {min(b):.0f} us (ratio {min(a)/min(b):.2f})")
