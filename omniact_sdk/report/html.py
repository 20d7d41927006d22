"""One self-contained HTML page per run: images inlined as base64, CSS inline,
no script and nothing fetched from anywhere."""

from __future__ import annotations

import base64
import json
import re
from datetime import datetime
from html import escape
from pathlib import Path
from typing import Any, Iterable, Optional

from .run_folder import RunFolder
from .svg import line_chart

__all__ = ["CODE_CLASS", "render_html"]

#: Result code -> colour class (green: done, amber: halted or unconfirmed, red: failed).
CODE_CLASS = {
    "OK": "ok", "PREEMPTED": "warn", "CANCELLED": "warn", "TIMEOUT": "warn", "MISMATCH": "warn",
    "UNAVAILABLE": "warn", "FAILED": "bad", "ERROR": "bad", "REJECTED": "bad", "INVALID": "bad", "NOT_FOUND": "bad",
}
OUTCOME_CLASS = {"done": "ok", "step_limit": "warn", "needs_human": "info", "estop": "bad", "error": "bad",
                 "running": "muted"}
_PHASES = ("before", "during", "after")

CSS = """
body{font:14px/1.45 system-ui,-apple-system,'Segoe UI',Roboto,sans-serif;margin:0;background:#f4f5f7;color:#1d2330}
main{max-width:1180px;margin:0 auto;padding:20px 24px 60px}
h1{font-size:22px;margin:0 0 6px}h2{font-size:17px;margin:28px 0 10px}
.card{background:#fff;border:1px solid #dde1e8;border-radius:8px;padding:14px 16px;margin:10px 0}
.request{font-size:17px;font-weight:600}
.meta{color:#5a6272;font-size:13px}.meta span{margin-right:16px}
.badge{display:inline-block;border-radius:10px;padding:1px 9px;font-size:12px;font-weight:700;
  letter-spacing:.02em;vertical-align:1px}
.ok{background:#dff3e4;color:#17692e}.warn{background:#fff1d6;color:#8a5a00}.bad{background:#fde2e1;color:#a1201b}
.info{background:#e1ecfd;color:#1f4f9a}.muted{background:#eceef2;color:#5a6272}
p.muted{background:none}
.strip{display:flex;flex-wrap:wrap;gap:4px;margin-top:8px}
.strip a{text-decoration:none;font-size:12px;border-radius:4px;padding:2px 7px}
.spoken{font-size:15px;border-left:4px solid #3b6fd8;padding:10px 14px;background:#f3f7ff;border-radius:4px}
.step h3{font-size:15px;margin:0 0 6px}.step .when{color:#5a6272;font-weight:400;font-size:12px;margin-left:8px}
.analysis{color:#394152;font-size:13px;margin:4px 0 8px}.analysis b{color:#1d2330}
.call{border-top:1px solid #eceef2;padding-top:10px;margin-top:10px}
code.skill{font-size:13px;background:#f0f2f6;padding:2px 6px;border-radius:4px}
.msg{margin:6px 0;color:#394152}
.error{background:#fde2e1;color:#a1201b;padding:8px 10px;border-radius:6px;margin:6px 0;white-space:pre-wrap}
.frames{display:flex;flex-wrap:wrap;gap:10px;margin-top:8px}
figure{margin:0;background:#f7f8fa;border:1px solid #e3e6ec;border-radius:6px;padding:6px}
figure img{display:block;width:320px;max-width:100%;height:auto;border-radius:3px}
figcaption{font-size:12px;color:#5a6272;margin-top:4px}
figcaption b{text-transform:uppercase;color:#1d2330;font-size:11px;letter-spacing:.04em}
.verdict{font-size:13px;background:#fafbfc;border:1px solid #e3e6ec;border-radius:6px;padding:8px 10px;margin-top:8px}
.verdict ul{margin:2px 0 2px 18px;padding:0}.verdict dt{font-weight:600;color:#394152}
.verdict dd{margin:0 0 4px 0}
table.score{border-collapse:collapse;margin-top:6px}table.score td{padding:3px 10px 3px 0;vertical-align:top}
.why{color:#5a6272;font-size:12px}
svg.chart{max-width:100%;height:auto}svg .grid{stroke:#e6e8ee}svg .axis{stroke:#8a92a3}
svg .series{fill:none;stroke:#3b6fd8;stroke-width:2}svg .point{fill:#3b6fd8}
svg .tick{font-size:11px;fill:#5a6272}svg .label{font-size:12px;fill:#394152}
details summary{cursor:pointer;color:#3b6fd8;font-size:12px}pre{white-space:pre-wrap;font-size:12px}
"""


def _badge(text: str, cls: str) -> str:
    return f'<span class="badge {cls}">{escape(text)}</span>'


def _code_badge(code: str) -> str:
    return _badge(code or "?", CODE_CLASS.get(code, "muted"))


def _fmt_time(iso: Any) -> str:
    if not iso:
        return "?"
    try:
        return datetime.fromisoformat(str(iso)).strftime("%Y-%m-%d %H:%M:%S")
    except ValueError:
        return str(iso)


def _duration(meta: dict[str, Any]) -> str:
    try:
        a = datetime.fromisoformat(str(meta["started"]))
        b = datetime.fromisoformat(str(meta["finished"]))
    except (KeyError, TypeError, ValueError):
        return ""
    return f"{(b - a).total_seconds():.1f} s"


def _call_text(call: dict[str, Any]) -> str:
    params = call.get("parameters") or {}
    args = ", ".join(f"{k}={json.dumps(v, ensure_ascii=False)}" for k, v in params.items())
    return f"{call.get('action', '?')}({args})"


def _frame_label(ref: str) -> tuple[tuple[int, int], str, str]:
    """(sort key, phase, rest of the name) from a frame reference such as
    ``frames/0003_pick_and_place_before_front.png`` or the executor's
    ``during1_front_000042.jpg`` / ``sensory://front/42#during1``."""
    name = ref.rsplit("#", 1)[-1] if ref.startswith("sensory://") else Path(ref).stem
    name = re.sub(r"^\d+_", "", name)
    for i, phase in enumerate(_PHASES):
        m = re.search(rf"(?:^|_){phase}(\d*)(?:_|$)", name)
        if m:
            rest = (name[:m.start()] + " " + name[m.end():]).replace("_", " ").strip()
            if ref.startswith("sensory://"):
                rest = ref[len("sensory://"):].split("#")[0].split("/")[0]
            index = int(m.group(1)) if m.group(1) else 0
            label = f"{phase} {index + 1}" if m.group(1) else phase
            return (i, index), label, rest
    return (len(_PHASES), 0), "", name.replace("_", " ")


def _frames(run: RunFolder, refs: Iterable[str]) -> str:
    items = sorted(((_frame_label(r), r) for r in refs), key=lambda t: t[0][0])
    out = []
    for (_, phase, rest), ref in items:
        cap = (f"<b>{escape(phase)}</b> " if phase else "") + escape(rest)
        if ref.startswith("sensory://"):
            out.append(f'<figure><div class="why">not saved ({escape(ref)})</div><figcaption>{cap}</figcaption></figure>')
            continue
        path = run.frame_path(ref)
        if path is None:
            out.append(f'<figure><div class="error">frame missing: {escape(ref)}</div><figcaption>{cap}</figcaption></figure>')
            continue
        mime = "image/png" if path.suffix.lower() == ".png" else "image/jpeg"
        data = base64.b64encode(path.read_bytes()).decode("ascii")
        out.append(f'<figure><img alt="{escape(phase or rest)}" src="data:{mime};base64,{data}">'
                   f"<figcaption>{cap}</figcaption></figure>")
    return f'<div class="frames">{"".join(out)}</div>' if out else ""


def _value(v: Any) -> str:
    if isinstance(v, list):
        if not v:
            return '<span class="why">none</span>'
        return "<ul>" + "".join(f"<li>{_value(x)}</li>" for x in v) + "</ul>"
    if isinstance(v, dict):
        return ", ".join(f"{escape(str(k))}: {_value(x)}" for k, x in v.items())
    return escape(str(v))


def _verdict(verdict: Optional[dict[str, Any]]) -> str:
    if not verdict:
        return ""
    flag = ""
    if verdict.get("contradicts_requested_action") or verdict.get("anomaly"):
        flag = " " + _badge("anomaly", "bad")
    elif "contradicts_requested_action" in verdict or "anomaly" in verdict:
        flag = " " + _badge("consistent", "ok")
    conf = verdict.get("confidence")
    head = f"<b>Monitor verdict</b>{flag}" + (f' <span class="why">confidence {escape(str(conf))}</span>' if conf else "")
    rows = "".join(f"<dt>{escape(str(k).replace('_', ' '))}</dt><dd>{_value(v)}</dd>"
                   for k, v in verdict.items() if k not in ("confidence",))
    return f'<div class="verdict">{head}<dl>{rows}</dl></div>'


def _outcome(run: RunFolder, o: dict[str, Any]) -> str:
    call = o.get("call") or {}
    result = o.get("result") or {}
    code = str(result.get("code", ""))
    parts = [f'<div class="call"><code class="skill">{escape(_call_text(call))}</code> {_code_badge(code)}']
    if result.get("message"):
        parts.append(f'<div class="msg">{escape(str(result["message"]))}</div>')
    if o.get("state_update"):
        parts.append(f'<div class="msg"><b>State:</b> {escape(str(o["state_update"]))}</div>')
    parts.append(_frames(run, o.get("frames") or []))
    parts.append(_verdict(o.get("verdict")))
    data = result.get("data")
    if data:
        parts.append("<details><summary>result data</summary><pre>"
                     + escape(json.dumps(data, indent=1, ensure_ascii=False, default=str)[:4000]) + "</pre></details>")
    parts.append("</div>")
    return "".join(parts)


def _worst(step: dict[str, Any]) -> str:
    if step.get("validation_error"):
        return "bad"
    classes = [CODE_CLASS.get(str((o.get("result") or {}).get("code", "")), "muted") for o in step.get("outcomes") or []]
    for c in ("bad", "warn", "ok"):
        if c in classes:
            return c
    return "muted"


def _step(run: RunFolder, step: dict[str, Any], t0: Optional[float]) -> str:
    n = step.get("step_number", "?")
    when = ""
    try:
        a, b = float(step["t_start"]), float(step["t_end"])
        when = f"+{a - (t0 or a):.1f} s, took {b - a:.2f} s"
    except (KeyError, TypeError, ValueError):
        pass
    tokens = step.get("memory_tokens")
    if tokens is not None:
        when += f" · memory context {tokens} tokens"
    ps = step.get("planner_step") or {}
    analysis = ps.get("current_step_analysis") or {}
    lines = [f"<div><b>{escape(label)}:</b> {escape(str(analysis[key]))}</div>"
             for key, label in (("visual_state", "Seen"), ("task_progress", "Progress"),
                                ("next_action_reasoning", "Why")) if analysis.get(key)]
    parts = [f'<section class="card step" id="step-{escape(str(n))}"><h3>Step {escape(str(n))}'
             f'<span class="when">{escape(when)}</span></h3>']
    if lines:
        parts.append(f'<div class="analysis">{"".join(lines)}</div>')
    if ps.get("needs_human_input"):
        parts.append(f'<div class="msg">{_badge("question", "info")} {escape(str(ps.get("user_question") or ""))}</div>')
    if step.get("validation_error"):
        parts.append(f'<div class="error"><b>Rejected by validation:</b> {escape(str(step["validation_error"]))}</div>')
    outcomes = step.get("outcomes") or []
    parts.extend(_outcome(run, o) for o in outcomes)
    if not outcomes and not ps.get("needs_human_input") and not step.get("validation_error"):
        parts.append('<div class="msg why">no call in this step</div>')
    parts.append("</section>")
    return "".join(parts)


def _score(score: Optional[dict[str, Any]]) -> str:
    if not score:
        return ""
    e2e = bool(score.get("e2e"))
    sub = score.get("sub")
    head = (f"{_badge('end-to-end success' if e2e else 'end-to-end failure', 'ok' if e2e else 'bad')} "
            + (f"sub-tasks {float(sub) * 100:.0f}%" if isinstance(sub, (int, float)) else ""))
    rows = []
    for s in score.get("subtasks") or []:
        why = "; ".join(c.get("why", "") for c in s.get("checks") or [] if not c.get("passed"))
        rows.append(f"<tr><td>{_badge('done' if s.get('passed') else 'not done', 'ok' if s.get('passed') else 'bad')}"
                    f"</td><td>{escape(str(s.get('name', '')))}<div class=\"why\">{escape(why)}</div></td></tr>")
    for c in score.get("success") or []:
        if not c.get("passed"):
            rows.append(f"<tr><td>{_badge('end check', 'bad')}</td><td class=\"why\">{escape(str(c.get('why', '')))}</td></tr>")
    task = f' <span class="why">task {escape(str(score.get("task_id", "")))}</span>' if score.get("task_id") else ""
    return (f'<h2>Task score</h2><div class="card">{head}{task}<table class="score">{"".join(rows)}</table></div>')


def render_html(run: RunFolder) -> str:
    meta = run.meta
    steps = run.steps
    outcome = str(meta.get("outcome") or "unknown")
    t0 = next((float(s["t_start"]) for s in steps if isinstance(s.get("t_start"), (int, float))), None)
    info = [f"<span>outcome {_badge(outcome, OUTCOME_CLASS.get(outcome, 'muted'))}</span>",
            f"<span>started {escape(_fmt_time(meta.get('started')))}</span>"]
    if _duration(meta):
        info.append(f"<span>took {escape(_duration(meta))}</span>")
    info.append(f"<span>{len(steps)} step(s)</span>")
    if meta.get("task_id"):
        info.append(f"<span>task {escape(str(meta['task_id']))}</span>")
    config = meta.get("config") or {}
    conf = ", ".join(f"{escape(str(k))}: {escape(json.dumps(v, default=str) if not isinstance(v, str) else v)}"
                     for k, v in config.items()) if isinstance(config, dict) else escape(str(config))
    strip = "".join(f'<a class="{_worst(s)}" href="#step-{escape(str(s.get("step_number", i)))}">'
                    f'{escape(str(s.get("step_number", i)))} {escape(_first_action(s))}</a>'
                    for i, s in enumerate(steps, 1))
    final = meta.get("final_report")
    xs = [float(s.get("step_number") or i) for i, s in enumerate(steps, 1) if isinstance(s.get("memory_tokens"), (int, float))]
    ys = [float(s["memory_tokens"]) for s in steps if isinstance(s.get("memory_tokens"), (int, float))]
    body = [
        f'<main><h1>OmniAct run report</h1><div class="card"><div class="request">{escape(run.request)}</div>',
        f'<div class="meta">{"".join(info)}</div>',
        f'<div class="meta">{conf}</div>' if conf else "",
        f'<div class="strip">{strip}</div></div>' if strip else "</div>",
        "<h2>Final report</h2>",
        f'<div class="spoken">{escape(str(final))}</div>' if final else '<p class="muted">nothing was reported</p>',
        _score(run.score),
        "<h2>Memory context per step</h2>",
        f'<div class="card">{line_chart(xs, ys, x_label="step", y_label="tokens", title="memory context size")}</div>',
        "<h2>Timeline</h2>",
        "".join(_step(run, s, t0) for s in steps) or '<p class="muted">no steps recorded</p>',
        "</main>",
    ]
    title = escape(run.request[:80] or "run")
    return (f'<!DOCTYPE html><html lang="en"><head><meta charset="utf-8"><title>OmniAct run: {title}</title>'
            f'<meta name="viewport" content="width=device-width, initial-scale=1"><style>{CSS}</style></head>'
            f'<body>{"".join(body)}</body></html>\n')


def _first_action(step: dict[str, Any]) -> str:
    outcomes = step.get("outcomes") or []
    if outcomes:
        return str((outcomes[0].get("call") or {}).get("action", ""))
    ps = step.get("planner_step") or {}
    if ps.get("needs_human_input"):
        return "question"
    return "invalid" if step.get("validation_error") else "end"
