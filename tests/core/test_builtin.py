"""The core's own skills deliver through the runtime's output channels."""

from omniact_sdk.actions import ResultCode
from omniact_sdk.builtin import SendAgentMessage, Speak
from omniact_sdk.skills import SkillContext


def test_speak_without_channel_logs_and_succeeds():
    result = Speak().execute(Speak.Params(message="The umbrella is at the entrance."), SkillContext())
    assert result.code is ResultCode.OK and result.data == {"message": "The umbrella is at the entrance."}


def test_speak_delivers_to_channel_and_reports_channel_failure():
    said = []
    ok = Speak().execute(Speak.Params(message="hi"), SkillContext(resources={"speech_out": said.append}))
    assert ok.code is ResultCode.OK and said == ["hi"]

    def broken(_):
        raise OSError("no audio device")

    bad = Speak().execute(Speak.Params(message="hi"), SkillContext(resources={"speech_out": broken}))
    assert bad.code is ResultCode.UNAVAILABLE and "no audio device" in bad.message


def test_agent_message_payload():
    sent = []
    result = SendAgentMessage().execute(SendAgentMessage.Params(message="bring the cup", recipient="ur5e"),
                                        SkillContext(resources={"agent_messages": sent.append}))
    assert result.ok and sent == [{"message": "bring the cup", "recipient": "ur5e"}]


def test_a_skill_failure_becomes_its_result_in_the_executor():
    """One core exception carries a result code out of any skill (no plugin invents its own)."""
    from omniact_sdk.actions import ActionType, Domain, ResultCode
    from omniact_sdk.engine import Executor
    from omniact_sdk.errors import SkillFailure
    from omniact_sdk.skills import Skill, SkillParams, SkillRegistry

    class Deep(Skill):
        """Fails deep inside, as a driver or provider would."""
        name = "deep"
        action_type = ActionType.TOOL
        domain = Domain.CYBER
        Params = SkillParams

        def execute(self, params, ctx):
            raise SkillFailure(ResultCode.UNAVAILABLE, "the service is down", reason="http_status", status=503)

    failure = SkillFailure(ResultCode.TIMEOUT, "no echo", device="lamp")
    assert failure.to_result().model_dump()["data"] == {"device": "lamp"}
    reg = SkillRegistry()
    reg.register(Deep())
    step = reg.validate_step({"next_step": {"action": "deep", "parameters": {}}})
    with Executor() as ex:
        result = ex.execute(step).outcomes[0].result
    assert (result.code, result.message, result.data) == (ResultCode.UNAVAILABLE, "the service is down",
                                                           {"reason": "http_status", "status": 503})
