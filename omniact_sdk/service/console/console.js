// The OmniAct web console: plain JS against the service's own API (no build step).
"use strict";
const $ = (id) => document.getElementById(id);
const token = new URLSearchParams(location.hash.slice(1)).get("token");  // #token=... when one is required
const headers = token ? { Authorization: "Bearer " + token } : {};

async function api(method, path, body) {
  const init = { method, headers: { ...headers } };
  if (body instanceof FormData) init.body = body;
  else if (body !== undefined) { init.body = JSON.stringify(body); init.headers["Content-Type"] = "application/json"; }
  const r = await fetch(path, init);
  const data = await r.json().catch(() => ({}));
  if (!r.ok) throw new Error(data.detail ? JSON.stringify(data.detail) : r.status + " " + r.statusText);
  return data;
}

function say(text, bad) { const m = $("message"); m.textContent = text; m.className = bad ? "bad" : ""; }

function item(kind, text, cls) {
  const li = document.createElement("li");
  li.dataset.kind = kind;
  const k = document.createElement("span"); k.className = "kind"; k.textContent = kind;
  const t = document.createElement("span"); t.textContent = text; if (cls) t.className = cls;
  li.append(k, t);
  $("timeline").prepend(li);
  while ($("timeline").children.length > 300) $("timeline").lastChild.remove();
  return li;
}

function showStep(ev) {
  for (const o of ev.step.outcomes) {
    const li = item("step " + ev.step.step_number, `${o.action}: ${o.code}` + (o.state_update ? ` - ${o.state_update}` : ""),
                    o.code === "OK" ? "OK" : "bad");
    li.classList.add("step");
    if (o.verification) {
      const v = document.createElement("div"); v.className = "verdict";
      const seen = o.verdict && o.verdict.observed_changes ? o.verdict.observed_changes.join("; ") : "";
      v.textContent = `monitor ${o.verification.monitor}: achieved ${o.verification.achieved}` + (seen ? ` (${seen})` : "");
      li.append(v);
    }
    if (o.frames.length) {
      const f = document.createElement("div"); f.className = "frames";
      for (const url of o.frames.slice(0, 6)) { const img = new Image(); img.src = url; img.alt = url.split("/").pop(); f.append(img); }
      li.append(f);
    }
  }
  if (ev.step.memory_tokens !== undefined) $("memory").dataset.tokens = ev.step.memory_tokens;
}

function onEvent(ev) {
  switch (ev.kind) {
    case "queued": item("queued", ev.text); break;
    case "started": item("started", ev.text); break;
    case "agent.call": item("call", ev.text); break;
    case "agent.result": item("result", ev.text, ev.data.code === "OK" ? "OK" : "bad"); break;
    case "agent.question": item("question", ev.text); break;
    case "agent.refused": item("refused", ev.text, "bad"); break;
    case "step": showStep(ev); refreshMemory(); break;
    case "ended": item("ended", ev.outcome + (ev.final_report ? `: "${ev.final_report}"` : "") + (ev.error ? ` (${ev.error})` : ""),
                       ev.outcome === "done" ? "OK" : "bad"); refreshRequests(); break;
    case "estop": item("E-STOP", ev.text, "bad"); showDevices(ev.devices, true); break;
    case "estop_reset": item("reset", "e-stop cleared"); showDevices(ev.devices, false); break;
    case "cancelling": item("cancel", ev.text, "bad"); break;
  }
  if (["ended", "step", "estop", "estop_reset", "started"].includes(ev.kind)) refreshDevices();
}

function showDevices(devices, latched) {
  if (!devices) return;
  const body = $("devices").querySelector("tbody"); body.textContent = "";
  for (const [name, d] of Object.entries(devices)) {
    const tr = document.createElement("tr"); tr.dataset.device = name;
    const a = document.createElement("td"); a.textContent = name;
    const b = document.createElement("td"); b.textContent = d.lifecycle; b.className = "lc-" + d.lifecycle;
    tr.append(a, b); body.append(tr);
  }
  if (latched !== undefined) {
    $("estop").classList.toggle("latched", latched);
    $("reset").hidden = !latched;
    document.body.dataset.estop = latched ? "latched" : "clear";
  }
}

async function refreshDevices() {
  try {
    const d = await api("GET", "/v1/devices");
    $("deployment").textContent = d.deployment;
    showDevices(d.devices, d.estop.latched);
  } catch (e) { say(e.message, true); }
}
async function refreshMemory() {
  try {
    const m = await api("GET", "/v1/memory");
    const tokens = m.last_request_context_tokens;
    $("memory").textContent = `${m.backend}: context ${tokens === null ? "-" : tokens} / ${m.budget_tokens} tokens; ` +
      `${m.stats.events || 0} events, ${m.stats.active_reflections || 0} reflections`;
  } catch (e) { say(e.message, true); }
}
async function refreshRequests() {
  try {
    const r = await api("GET", "/v1/requests?limit=10");
    const ul = $("requests"); ul.textContent = "";
    for (const q of r.requests) {
      const li = document.createElement("li");
      li.textContent = `${q.status}: ${q.text}`;
      if (q.report && q.status !== "running" && q.status !== "queued") {
        const a = document.createElement("a"); a.href = q.report; a.textContent = " report"; a.target = "_blank"; li.append(a);
      }
      ul.append(li);
    }
  } catch (e) { say(e.message, true); }
}
async function refreshReady() {
  try {
    const r = await fetch("/readyz"); const d = await r.json();
    $("ready").textContent = d.ready ? "ready" : "not ready: " + d.checks.filter((c) => !c.ok).map((c) => c.name).join(", ");
    $("ready").className = "badge " + (d.ready ? "ok" : "bad");
    $("ready").title = d.checks.map((c) => `${c.name}: ${c.detail}`).join("\n");
  } catch (e) { $("ready").textContent = "unreachable"; $("ready").className = "badge bad"; }
}

function connect() {
  // EventSource cannot send headers: with a token, the stream falls back to polling /v1/requests.
  if (token) { setInterval(refreshRequests, 2000); $("stream").textContent = "polling"; return; }
  const es = new EventSource("/v1/events");
  es.onopen = () => { $("stream").textContent = "live"; $("stream").className = "badge ok"; };
  es.onerror = () => { $("stream").textContent = "reconnecting"; $("stream").className = "badge bad"; };
  es.onmessage = (m) => onEvent(JSON.parse(m.data));
  for (const kind of ["queued", "started", "agent.call", "agent.result", "agent.question", "agent.refused", "step", "ended",
                      "estop", "estop_reset", "cancelling"])
    es.addEventListener(kind, (m) => onEvent(JSON.parse(m.data)));
}

$("ask").addEventListener("submit", async (e) => {
  e.preventDefault();
  const text = $("text").value.trim(); if (!text) return;
  try { const r = await api("POST", "/v1/requests", { text }); say(`queued ${r.id}`); $("text").value = ""; }
  catch (err) { say(err.message, true); }
});
$("speech").addEventListener("submit", async (e) => {
  e.preventDefault();
  const file = $("audio").files[0]; if (!file) { say("choose a WAV file", true); return; }
  const form = new FormData(); form.append("audio", file);
  try { const r = await api("POST", "/v1/requests/speech", form); say(`heard "${r.heard}", queued ${r.id}`); }
  catch (err) { say(err.message, true); }
});
$("estop").addEventListener("click", async () => {
  try { const r = await api("POST", "/v1/estop", { reason: "console e-stop button" }); showDevices(r.devices, true); say("EMERGENCY STOP latched", true); }
  catch (err) { say(err.message, true); }
});
$("reset").addEventListener("click", async () => {
  try { const r = await api("POST", "/v1/estop/reset"); showDevices(r.devices, r.latched); say("e-stop reset"); }
  catch (err) { say(err.message, true); }
});

connect(); refreshDevices(); refreshMemory(); refreshRequests(); refreshReady();
setInterval(refreshReady, 3000);
