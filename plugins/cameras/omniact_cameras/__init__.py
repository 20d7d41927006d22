"""Real cameras for omniact-sdk: HAL ``Camera`` drivers for UVC/V4L2 webcams
(``cameras.uvc``), RTSP and HTTP MJPEG streams (``cameras.stream``) and Intel
RealSense (``cameras.realsense``), camera calibration as OpenCV YAML
(:mod:`.calibration`), ``omniact calibrate``, and the monitor calibration
built from it (:mod:`.scene`). Importing this package opens nothing and
imports neither OpenCV nor PyAV."""

__version__ = "0.1.0"
