"""OmniAct simulated hardware in MuJoCo: the paper's UR5e tabletop workspace
(arm, parallel gripper, front/side/wrist cameras, tray, basket, everyday
objects) and a multi-room home with a wheeled base and its camera.

- :class:`~omniact_sim_mujoco.world.SimWorld`: one model + state per scene,
  thread-safe stepping, offscreen rendering, perturbations, the oracle;
- :mod:`~omniact_sim_mujoco.drivers`: HAL drivers ``sim_mujoco.arm`` /
  ``.gripper`` / ``.camera`` / ``.base``;
- :mod:`~omniact_sim_mujoco.strategies`: how the core's ``pick_and_place``,
  ``navigate_to`` and ``get_observation`` run in the simulator;
- :mod:`~omniact_sim_mujoco.scene`: scene descriptions as data, seeded.

Importing the package does no I/O and imports neither mujoco nor numpy.
"""

from __future__ import annotations

__version__ = "0.1.0"
