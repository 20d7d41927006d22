"""OmniAct task suites and benchmarks, on top of the core, the simulator and the
simulated household:

- :mod:`omniact_bench.tasks`: the task suites as data, run set-up, the runner
  and the evaluator;
- :mod:`omniact_bench.benchmarks`: ``omniact bench NAME`` (one module each);
- ``omniact demo`` and ``omniact bench`` (added through ``omniact_register_commands``);
- the ``embedded`` deployment (``--config embedded``, the default of ``omniact run``).

Importing the package imports neither the simulator nor MQTT.
"""

from __future__ import annotations

__version__ = "0.1.0"
