"""``get_checklist(name)``: the steps of a named checklist, from a Vikunja
project (one project per checklist, one task per step) or offline data."""

from __future__ import annotations

from typing import Any, Callable, Optional, Union

from pydantic import Field

from omniact_sdk.actions import ResultCode
from omniact_sdk.errors import SkillFailure
from omniact_sdk.plugins import hookimpl
from omniact_sdk.skills import Skill, SkillParams

from ..base import ResultModel, ToolEnv, WebTool, WireModel, parse_wire
from ..offline import best_match, not_found
from ..settings import ToolSettings
from ..spoken import join_whole


class Params(SkillParams):
    name: str = Field(min_length=1, max_length=200, description="Which checklist, e.g. 'organizing the dishes'.")


class Item(ResultModel):
    position: int
    text: str
    done: bool


class Result(ResultModel):
    name: str
    items: list[Item]
    remaining: int


class Settings(ToolSettings):
    max_items: int = Field(default=100, ge=1, le=500)


class _View(WireModel):
    id: int
    view_kind: Union[str, int, None] = None


class _Project(WireModel):
    id: int
    title: str
    views: Optional[list[_View]] = None


class _Task(WireModel):
    id: int
    title: str
    done: bool = False
    position: float = 0.0
    index: int = 0


def _result(name: str, items: list[Item]) -> Result:
    if not items:  # the list exists but has no steps: nothing to follow, so not an OK
        raise SkillFailure(ResultCode.NOT_FOUND, f"the checklist {name!r} has no steps", reason="empty_checklist",
                           name=name)
    return Result(name=name, items=items, remaining=sum(not i.done for i in items))


class GetChecklist(WebTool):
    """Read a named checklist (e.g. the simple steps for organizing the dishes):
    its steps in order and which are done."""

    name = "get_checklist"
    informational = True
    source_label = "the checklist"
    Params = Params
    Result = Result
    Settings = Settings
    service = "vikunja"
    examples = (
        'read me the <bedtime> checklist',
        'what are the steps for <cleaning the kitchen>',
        'show the checklist for <packing>',
        "what's on the <morning routine> list",
        'go through the <watering> checklist with me',
        'which steps are left on the <laundry> checklist',
    )
    sentences = (
        "(check|get|show|read) [me] the [simple] steps (for|of|to) {name}",
        "(get|show|read|open) [me] [the] {name} checklist",
        "(get|show|read|open) [me] [the] checklist (for|of) {name}",
        "what are the [simple] steps (for|of|to) {name}",
    )

    def online(self, params: Params, env: ToolEnv) -> Result:
        s: Settings = env.settings  # type: ignore[assignment]
        http = env.http()
        api = f"{env.url()}/api/v1"
        key = env.api_key()
        headers = {"Authorization": f"Bearer {key}"} if key else {}
        resp = http.get(f"{api}/projects", params={"s": params.name, "per_page": 50}, headers=headers)
        projects = parse_wire(list[_Project], resp.json(), "Vikunja projects")
        by_title = {p.title: p for p in projects}
        title = best_match(params.name, {t: [] for t in by_title})
        if title is None:
            raise not_found("checklist (Vikunja project)", params.name, by_title)
        project = by_title[title]
        list_view = next((v for v in project.views or [] if v.view_kind in ("list", 0)), None)
        path = (f"{api}/projects/{project.id}/views/{list_view.id}/tasks" if list_view is not None
                else f"{api}/projects/{project.id}/tasks")
        resp = http.get(path, params={"per_page": s.max_items}, headers=headers)
        tasks = parse_wire(list[_Task], resp.json(), "Vikunja tasks")
        tasks.sort(key=lambda t: (t.position, t.index, t.id))
        return _result(project.title, [Item(position=i, text=t.title, done=t.done) for i, t in enumerate(tasks, 1)])

    def offline(self, params: Params, env: ToolEnv) -> Result:
        lists = {c["name"]: c for c in env.data("checklists")["checklists"]}
        key = best_match(params.name, {n: c.get("aliases", []) for n, c in lists.items()})
        if key is None:
            raise not_found("checklist", params.name, lists)
        return _result(key, [Item(position=i, text=t, done=False) for i, t in enumerate(lists[key]["items"], 1)])

    def result_message(self, result: Result) -> str:
        steps = [f"{i.position}. {i.text}" + (" (done)" if i.done else "") for i in result.items]
        return join_whole(steps, lead=f"{result.name[0].upper()}{result.name[1:]}: ", sep="; ", last="; ",
                          more="more steps")


@hookimpl
def omniact_register_skills(register: Callable[[Skill], Any]) -> None:
    register(GetChecklist())
