"""omniact-web-tools: the OmniAct paper's twelve API tools.

Each tool is its own entry point in the ``omniact`` group
(``web_tools.<tool name>``), so a deployment can block or replace any one of
them. Every tool has an offline provider backed by small data files shipped in
this package (the default, so a demo or an appliance without internet answers
deterministically) and a provider for a real, self-hostable HTTP service.
Importing this package does no I/O.
"""

from __future__ import annotations

__version__ = "0.1.0"

#: The twelve tools, in the order of the docs.
TOOL_NAMES: tuple[str, ...] = (
    "web_search",
    "query_weather_api",
    "get_checklist",
    "delivery_status",
    "calendar_events",
    "shopping_list",
    "home_state",
    "send_notification",
    "news_headlines",
    "encyclopedia_summary",
    "geocode",
    "current_time",
)

__all__ = ["TOOL_NAMES", "__version__"]
