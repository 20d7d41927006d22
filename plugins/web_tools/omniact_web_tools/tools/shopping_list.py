"""``shopping_list(action, item)``: read, add to or remove from a Grocy shopping
list, or an in-memory list offline (seeded from data, kept per deployment).

Only the reads are retried: adding twice would put an item on the list twice.
"""

from __future__ import annotations

import threading
from typing import Any, Callable, Literal, Optional

from pydantic import Field, model_validator

from omniact_sdk.plugins import hookimpl
from omniact_sdk.skills import Skill, SkillParams

from ..base import ResultModel, ToolEnv, WebTool, WireModel, parse_wire
from ..offline import best_match, not_found
from ..safe_http import SafeHttpClient
from ..settings import ToolSettings
from ..spoken import join_whole


class Params(SkillParams):
    action: Literal["list", "add", "remove"] = Field(description="list the items, add one, or remove one.")
    # Groceries are free text, not objects the robots can see.
    item: Optional[str] = Field(default=None, max_length=200, description="The item to add or remove.",
                                json_schema_extra={"vocabulary": []})

    @model_validator(mode="after")
    def _item_needed(self) -> "Params":
        if self.action != "list" and not (self.item or "").strip():
            raise ValueError(f"action {self.action!r} needs an item")
        return self


class Entry(ResultModel):
    name: str
    amount: float
    done: bool


class Result(ResultModel):
    action: str
    item: Optional[str]
    items: list[Entry]


class Settings(ToolSettings):
    shopping_list_id: int = Field(default=1, ge=1, description="Grocy shopping list id")


class _Row(WireModel):
    id: int
    product_id: Optional[int] = None
    note: Optional[str] = None
    amount: float = 1
    shopping_list_id: int = 1
    done: Any = 0


class _Product(WireModel):
    id: int
    name: str


class _Created(WireModel):
    created_object_id: int


class _Grocy:
    """The few Grocy REST calls this tool needs."""

    def __init__(self, env: ToolEnv) -> None:
        s: Settings = env.settings  # type: ignore[assignment]
        self.list_id = s.shopping_list_id
        self.api = f"{env.url()}/api"
        key = env.api_key()
        self.headers = {"GROCY-API-KEY": key} if key else {}
        self.http: SafeHttpClient = env.http()

    def products(self) -> dict[int, str]:
        resp = self.http.get(f"{self.api}/objects/products", headers=self.headers)
        return {p.id: p.name for p in parse_wire(list[_Product], resp.json(), "Grocy products")}

    def rows(self) -> list[_Row]:
        resp = self.http.get(f"{self.api}/objects/shopping_list", headers=self.headers,
                             params={"query[]": f"shopping_list_id={self.list_id}"})
        rows = parse_wire(list[_Row], resp.json(), "Grocy shopping list")
        return [r for r in rows if r.shopping_list_id == self.list_id]

    def entries(self, rows: list[_Row], products: dict[int, str]) -> list[tuple[int, Entry]]:
        out = []
        for r in rows:
            name = products.get(r.product_id, "") if r.product_id is not None else ""
            out.append((r.id, Entry(name=name or (r.note or "").strip() or f"item {r.id}", amount=r.amount,
                                    done=str(r.done) in ("1", "True", "true"))))
        return out


class _OfflineList:
    def __init__(self, items: list[dict[str, Any]]) -> None:
        self.items = items
        self.lock = threading.Lock()


class ShoppingList(WebTool):
    """Read the shopping list, or add or remove an item."""

    name = "shopping_list"
    Params = Params
    Result = Result
    Settings = Settings
    service = "grocy"
    examples = (
        "what's on my shopping list|action=list",
        'read me the groceries list|action=list',
        'what do I need to buy|action=list',
        'add <oat milk> to the shopping list|action=add',
        'put <bananas> on the grocery list|action=add',
        "we're out of <coffee>, add it to the list|action=add",
        'I need to buy <batteries>|action=add',
        'remove <eggs> from the shopping list|action=remove',
        'cross <butter> off the list|action=remove',
        "we don't need <milk> anymore, take it off the list|action=remove",
    )
    sentences = (
        "(what is|what's) on [my|the] shopping list|action=list",
        "(read|show) [me] [my|the] shopping list|action=list",
        "add {item} to [my|the] shopping list|action=add",
        "(put|write) {item} on [my|the] shopping list|action=add",
        "(remove|delete|take) {item} (from|off) [my|the] shopping list|action=remove",
    )

    def online(self, params: Params, env: ToolEnv) -> Result:
        g = _Grocy(env)
        products = g.products()
        if params.action == "add":
            item = (params.item or "").strip()
            pid = best_match(item, {str(i): [n] for i, n in products.items()}, threshold=1.0)
            body: dict[str, Any] = {"amount": 1, "shopping_list_id": g.list_id}
            body.update({"product_id": int(pid)} if pid is not None else {"note": item})
            resp = g.http.request("POST", f"{g.api}/objects/shopping_list", headers=g.headers, json_body=body)
            parse_wire(_Created, resp.json(), "Grocy")
        elif params.action == "remove":
            entries = g.entries(g.rows(), products)
            key = best_match(params.item or "", {str(rid): [e.name] for rid, e in entries})
            if key is None:
                raise not_found("shopping-list item", params.item or "", [e.name for _, e in entries])
            g.http.request("DELETE", f"{g.api}/objects/shopping_list/{int(key)}", headers=g.headers)
        items = [e for _, e in g.entries(g.rows(), products)]
        return Result(action=params.action, item=params.item, items=items)

    def offline(self, params: Params, env: ToolEnv) -> Result:
        store = env.resource("state", lambda: _OfflineList(env.data("shopping_list")["items"]))
        state = store.items
        item = (params.item or "").strip()
        with store.lock:  # two concurrent calls must not lose an update
            names = {str(i): [e["name"]] for i, e in enumerate(state)}
            hit = best_match(item, names) if item else None
            if params.action == "add":
                if hit is not None:
                    state[int(hit)]["amount"] += 1
                else:
                    state.append({"name": item, "amount": 1})
            elif params.action == "remove":
                if hit is None:
                    raise not_found("shopping-list item", item, [e["name"] for e in state])
                del state[int(hit)]
            items = [Entry(name=e["name"], amount=e["amount"], done=False) for e in state]
        return Result(action=params.action, item=params.item, items=items)

    def result_message(self, result: Result) -> str:
        entries = [f"{e.name}" + (f" x{e.amount:g}" if e.amount != 1 else "") for e in result.items]
        listed = join_whole(entries, lead="The shopping list has ") + "." if entries else "The shopping list is empty."
        if result.action == "add":
            return f"Added {result.item}. {listed}"
        if result.action == "remove":
            return f"Removed {result.item}. {listed}"
        return listed


@hookimpl
def omniact_register_skills(register: Callable[[Skill], Any]) -> None:
    register(ShoppingList())
