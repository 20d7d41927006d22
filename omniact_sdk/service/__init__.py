"""``omniact serve``: one deployment kept up as a long-running service.

- :mod:`.core`: the :class:`Service` (queue, cancel, e-stop, readiness, retention); no web framework.
- :mod:`.app`: the FastAPI app (needs the ``serve`` extra: ``pip install 'omniact-sdk[serve]'``).
- :mod:`.server`: binding, uvicorn, signals, sd_notify.
- ``console/``: the web console (plain HTML and JS, served at ``/``).

See docs/service.md.
"""

from .settings import ServeSettings

__all__ = ["ServeSettings"]
