"""ROS 2 Nav2 as an omniact ``MobileBase``: ``NavigateToPose`` goals over
rosbridge v2 (roslibpy), places from a TOML table of map-frame poses
(see docs/nav2.md)."""

__version__ = "0.1.0"
