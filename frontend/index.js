// The sweep list (live progress), the new-sweep form and the batch upload.
import { FINAL, api, el, fmtRatios, fmtTime, progressText, renderNav, setStatus } from "./common.js";
import { logSpaced, validateBatch, validateSweep } from "./validate.js";

const ACTIVE_POLL_MS = 1000;
const IDLE_POLL_MS = 10000;
const state = { limits: null, sweeps: [], selected: new Set(), forceCsv: null, timer: null };
const $ = (id) => document.getElementById(id);

function option(value, label = value) {
  return el("option", { value }, label);
}

function kind() {
  return $("kind").value;
}

function ratioMode() {
  return document.querySelector('input[name="ratio-mode"]:checked').value;
}

// Show only the options that apply to the chosen kind and scenario (GET /api/limits says which).
function updateVisibility() {
  const scenario = $("scenario").value;
  for (const node of document.querySelectorAll("[data-for-kind]")) node.hidden = node.dataset.forKind !== kind();
  for (const node of document.querySelectorAll("[data-ratio-mode]")) node.hidden = node.dataset.ratioMode !== ratioMode();
  const target = kind() === "threshold" ? scenario : $("test").value;
  for (const node of document.querySelectorAll("[data-option]")) {
    const scope = state.limits.options[node.dataset.option];
    node.hidden = !(scope[kind()] || []).includes(target);
  }
  updatePreview();
}

function parseNumber(text) {
  const trimmed = text.trim();
  if (trimmed === "") return undefined;
  const number = Number(trimmed);
  return Number.isFinite(number) ? number : trimmed; // a non-number is sent to the check as typed
}

function ratiosFromForm() {
  if (ratioMode() === "list") {
    return $("ratios").value.split(/[\s,;]+/).filter((t) => t !== "").map(parseNumber);
  }
  const low = parseNumber($("ratio-from").value);
  const high = parseNumber($("ratio-to").value);
  const count = parseNumber($("ratio-count").value);
  const counts = state.limits.counts.stiffness_ratios;
  const errors = [];
  const range = state.limits.ranges.stiffness_ratios;
  for (const [field, value] of [["stiffness_ratios range from", low], ["stiffness_ratios range to", high]]) {
    if (typeof value !== "number" || value < range.low || value > range.high) {
      errors.push({ field, msg: `${field}=${value ?? "(empty)"} is outside the allowed range ${range.text}`, input: field.endsWith("from") ? "ratio-from" : "ratio-to" });
    }
  }
  if (!Number.isInteger(count) || count < counts.low || count > counts.high) {
    errors.push({ field: "stiffness_ratios", msg: `stiffness_ratios must have ${counts.text} items (got ${count ?? "(empty)"})`, input: "ratio-count" });
  }
  if (errors.length) return { errors };
  return logSpaced(Math.min(low, high), Math.max(low, high), count);
}

function updatePreview() {
  if (ratioMode() !== "range") return;
  const ratios = ratiosFromForm();
  $("ratio-preview").textContent = Array.isArray(ratios) ? `SR = ${ratios.join(", ")}` : "";
}

function bodyFromForm() {
  const body = { kind: kind() };
  if (kind() === "threshold") body.scenario = $("scenario").value;
  else body.test = $("test").value;
  const ratios = ratiosFromForm();
  if (!Array.isArray(ratios)) return { body: null, errors: ratios.errors };
  body.stiffness_ratios = ratios;
  const options = {};
  for (const node of document.querySelectorAll("[data-option]")) {
    if (node.hidden) continue;
    const name = node.dataset.option;
    const input = node.querySelector("[data-name]");
    if (name === "force_csv") {
      if (state.forceCsv) options.force_csv = state.forceCsv;
    } else if (name === "loads") {
      if (input.value) options.loads = input.value === "true";
    } else if (name === "resolution" || name === "push") {
      if (input.value) options[name] = input.value;
    } else {
      const value = parseNumber(input.value);
      if (value !== undefined) options[name] = value;
    }
  }
  body.options = options;
  return { body, errors: [] };
}

// Which input a field's error belongs to, so it can be marked and focused.
function inputFor(field) {
  if (field.startsWith("stiffness_ratios")) return ratioMode() === "list" ? "ratios" : "ratio-count";
  const match = field.match(/^options\.(\w+)$/);
  return match ? `opt-${match[1]}` : null;
}

function showErrors(box, errors, { mark = false } = {}) {
  for (const node of document.querySelectorAll("[aria-invalid]")) node.removeAttribute("aria-invalid");
  box.replaceChildren();
  if (!errors.length) return;
  box.append(el("p", {}, errors.length === 1 ? "Please fix this:" : `Please fix these ${errors.length}:`));
  box.append(el("ul", {}, errors.map((e) => el("li", { "data-field": e.field }, e.msg))));
  let first = null;
  if (mark) {
    for (const e of errors) {
      const input = $(e.input || inputFor(e.field) || "");
      if (input) {
        input.setAttribute("aria-invalid", "true");
        first = first || input;
      }
    }
  }
  (first || box).focus();
}

async function submitSweep(event) {
  event.preventDefault();
  const status = $("form-status");
  const { body, errors } = bodyFromForm();
  const problems = body ? validateSweep(body, state.limits) : errors;
  showErrors($("form-errors"), problems, { mark: true });
  if (problems.length) {
    setStatus(status, "Not sent: the inputs are outside their allowed ranges.", "error");
    return;
  }
  setStatus(status, "Submitting…");
  try {
    const sweep = await api("/sweeps", { method: "POST", body });
    setStatus(status, `Sweep ${sweep.id} ${sweep.status}: ${sweep.progress.total} point(s).`, "ok");
    await refresh();
  } catch (error) {
    showErrors($("form-errors"), error.detail && Array.isArray(error.detail) ? error.detail : [{ field: "", msg: error.message }]);
    setStatus(status, "The service refused the sweep.", "error");
  }
}

async function submitBatch(event) {
  event.preventDefault();
  const status = $("batch-status");
  const file = $("batch-file").files[0];
  if (!file) {
    showErrors($("batch-errors"), [{ field: "file", msg: "Choose a JSON file first." }]);
    return;
  }
  let body;
  try {
    body = JSON.parse(await file.text());
  } catch (error) {
    showErrors($("batch-errors"), [{ field: "file", msg: `${file.name} is not valid JSON (${error.message})` }]);
    return;
  }
  const problems = validateBatch(body, state.limits);
  showErrors($("batch-errors"), problems);
  if (problems.length) {
    setStatus(status, "Not sent.", "error");
    return;
  }
  try {
    const batch = await api("/batches", { method: "POST", body });
    const listed = batch.sweeps.map((s) => `${s.id} (${s.status})`).join(", ");
    setStatus(status, `Batch ${batch.id}: sweeps ${listed}.`, "ok");
    await refresh();
  } catch (error) {
    showErrors($("batch-errors"), Array.isArray(error.detail) ? error.detail : [{ field: "", msg: error.message }]);
    setStatus(status, "The service refused the batch.", "error");
  }
}

async function loadForceHistory() {
  const file = $("opt-force_csv").files[0];
  const help = $("force-help");
  state.forceCsv = null;
  if (!file) return;
  const form = new FormData();
  form.append("file", file);
  try {
    const checked = await api("/force-histories", { method: "POST", form });
    state.forceCsv = checked.force_csv;
    help.textContent = `${checked.samples} samples over ${checked.duration_s.toFixed(3)} s, peak ${checked.peak_force_n.toFixed(0)} N`;
  } catch (error) {
    help.textContent = error.message;
  }
}

function sweepRow(sweep) {
  const p = sweep.progress;
  const finished = p.done + p.failed + p.cancelled;
  const checkbox = el("input", {
    type: "checkbox",
    "aria-label": `Overlay sweep ${sweep.id}`,
    checked: state.selected.has(sweep.id),
    onchange: (e) => {
      if (e.target.checked) state.selected.add(sweep.id);
      else state.selected.delete(sweep.id);
      updateCompare();
    },
  });
  return el(
    "tr",
    { "data-sweep-id": sweep.id, "data-status": sweep.status },
    el("td", {}, checkbox),
    el("td", {}, el("a", { href: `/sweep.html?ids=${sweep.id}` }, `Sweep ${sweep.id}`)),
    el("td", {}, `${sweep.scenario}${sweep.kind === "response" ? " (response)" : ""}`),
    el("td", { class: "num" }, fmtRatios(sweep.stiffness_ratios)),
    el("td", { class: "options-cell" }, optionsText(sweep.options)),
    el("td", {}, el("span", { class: `badge ${sweep.status}` }, sweep.status)),
    el(
      "td",
      {},
      el(
        "div",
        { class: "progress-cell" }, // a flex box inside the cell: a flex <td> loses its row's border
        el("progress", { max: p.total || 1, value: finished, "aria-label": `Sweep ${sweep.id} progress` }),
        el("span", { class: "progress-text" }, progressText(p)),
      ),
    ),
    el("td", {}, el("time", { datetime: sweep.created_at }, fmtTime(sweep.created_at))),
  );
}

// What sets a sweep apart from others of its scenario, as its figure's legend says it:
// "resolution coarse, drop_height_m 3.35"; a user's force history is named, not printed.
function optionsText(options) {
  const shown = Object.entries(options || {})
    .sort(([a], [b]) => a.localeCompare(b))
    .map(([key, value]) => (key === "force_csv" ? "force_csv (given)" : `${key} ${typeof value === "object" ? JSON.stringify(value) : value}`));
  return shown.length ? shown.join(", ") : "defaults";
}

function updateCompare() {
  const chosen = state.sweeps.filter((s) => state.selected.has(s.id));
  const same = chosen.length > 1 && new Set(chosen.map((s) => `${s.kind}:${s.scenario}`)).size === 1;
  const button = $("compare");
  button.disabled = !same;
  button.title = chosen.length > 1 && !same ? "Overlay needs sweeps of one scenario" : "";
}

async function refresh() {
  clearTimeout(state.timer);
  let active = false;
  try {
    state.sweeps = await api("/sweeps?limit=100");
    const tbody = $("sweeps").querySelector("tbody");
    tbody.replaceChildren(...state.sweeps.map(sweepRow));
    if (!state.sweeps.length) tbody.append(el("tr", {}, el("td", { colspan: 8 }, "No sweeps yet: submit one below, or queue the thesis's whole chapter on the ", el("a", { href: "/chapter4.html" }, "Chapter 4 page"), ".")));
    active = state.sweeps.some((s) => !FINAL.has(s.status));
    setStatus($("list-status"), active ? "Workers are running: progress updates every second." : "");
    updateCompare();
  } catch (error) {
    setStatus($("list-status"), `Could not read the sweeps: ${error.message}`, "error");
  }
  state.timer = setTimeout(refresh, active ? ACTIVE_POLL_MS : IDLE_POLL_MS);
}

function fillLimits(limits) {
  $("scenario").replaceChildren(...limits.scenarios.map((s) => option(s)));
  $("test").replaceChildren(...limits.response_tests.map((t) => option(t)));
  $("opt-resolution").append(...limits.resolutions.map((r) => option(r)));
  $("resolution-help").textContent = limits.resolution_help;
  $("opt-push").append(...limits.choices.push.map((p) => option(p, p === "step" ? "at once, held (step)" : "slow ramp")));
  $("push-help").textContent = limits.push_help;
  $("ratios-help").textContent = `${limits.ranges.stiffness_ratios.text}, ${limits.counts.stiffness_ratios.text} of them`;
  for (const node of document.querySelectorAll("[data-help]")) {
    const range = limits.ranges[node.dataset.help];
    if (range) node.textContent = `allowed ${range.text}`;
  }
}

async function main() {
  renderNav("/");
  state.limits = await api("/limits");
  fillLimits(state.limits);
  for (const id of ["kind", "scenario", "test"]) $(id).addEventListener("change", updateVisibility);
  for (const radio of document.querySelectorAll('input[name="ratio-mode"]')) radio.addEventListener("change", updateVisibility);
  for (const id of ["ratio-from", "ratio-to", "ratio-count"]) $(id).addEventListener("input", updatePreview);
  $("opt-force_csv").addEventListener("change", loadForceHistory);
  $("sweep-form").addEventListener("submit", submitSweep);
  $("batch-form").addEventListener("submit", submitBatch);
  $("compare").addEventListener("click", () => {
    location.href = `/sweep.html?ids=${[...state.selected].sort((a, b) => a - b).join(",")}`;
  });
  $("token-form").addEventListener("submit", (e) => {
    e.preventDefault();
    sessionStorage.setItem("scissorlift-token", $("token").value);
    $("token").value = "";
  });
  updateVisibility();
  document.body.dataset.ready = "true";
  await refresh();
}

// For the browser test and the console: the page's own checks, callable on any body.
window.scissorlift = { validateSweep: (body) => validateSweep(body, state.limits), validateBatch: (body) => validateBatch(body, state.limits) };
main();
