"""One module per device skill; each is its own ``omniact`` entry point."""
