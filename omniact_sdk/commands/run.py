"""``omniact run``: one request, end to end, on a deployment."""

from __future__ import annotations

import argparse
import json
import sys
from typing import TYPE_CHECKING, Mapping, Sequence

from ._common import add_config_argument

if TYPE_CHECKING:
    from ..skills import SkillRegistry

HELP = "run one request end to end (plan, execute, verify) and write a run folder"


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("request", nargs="?", help="what to do, in words (or use --speech)")
    add_config_argument(parser)
    parser.set_defaults(config="embedded")
    parser.add_argument("--speech", metavar="WAV", help="take the request from a WAV recording (offline ASR)")
    parser.add_argument("--say", metavar="DIR", help="speak the agent's messages to WAV files in DIR (espeak-ng)")
    parser.add_argument("--planner", help="planner name (default: the deployment's)")
    parser.add_argument("--no-monitor", action="store_true", help="run physical actions without visual supervision")
    parser.add_argument("--memory", choices=["sqlite", "memory"], help="memory backend (default: the deployment's)")
    parser.add_argument("--runs-dir", metavar="DIR", help="where run folders go (default: $OMNIACT_RUNS_DIR or "
                                                          "~/.local/share/omniact/runs)")
    parser.add_argument("--max-steps", type=int, default=30)
    parser.add_argument("--report", action="store_true", help="also write the HTML report of the run")
    parser.add_argument("--json", action="store_true", help="print the result as JSON at the end")


def transcribe(path: str, registry: "SkillRegistry", world: Mapping[str, Sequence[str]]) -> str:
    """Offline ASR with a grammar built from the deployment's skills and names:
    what the intent planner can understand is what the recogniser listens for."""
    from ..speech.asr import PocketsphinxRecognizer

    recognizer = PocketsphinxRecognizer.for_planner(registry, world)
    return recognizer.transcribe_wav(path).text


def run(args: argparse.Namespace) -> int:
    from ..config import load_deployment
    from ..errors import ConfigError
    from ..session import Session
    from ..live import LivePrinter
    from ..signals import stop_on_signals

    if not args.request and not args.speech:
        raise ConfigError("give a REQUEST or --speech WAV")
    deployment = load_deployment(args.config)
    memory = None
    if args.memory and args.memory != deployment.memory.backend:  # the file's options are for its own backend
        memory = {"backend": args.memory, "options": {}}
    printer = LivePrinter(sys.stderr if args.json else sys.stdout)
    with Session(deployment, planner=args.planner, monitor=not args.no_monitor, memory=memory,
                 runs_root=args.runs_dir, on_event=printer, max_steps=args.max_steps) as session:
        for conflict in session.runtime.host.conflicts:
            print(f"omniact run: skill conflict: {conflict}", file=sys.stderr)
        if args.say:
            from ..speech import speech_out

            session.runtime.resources["speech_out"] = speech_out(args.say)
        request = args.request
        if args.speech:
            request = transcribe(args.speech, session.runtime.registry, session.runtime.world_names())
            print(f"heard: {request!r}", file=sys.stderr if args.json else sys.stdout)
            if not request.strip():
                raise ConfigError(f"nothing was recognised in {args.speech}")
        assert session.executor is not None
        with stop_on_signals(session.executor.emergency_stop) as signals:
            result = session.handle(request)
    if args.report and result.run_dir:
        from ..report import write_report

        html = write_report(result.run_dir)
        print(f"report: {html}", file=sys.stderr if args.json else sys.stdout)
    if args.json:
        print(json.dumps({"request": result.request, "outcome": result.outcome, "final_report": result.final_report,
                          "question": result.question, "steps": result.steps, "run_dir": result.run_dir,
                          "error": result.error}, indent=2))
    else:
        print(f"run folder: {result.run_dir}")
    if signals.exit_code is not None:
        return signals.exit_code
    return 0 if result.outcome in ("done", "needs_human") else 1
