"""The offline intent planner: sentence templates instead of a model, closed
loop over the executor's feedback.

Per request: split into clauses, match each to a skill call, ask the user about
any clause it cannot match or fill. Per round: read the last feedback; retry a
failed physical step (re-observing first) up to ``max_retries``; give up on
what cannot be done and skip the observations that depended on it; end with a
spoken report built from the observations."""

from __future__ import annotations

import logging
from dataclasses import dataclass, field
from typing import TYPE_CHECKING, Any, Mapping, Optional, Sequence

from ...actions import ActionType, PlannerStep, ResultCode, SkillCall, StepAnalysis, StepFeedback
from ..world import names_of
from .clauses import join_atoms, split_atoms
from .matcher import REPORT_SENTENCES, ClauseMatch, IntentMatcher, Unmatched
from .report import ItemRecord, compose_report, describe_item, is_informational, is_physical
from .resolve import BoundIntent, Question, bind
from .semantic import SemanticParser
from .understand import MAX_REQUEST_CHARS, clean_request, needs_drive, reorder, understand

if TYPE_CHECKING:
    from ...skills import Skill, SkillRegistry
    from ..base import PlanningContext

log = logging.getLogger("omniact.planners.intent")

#: Result codes of a physical step worth another attempt (transient or recoverable).
RETRYABLE = frozenset({ResultCode.FAILED, ResultCode.PREEMPTED, ResultCode.TIMEOUT, ResultCode.MISMATCH,
                       ResultCode.ERROR})
# A device that missed or garbled one command usually takes the same command again.
CYBER_RETRYABLE = frozenset({ResultCode.TIMEOUT, ResultCode.MISMATCH})
#: Values for required parameters no clause mentions (a skill's own defaults always stand).
DEFAULTS: dict[str, Any] = {"with_item": "none", "pick_and_place.source": "table"}
REPORT_POLICIES = ("auto", "requested", "always", "never")


@dataclass
class Plan:
    """A parsed request: the calls in order, questions, whether a report was asked for."""

    request: str
    items: list[ItemRecord] = field(default_factory=list)
    questions: list[Question] = field(default_factory=list)
    report_requested: bool = False

    @property
    def calls(self) -> list[SkillCall]:
        return [i.call for i in self.items]


class IntentPlanner:
    """Planner ``intent``: no model, templates from the skills' ``sentences``.

    ``world`` is used when the planning context has none; ``defaults`` fills
    parameters no clause mentions (``"with_item"`` or ``"pick_and_place.source"``);
    ``report`` is when to speak a final report: ``auto`` (when asked, when
    something was observed or queried, or when something failed),
    ``requested``, ``always`` or ``never``.
    """

    name = "intent"

    def __init__(self, *, world: Optional[Mapping[str, Sequence[str]]] = None, max_retries: int = 2,
                 defaults: Optional[Mapping[str, Any]] = None, report: str = "auto", reobserve: bool = True,
                 report_sentences: Sequence[str] = REPORT_SENTENCES, cyber_retries: int = 1,
                 understanding: str = "meaning", threshold: float = 0.42, encoder: Any = None) -> None:
        if understanding not in ("meaning", "templates"):
            raise ValueError(f"understanding must be 'meaning' or 'templates', not {understanding!r}")
        self.understanding = understanding
        self.threshold = threshold
        self._encoder = encoder
        self._semantic: dict[tuple[int, int, str], SemanticParser] = {}
        self._indexes: dict[tuple[int, int, str], Any] = {}
        if report not in REPORT_POLICIES:
            raise ValueError(f"report must be one of {', '.join(REPORT_POLICIES)}, not {report!r}")
        if max_retries < 0:
            raise ValueError("max_retries must be >= 0")
        self.world = {k: list(v) for k, v in (world or {}).items()}  # usually the context brings the names
        self.max_retries = max_retries
        self.cyber_retries = max(0, cyber_retries)
        self.defaults = {**DEFAULTS, **dict(defaults or {})}
        self.report_policy = report
        self.reobserve = reobserve
        self.report_sentences = tuple(report_sentences)
        self._matchers: dict[tuple[int, int, str], IntentMatcher] = {}
        self.reset()

    # -- matching ----------------------------------------------------------
    def matcher(self, registry: "SkillRegistry", world: Optional[Mapping[str, Sequence[str]]] = None) -> IntentMatcher:
        """The compiled matcher for this registry and world (cached)."""
        w = {k: list(v) for k, v in (world or self.world).items()}
        key = (id(registry), len(registry), repr(sorted(w.items())))
        m = self._matchers.get(key)
        if m is None:
            m = IntentMatcher(registry, w, report_sentences=self.report_sentences)
            if len(self._matchers) > 8:
                self._matchers.clear()
            self._matchers[key] = m
        return m

    def semantic(self, registry: "SkillRegistry",
                 world: Optional[Mapping[str, Sequence[str]]] = None) -> Optional[SemanticParser]:
        """The meaning parser for this registry and world (cached); None with ``understanding="templates"``."""
        if self.understanding == "templates":
            return None
        try:
            import numpy  # noqa: F401  (the nlu extra)
        except ImportError:
            log.warning("intent planner: NumPy is not installed (pip install 'omniact-sdk[nlu]'); "
                        "understanding falls back to the sentence templates")
            self.understanding = "templates"
            return None
        w = {k: list(v) for k, v in (world or self.world).items()}
        key = (id(registry), len(registry), repr(sorted(w.items())))
        p = self._semantic.get(key)
        if p is None:
            from ...nlu.encoder import default_encoder

            encoder = self._encoder or default_encoder()
            index = self._indexes.get((id(registry), len(registry), encoder.name))
            p = SemanticParser(registry, w, encoder, threshold=self.threshold, index=index)
            self._indexes[(id(registry), len(registry), encoder.name)] = p.index
            if len(self._semantic) > 8:
                self._semantic.clear()
            self._semantic[key] = p
        return p

    def parse(self, request: str, registry: "SkillRegistry",
              world: Optional[Mapping[str, Sequence[str]]] = None) -> Plan:
        """Request -> plan (no execution, no state)."""
        matcher = self.matcher(registry, world)
        semantic = self.semantic(registry, world)
        plan = Plan(request=request)
        text = clean_request(request)
        if not text:
            plan.questions.append(Question(request, "I did not hear a request. What should I do?"))
            return plan
        if len(text) > MAX_REQUEST_CHARS:
            plan.questions.append(Question(text[:80], f"That request is {len(text)} characters long; I take at most "
                                                      f"{MAX_REQUEST_CHARS}. Could you say it in a few sentences?"))
            return plan
        atoms = split_atoms(reorder(text))
        segments = matcher.segment(atoms)
        atoms_of: dict[int, list[Any]] = {}
        pointer = 0
        for i, seg in enumerate(segments):
            if isinstance(seg, Unmatched):
                k = next((k for k in range(pointer, len(atoms)) if atoms[k].text == seg.text), None)
                if k is not None:
                    atoms_of[i] = [atoms[k]]
                    pointer = k + 1
            else:  # the atoms a template match joined, should the joined reading not hold
                j = next((j for j in range(pointer + 1, len(atoms) + 1)
                          if join_atoms(list(atoms[pointer:j])) == seg.text), None)
                if j is not None:
                    atoms_of[i] = list(atoms[pointer:j])
                    pointer = j
        for u in understand(segments, atoms_of, matcher, semantic):
            if u.question:
                plan.questions.append(Question(u.text, u.question))
            elif u.report:
                plan.report_requested = True
            for seg in u.matches:
                assert seg.skill is not None
                bound = bind(seg, registry, matcher.fields[seg.skill.name], self.defaults)
                if isinstance(bound, Question):
                    plan.questions.append(bound)
                    continue
                instances = _each_instance(bound, seg.slot_text, matcher.world) if not seg.template.startswith(
                    "meaning:") else [bound]
                for b in instances:
                    self._drive_first(plan, b, registry, semantic)
                    plan.items.append(_record(b))
        _drop_repeats(plan)
        if not plan.items and not plan.questions and not plan.report_requested:
            plan.questions.append(Question(request, f"I did not understand \"{request}\". What should I do?"))
        return plan

    def _routine_instead(self, context: "PlanningContext") -> None:
        """A request the parse would ask about, read only as a look-up, or read as part of
        what a routine does, may be a phrase the user gave a meaning ("movie night"): then
        the routine's calls are the plan."""
        plan = self._plan
        routine = context.extra.get("routine")
        if plan is None or not callable(routine):
            return
        acting = [i for i in plan.items if not is_informational(i.skill)]
        calls = routine(context.request, sure=not plan.questions)
        if not calls or (not plan.questions and not {i.skill.name for i in acting} <= {n for n, _ in calls}):
            return  # a request read as acting keeps its reading, unless the routine does that and more
        matcher = self.matcher(context.registry, self._world)
        new = Plan(request=plan.request, report_requested=plan.report_requested)
        for name, params in calls:
            skill = context.registry.get(name)
            if skill is None:
                return
            match = ClauseMatch(text=context.request, skill=skill, slots=dict(params), slot_text={},
                                wildcards=(), template="routine")
            bound = bind(match, context.registry, matcher.fields[name], self.defaults)
            if isinstance(bound, Question):
                return  # a routine that no longer fits the skills: keep the question
            new.items.append(_record(bound))
        log.info("intent planner: %r read as a routine of %d call(s)", context.request, len(new.items))
        self._plan = new

    def _drive_first(self, plan: Plan, bound: BoundIntent, registry: "SkillRegistry",
                     semantic: Optional[SemanticParser]) -> None:
        """A look at something in the home needs the base there first."""
        if semantic is None or ActionType(bound.skill.action_type) is not ActionType.SENSE:
            return
        found = semantic.drive_skill()
        if found is None:
            return
        drive, slot = found
        place, explicit = needs_drive(bound.call.parameters, bound.clause, semantic)
        if not place:
            return
        if plan.items and plan.items[-1].skill.name == drive.name:
            return  # "go to the living room and check whether the remote is on the sofa": look from there
        last_drive = next((i for i in reversed(plan.items) if i.skill.name == drive.name), None)
        last_act = next((i for i in reversed(plan.items) if ActionType(i.skill.action_type) is ActionType.ACT), None)
        if last_drive is not None and str(last_drive.call.parameters.get(slot, "")).lower() == place.lower():
            return
        if not explicit and (last_drive is not None or last_act is not None):
            return  # "go to the kitchen and see if the cup is there": already where the user sent it
        params = {slot: place}
        for name, spec in semantic.fields[drive.name].items():
            if name != slot and not spec.required and name in self.defaults:
                params[name] = self.defaults[name]
        call = SkillCall(action=drive.name, action_type=ActionType(drive.action_type), parameters=params,
                         agent=drive.agent)
        plan.items.append(ItemRecord(clause=bound.clause, skill=drive, call=call))

    # -- the loop ----------------------------------------------------------
    def reset(self) -> None:
        self._plan: Optional[Plan] = None
        self._request: Optional[str] = None
        self._cursor = 0
        self._awaiting: Optional[tuple[str, int]] = None  # ("call" | "reobserve" | "report", item index)
        self._seen = 0  # len(history) when the awaited step was emitted
        self._retry: Optional[int] = None  # item index to retry
        self._reobserved = False
        self._reported = False
        self._location = ""
        self._world: dict[str, list[str]] = {}
        self._observations: list[Any] = []

    @property
    def plan(self) -> Optional[Plan]:
        return self._plan

    def next_step(self, context: "PlanningContext") -> PlannerStep:
        if self._plan is None or context.request != self._request:
            self.reset()
            self._request = context.request
            self._world = {k: list(v) for k, v in (context.world or self.world).items()}
            semantic = self.semantic(context.registry, self._world)
            if semantic is not None:  # the standing instructions the agent's guard holds, for this request
                semantic.standing = context.extra.get("standing")
            try:
                self._plan = self.parse(context.request, context.registry, self._world)
            finally:
                if semantic is not None:
                    semantic.standing = None
            self._routine_instead(context)
        plan = self._plan
        if plan.questions:
            reply = str(context.extra.get("user_reply") or "").strip()
            if reply:
                self._answer(reply, context)
            if plan.questions:
                return self._ask(plan.questions)
        self._absorb(context)
        return self._emit(context)

    def _answer(self, reply: str, context: "PlanningContext") -> None:
        """A user reply replaces the clauses that raised questions."""
        assert self._plan is not None
        extra = self.parse(reply, context.registry, self._world)
        self._plan.items.extend(extra.items)
        self._plan.report_requested |= extra.report_requested
        self._plan.questions = extra.questions

    def _ask(self, questions: list[Question]) -> PlannerStep:
        text = " ".join(q.text for q in questions[:3])
        return PlannerStep(
            current_step_analysis=StepAnalysis(task_progress="nothing executed yet",
                                               next_action_reasoning="the request has clauses I cannot map to a skill"),
            next_step=None, needs_human_input=True, user_question=text)

    def _absorb(self, context: "PlanningContext") -> None:
        if self._awaiting is None:
            return
        kind, index = self._awaiting
        self._awaiting = None
        assert self._plan is not None
        item = self._plan.items[index] if index < len(self._plan.items) else None
        feedback: Optional[StepFeedback] = context.history[-1] if len(context.history) > self._seen else None
        if kind == "report":
            self._reported = True
            return
        if kind == "reobserve":
            if feedback is not None and feedback.outcomes:
                self._observations.append(feedback.outcomes[0])
            return
        assert item is not None
        item.attempts += 1
        if feedback is None:  # the loop gave no feedback: nothing verified
            item.status = "unverified"
            self._cursor = index + 1
            return
        outcome = feedback.outcomes[0] if feedback.outcomes else None
        item.outcome = outcome
        if feedback.ok and outcome is not None:
            item.status = "done"
            if ActionType(item.skill.action_type) is ActionType.ACT and "target_location" in item.call.parameters:
                self._location = str(outcome.result.data.get("location") or item.call.parameters["target_location"])
            self._cursor = index + 1
            self._retry = None
            return
        code = outcome.result.code if outcome is not None else None
        item.error = feedback.error or (outcome.result.message if outcome is not None else "") or (
            code.value if code is not None else "failed")
        if (is_physical(item.skill) and code in RETRYABLE and feedback.error is None
                and item.attempts <= self.max_retries):
            self._retry = index
            self._reobserved = False
            return
        if (not is_physical(item.skill) and code in CYBER_RETRYABLE and feedback.error is None
                and item.attempts <= self.cyber_retries):
            self._retry = index
            self._reobserved = True  # nothing to look at: send the command again
            return
        item.status = "failed"
        self._retry = None
        self._cursor = index + 1
        if ActionType(item.skill.action_type) is ActionType.ACT:
            self._skip_dependents(index)

    def _skip_dependents(self, index: int) -> None:
        """Observations right after a failed physical action would look at the wrong thing."""
        assert self._plan is not None
        failed = self._plan.items[index]
        for later in self._plan.items[index + 1:]:
            if ActionType(later.skill.action_type) is ActionType.ACT:
                break
            if ActionType(later.skill.action_type) is ActionType.SENSE and later.status == "pending":
                later.status = "skipped"
                later.reason = f"I could not {describe_item(failed)}"

    def _emit(self, context: "PlanningContext") -> PlannerStep:
        assert self._plan is not None
        items = self._plan.items
        if self._retry is not None:
            item = items[self._retry]
            observe = _observer(context.registry)
            if self.reobserve and not self._reobserved and observe is not None:
                self._reobserved = True
                return self._send(context, "reobserve", self._retry, self._observe_call(observe, item),
                                  f"{item.skill.name} failed ({item.error}); observing before retry "
                                  f"{item.attempts}/{self.max_retries}")
            return self._send(context, "call", self._retry, item.call,
                              f"retrying {describe_item(item)} (attempt {item.attempts + 1})")
        while self._cursor < len(items) and items[self._cursor].status == "skipped":
            self._cursor += 1
        if self._cursor < len(items):
            item = items[self._cursor]
            item.location = self._location
            return self._send(context, "call", self._cursor, item.call, f"clause \"{item.clause}\"")
        if not self._reported and self._wants_report() and context.registry.find("speak") is not None:
            known = {_norm(n) for e in self._world.get("objects", []) for n in names_of(e)}
            message = compose_report(items, known)
            speak = context.registry.get("speak")
            call = SkillCall(action=speak.name, action_type=ActionType(speak.action_type),
                             parameters={"message": message}, agent=speak.agent)
            return self._send(context, "report", len(items), call, "report what was observed")
        done = sum(i.status == "done" for i in items)
        return PlannerStep(current_step_analysis=StepAnalysis(
            task_progress=f"{done} of {len(items)} steps done", next_action_reasoning="task complete"),
            next_step=None)

    def _wants_report(self) -> bool:
        assert self._plan is not None
        if self.report_policy == "never":
            return False
        if self.report_policy == "always" or self._plan.report_requested:
            return True
        trouble = any(i.status in ("failed", "skipped", "unverified") for i in self._plan.items)
        if self.report_policy == "requested":
            return trouble
        return trouble or any(is_informational(i.skill) for i in self._plan.items)

    def _observe_call(self, observe: Any, item: ItemRecord) -> SkillCall:
        params: dict[str, Any] = {}
        fields = getattr(observe.Params, "model_fields", {})
        if "target" in fields:
            p = item.call.parameters
            target = p.get("item_name") or p.get("target_location") or p.get("target") or p.get("device")
            if target:
                params["target"] = target
        return SkillCall(action=observe.name, action_type=ActionType(observe.action_type), parameters=params,
                         agent=observe.agent)

    def _send(self, context: "PlanningContext", kind: str, index: int, call: SkillCall, why: str) -> PlannerStep:
        self._awaiting = (kind, index)
        self._seen = len(context.history)
        sent = call.model_copy(update={"step_number": context.step_number, "location": self._location or ""})
        assert self._plan is not None
        done = [describe_item(i) for i in self._plan.items if i.status == "done"]
        visual = next((o.state_update for o in reversed(self._observations) if getattr(o, "state_update", "")), "")
        analysis = StepAnalysis(visual_state=visual,
                                task_progress=("done: " + "; ".join(done)) if done else "nothing done yet",
                                next_action_reasoning=why)
        return PlannerStep(current_step_analysis=analysis, next_step=sent)


def _each_instance(bound: BoundIntent, said: Mapping[str, str],
                   world: Mapping[str, Sequence[str]]) -> list[BoundIntent]:
    """"put the bowls into the basket" with two bowls in the world: one call per
    bowl. A plural that names a single object, or a singular, stays one call."""
    from .matcher import plural

    for slot, text in said.items():
        words = text.lower().split()
        while words and words[0] in ("the", "all", "both", "my"):
            words = words[1:]
        phrase = " ".join(words)
        instances: list[str] = []
        for entry in world.get("objects", []):
            names = names_of(entry)
            if any(plural(n.lower()) == phrase for n in names) and names[0] not in instances:
                instances.append(names[0])
        if len(instances) > 1 and slot in bound.call.parameters:
            return [BoundIntent(clause=bound.clause, skill=bound.skill, context=dict(bound.context),
                                call=bound.call.model_copy(update={
                                    "parameters": {**bound.call.parameters, slot: name}}))
                    for name in instances]
    return [bound]


def _record(bound: BoundIntent) -> ItemRecord:
    return ItemRecord(clause=bound.clause, skill=bound.skill, call=bound.call, context=bound.context)


def _norm(name: str) -> str:
    from .report import _norm as norm

    return norm(name)


def _observer(registry: "SkillRegistry") -> Optional["Skill"]:
    """The skill that looks before a retry: a sense action, preferably one that takes a ``target``."""
    senses = [s for s in registry if ActionType(s.action_type) is ActionType.SENSE]
    with_target = [s for s in senses if "target" in getattr(s.Params, "model_fields", {})]
    return (with_target or senses or [None])[0]


def _drop_repeats(plan: Plan) -> None:
    """The same call said twice in one request runs once, where it was said last
    ("Movie night! ... set the house to movie mode, ...": the headline and the step)."""
    def key(item: ItemRecord) -> str:
        return item.call.action + repr(sorted((k, str(v)) for k, v in item.call.parameters.items()))

    last = {key(item): n for n, item in enumerate(plan.items)}
    plan.items = [item for n, item in enumerate(plan.items) if last[key(item)] == n]
