"""One module per tool; each module is one ``omniact`` entry point and registers exactly one skill."""
