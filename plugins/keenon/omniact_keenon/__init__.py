"""Keenon wheeled service robot as an omniact ``MobileBase``, over a small HTTP
bridge that runs beside the vendor's SDK (see docs/keenon.md)."""

__version__ = "0.1.0"
