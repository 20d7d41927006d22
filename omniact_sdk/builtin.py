"""Skills every deployment has, registered by the core itself (plugin ``core``).

``speak`` and ``send_agent_message`` deliver text through an output channel that
the runtime puts in ``ctx.resources["speech_out"]`` / ``["agent_messages"]``
(a TTS engine, a terminal, a test list); without one the text is logged.
"""

from __future__ import annotations

from typing import Any, Callable

from pydantic import Field

from .actions import ActionType, Domain, ResultCode, SkillResult
from .plugins import hookimpl
from .skills import Skill, SkillContext, SkillParams


class SpeakParams(SkillParams):
    message: str = Field(min_length=1, max_length=2000, description="What to say to the user.")


class Speak(Skill):
    """Say a short message to the user: the final report, a clarification or an
    essential status or error. Report only what was observed."""

    name = "speak"
    action_type = ActionType.TALK
    domain = Domain.CYBER
    Params = SpeakParams
    examples = (
        'say <hello to everyone>',
        'announce that <dinner is ready>',
        'tell everyone <good night>',
    )
    sentences = ("(say|announce) {message}",)

    def execute(self, params: SpeakParams, ctx: SkillContext) -> SkillResult:
        return _deliver(ctx, "speech_out", params.message, {"message": params.message})


class AgentMessageParams(SkillParams):
    message: str = Field(min_length=1, max_length=2000, description="Text for the other agent.")
    recipient: str = Field(min_length=1, max_length=128, description="Name of the receiving robot or agent.")


class SendAgentMessage(Skill):
    """Send a message to another robot or agent, only when the task requires it."""

    name = "send_agent_message"
    action_type = ActionType.TALK
    domain = Domain.CYBER
    Params = AgentMessageParams
    # The agent nouns stay outside <...>: they are the skill's own words, evidence that a
    # message is for a machine ("tell the kitchen robot that ...") and not for a person.
    examples = (
        'send a message to the <cleaning> robot saying <the kitchen is free>',
        'tell the <delivery> robot that <the parcel is ready>',
        'let the arm agent know that <the tray is loaded>',
        'message the <kitchen> bot saying <dinner starts at six>',
    )
    sentences = (
        "send [a] message to {recipient} (saying|that) {message}",
        "message {recipient} (saying|that) {message}",
    )

    def execute(self, params: AgentMessageParams, ctx: SkillContext) -> SkillResult:
        payload = {"message": params.message, "recipient": params.recipient}
        return _deliver(ctx, "agent_messages", payload, payload)


def _deliver(ctx: SkillContext, channel: str, item: Any, data: dict[str, Any]) -> SkillResult:
    sink: Callable[[Any], Any] | None = ctx.resources.get(channel)
    if sink is None:
        ctx.logger.info("%s: %s", channel, item)
        return SkillResult(code=ResultCode.OK, message="logged (no output channel configured)", data=data)
    ctx.check_may_act(f"{channel} delivery")
    try:
        sink(item)
    except Exception as exc:  # an output device failing is a result, not a crash
        return SkillResult(code=ResultCode.UNAVAILABLE, message=f"{channel} failed: {exc}", data=data)
    return SkillResult(code=ResultCode.OK, message="delivered", data=data)


@hookimpl
def omniact_register_skills(register: Callable[[Skill], None]) -> None:
    register(Speak())
    register(SendAgentMessage())
