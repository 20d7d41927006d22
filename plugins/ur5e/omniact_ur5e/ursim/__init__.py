"""A UR e-Series controller emulator ("our URSim for CI") that the real,
unmodified ur_rtde client connects to and drives: RTDE v2 (30004), the
dashboard server (29999), the script ports (30001-30003) running a
re-implementation of ur_rtde's control script, the controller's safety
semantics and the Robotiq URCap socket (63352). Start it with
``omniact-ursim`` or :func:`omniact_ur5e.ursim.launch.start_ursim`.
"""
