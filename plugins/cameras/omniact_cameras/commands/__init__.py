"""``omniact calibrate``."""
