"""Keenon wheeled service robot as an omniact ``MobileBase``, over bridge
protocol v2 to a bridge that a Keenon partner writes beside the vendor SDK
(see docs/keenon.md; :mod:`.reference_bridge` is the skeleton)."""

__version__ = "0.2.0"
