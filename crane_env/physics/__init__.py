"""The physics core: pure array functions over packed parameters, numba-compiled where hot.

One module per concept, imports running one way (params → rotation, kinematics, actuators,
aerodynamics → dynamics → integrators):

* :mod:`.params` — validated parameter dataclasses and the packed array the compiled code reads;
* :mod:`.rotation` — quaternions and Bryant angles;
* :mod:`.kinematics` — boom-tip position, velocity and acceleration;
* :mod:`.actuators` — rate-limited joint drives and joint limits;
* :mod:`.aerodynamics` — effective area and drag;
* :mod:`.dynamics` — the Newton–Euler right-hand side of the load, tension, energy;
* :mod:`.integrators` — fixed-step RK4 (numba) and adaptive DOP853 (scipy) over that one RHS.

No ``fastmath`` anywhere in the core (nor in the task kernel above it): with LLVM free to fuse
multiplies and adds, a fresh compile and numba's cached code gave trajectories 1e-15 m apart, and so
would CPUs with and without FMA. Strict IEEE arithmetic gives the same bits from both, and from a
build for a generic x86-64 CPU (``tests/test_reproducibility.py``), for a few per cent of the
kernel's speed (README, Environment speed).
"""

from .params import JOINT_NAMES, CraneParams, LoadParams, pack_model

__all__ = ["JOINT_NAMES", "CraneParams", "LoadParams", "pack_model"]
