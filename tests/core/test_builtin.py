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
