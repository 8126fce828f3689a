// CoViLLM console page: draws the server's state snapshot; sends the operator's actions.
"use strict";
const token = new URLSearchParams(location.search).get("token");
const q = (path) => token ? `${path}${path.includes("?") ? "&" : "?"}token=${encodeURIComponent(token)}` : path;
const $ = (id) => document.getElementById(id);
let socket = null;
let state = null;
const shown = {};

function el(tag, attrs, text) {
  const e = document.createElement(tag);
  for (const [k, v] of Object.entries(attrs || {})) e.setAttribute(k, v);
  if (text !== undefined) e.textContent = text;
  return e;
}

function send(action, extra) {
  const msg = Object.assign({action: action, t_click: Date.now()}, extra || {});
  if (socket && socket.readyState === WebSocket.OPEN) {
    socket.send(JSON.stringify(msg));
  } else {
    fetch(q(`api/${action}`), {method: "POST", headers: {"content-type": "application/json"},
      body: JSON.stringify(extra || {})}).then(r => r.json()).then(answer);
  }
}

function answer(msg) {
  if (msg.kind === "error" || msg.error) $("notice").textContent = msg.error;
}

function render(s) {
  state = s;
  const st = $("status");
  st.textContent = s.state + (s.stage ? ` · ${s.stage}` : "") + (s.waiting ? ` · waiting for ${s.waiting}` : "");
  st.dataset.state = s.state;
  st.dataset.waiting = s.waiting || "";
  st.dataset.run = s.run_id || "";
  $("notice").textContent = s.notice || "";
  $("start").disabled = s.running;
  for (const name of ["overlay", "view3d"]) {
    const v = s.images[name === "overlay" && !s.images.overlay ? "camera" : name];
    const src = name === "overlay" && !s.images.overlay ? "camera" : name;
    if (v && shown[name] !== `${src}:${v}`) {
      shown[name] = `${src}:${v}`;
      $(name).src = q(`img/${src}.png?v=${v}`);
    }
  }
  const ids = $("ids");
  ids.replaceChildren(...s.detections.map(d => el("span", {class: "det", "data-id": d.id},
    `#${d.id}` + (d.base_mm ? ` (${d.base_mm.join(", ")}) mm` : ""))));
  $("ids-count").textContent = s.detections.length ? `${s.detections.length} parts found` : "";
  $("chat").replaceChildren(...s.chat.map(m => el("li", {class: m.role}, `${m.role}: ${m.text}`)));
  $("chat").scrollTop = 1e6;
  const waitingWords = s.waiting === "words" || s.waiting === "answer";
  $("say-text").disabled = !waitingWords;
  $("say-send").disabled = !waitingWords;
  $("say-text").placeholder = s.waiting === "answer" ? "answer the question" : "which part is which, and in which order";
  renderPlan(s.plan);
  $("approve").disabled = s.waiting !== "approve";
  $("reject").disabled = s.waiting !== "approve";
  $("steps").replaceChildren(...s.steps.map(p => {
    const mark = p.verified === true ? "in its slot (physics)" : p.verified === false ? "NOT in its slot" : "not checked";
    return el("li", {class: p.verified === false ? "bad" : "ok", "data-verified": String(p.verified)},
      `step ${p.step}: ${p.component} (#${p.detection_id}) → ${p.target}: ${mark}, ${p.duration_s.toFixed(1)} s`);
  }));
  const f = s.finished;
  $("result").textContent = f ? `${f.status}: ${f.message} (${f.steps_done}/${f.steps_total} steps)` : "";
  $("result").dataset.status = f ? f.status : "";
  if (f && shown.finished !== s.run_id) { shown.finished = s.run_id; loadHistory(); }
}

function renderPlan(plan) {
  const box = $("plan");
  if (!plan) { box.replaceChildren(el("p", {class: "dim"}, "no plan yet")); return; }
  const t = el("table", {id: "plan-table"});
  const head = el("tr");
  for (const h of ["step", "part", "detection", "pick (base, mm)", "target slot", "chosen by the words"]) head.append(el("th", {}, h));
  t.append(head);
  for (const s of plan.steps) {
    const r = el("tr", {class: "plan-step"});
    for (const v of [s.step, s.component, `#${s.detection_id}`, s.pick_mm ? s.pick_mm.join(", ") : "—",
                     s.target, s.words.length ? s.words.map(w => `“${w}”`).join(" ") : "—"]) r.append(el("td", {}, String(v)));
    t.append(r);
  }
  box.replaceChildren(t);
}

async function loadHistory() {
  const runs = await (await fetch(q("api/runs"))).json();
  const body = $("history").tBodies[0];
  body.replaceChildren(...runs.map(r => {
    const tr = el("tr", {"data-run": r.run_id});
    for (const v of [r.run_id, r.status, `${r.steps_done}/${r.steps_total}`, r.message || ""]) tr.append(el("td", {}, v));
    const td = el("td");
    const show = el("button", {class: "show"}, "show");
    show.onclick = () => showRun(r.run_id);
    const again = el("button", {class: "replan"}, "re-plan this run");
    again.onclick = () => replan(r.run_id);
    td.append(show, again);
    tr.append(td);
    return tr;
  }));
}

async function showRun(id) {
  const d = await (await fetch(q(`api/runs/${id}`))).json();
  const words = d.words.map(w => `${w.role}: ${w.text}`).join("\n");
  const plan = d.plan ? d.plan.steps.map(s => `${s.step}. ${s.component} #${s.detection_id} → ${s.target}`).join("\n") : "—";
  const timings = d.timings ? Object.entries(d.timings).map(([k, v]) => `${k} ${v.toFixed(2)} s`).join(", ") : "—";
  const res = d.result || {};
  $("run-detail").textContent = `run ${id}: ${res.status} — ${res.message || ""}\n\nwords:\n${words}\n\nplan:\n${plan}\n\ntimings: ${timings}`;
  $("run-overlay").src = d.overlay ? q(`api/runs/${id}/overlay.png`) : "";
}

async function replan(id) {
  $("run-detail").textContent = `re-planning ${id} …`;
  const r = await fetch(q(`api/runs/${id}/replay`), {method: "POST"});
  const d = await r.json();
  if (!r.ok) { $("run-detail").textContent = d.error; return; }
  const res = d.result.status === "ok" ? d.result.steps.map(s => `${s.step}. ${s.component} #${s.detection_id} → ${s.target}`).join("\n") : `question: ${d.result.question}`;
  $("run-detail").textContent = `re-planned ${id} from its recorded burst and words (${d.detections} detections):\n${res}\nsame as recorded: ${d.same_as_recorded}`;
}

function connect() {
  const url = new URL(q("ws"), location.href);
  url.protocol = location.protocol === "https:" ? "wss:" : "ws:";
  socket = new WebSocket(url);
  socket.onmessage = (e) => {
    const msg = JSON.parse(e.data);
    if (msg.state) render(msg.state); else answer(msg);
  };
  socket.onclose = () => { socket = null; setTimeout(connect, 1000); };
}

$("estop").onclick = () => send("estop");
$("start").onclick = () => send("start");
$("approve").onclick = () => send("approve");
$("reject").onclick = () => send("reject");
$("say-form").onsubmit = (e) => {
  e.preventDefault();
  const text = $("say-text").value.trim();
  if (!text) return;
  send("say", {text: text});
  $("say-text").value = "";
};
connect();
loadHistory();
