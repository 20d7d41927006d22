"""UR5e arm and Robotiq 2F-85 gripper drivers for omniact-sdk's HAL."""

__version__ = "0.1.0"
