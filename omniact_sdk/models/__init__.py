"""Model clients: OpenAI-compatible chat completions with images.

Registered as the ``openai`` model client by the built-in planners plugin;
``OpenAIChatClient(**options)`` is the factory.
"""

from .errors import ModelError, ModelTimeoutError, ModelUnavailableError
from .images import encode_png, image_data_url
from .openai_chat import (
    ChatCompletion,
    OpenAIChatClient,
    Usage,
    assistant_message,
    system_message,
    user_message,
)

__all__ = [
    "ChatCompletion",
    "ModelError",
    "ModelTimeoutError",
    "ModelUnavailableError",
    "OpenAIChatClient",
    "Usage",
    "assistant_message",
    "encode_png",
    "image_data_url",
    "system_message",
    "user_message",
]
