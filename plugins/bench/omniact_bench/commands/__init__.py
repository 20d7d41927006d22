"""``omniact demo`` and ``omniact bench``, registered through ``omniact_register_commands``."""
