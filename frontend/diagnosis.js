// Diagnosis page: upload a dataset to POST /api/diagnoses, poll GET /api/diagnoses/{id}, and
// draw the report's figures (Plotly figure JSON built on the server) with the local plotly.js.
import { api, el, fmtTime, renderNav } from "./common.js";

renderNav("/diagnosis.html");

const statusEl = document.getElementById("status");

function text(value) {
  if (value === null || value === undefined) return "-";
  if (typeof value === "number") return Number.isInteger(value) ? String(value) : value.toPrecision(4);
  return String(value);
}

function row(cells) {
  const tr = document.createElement("tr");
  for (const c of cells) {
    const td = document.createElement("td");
    td.textContent = c;
    tr.appendChild(td);
  }
  return tr;
}

function params(obj) {
  return Object.entries(obj || {}).map(([k, v]) => `${k}=${text(v)}`).join(", ");
}

function render(out) {
  const report = out.report;
  document.getElementById("summary").hidden = false;
  document.getElementById("verdict").textContent = report.verdict;
  const errors = document.querySelector("#errors tbody");
  errors.replaceChildren();
  const before = report.baseline.error, after = report.after.error;
  for (const key of Object.keys(before)) {
    if (typeof before[key] === "number") errors.appendChild(row([key, text(before[key]), text(after[key])]));
  }
  const held = report.heldout;
  for (const key of Object.keys(held.before)) {
    if (typeof held.before[key] === "number") {
      errors.appendChild(row([`held-out ${key}`, text(held.before[key]), text(held.after[key])]));
    }
  }
  if (typeof held.after.improvement === "number") {
    const ci = (held.after.improvement_ci95 || []).map(text).join(" .. ");
    errors.appendChild(row(["held-out improvement (95% CI)", "", `${text(held.after.improvement)} (${ci})`]));
  }
  const selected = document.getElementById("selected");
  selected.replaceChildren();
  const forms = Object.fromEntries(((report.after.metrics || {}).form_uncertainty || []).map((f) => [f.effect, f]));
  const range = (ivs) => Object.entries(ivs || {}).map(([k, v]) => `${k} in [${v.map(text).join(", ")}]`).join("; ");
  for (const s of report.selected) {
    const li = document.createElement("li");
    const f = forms[s.effect];
    const alt = f && Object.keys(f.estimates || {}).length
      ? ` (statistical ${range(f.intervals_statistical)}; other forms of the law: ${Object.entries(f.estimates)
          .filter(([form]) => form !== (f.adopted_form || "stated"))
          .map(([form, est]) => `${form} ${params(est)}${(f.form_intervals || {})[form] ? `, own 95% ${range(f.form_intervals[form])}` : ""}`)
          .join("; ")}${f.adopted_form
          ? `; reported: the ${f.adopted_form} form, which fits the data decisively better` : ""})`
      : "";
    li.textContent = `${s.effect}: ${params(s.parameters)}; 95% with the law's form uncertainty: ${range(s.intervals)}${alt}`;
    selected.appendChild(li);
  }
  if (!report.selected.length) selected.appendChild(Object.assign(document.createElement("li"), { textContent: "none" }));
  const cands = document.querySelector("#candidates tbody");
  cands.replaceChildren();
  for (const c of report.candidates) cands.appendChild(row([c.effect, text(c.score), params(c.parameters)]));
  const figures = document.getElementById("figures");
  figures.replaceChildren();
  (out.figures || []).forEach((fig, i) => {
    const div = document.createElement("div");
    div.id = `figure-${i}`;
    div.className = "figure";
    figures.appendChild(div);
    if (window.Plotly) window.Plotly.newPlot(div, fig.data, fig.layout, { responsive: true });
    else div.textContent = "plotly.js did not load (/vendor/plotly.min.js)";
  });
}

async function poll(id) {
  for (;;) {
    const out = await api(`/diagnoses/${id}`);
    if (out.status === "done" && out.report) return out;
    if (out.status === "done" && out.success === false) throw new Error(out.message);
    if (out.status === "failed" || out.status === "cancelled") {
      throw new Error(out.last_error || `diagnosis ${out.status}`);
    }
    statusEl.textContent = `diagnosis ${id}: ${out.status} (attempt ${out.attempts})`;
    await new Promise((r) => setTimeout(r, 2000));
  }
}

// Queue a diagnosis of the two files (with the tab's API token, as every write) and follow it.
async function diagnose(form) {
  statusEl.textContent = "uploading...";
  try {
    const out = await api("/diagnoses", { method: "POST", form });
    history.replaceState(null, "", `?id=${out.id}`);
    listHistory();
    render(await poll(out.id));
    statusEl.textContent = `diagnosis ${out.id}: done`;
    listHistory();
  } catch (err) {
    statusEl.textContent = `error: ${err.message}`;
  }
}

async function diagnoseExample(example) {
  const fetchFile = async (url, name) => {
    const res = await fetch(url);
    if (!res.ok) throw new Error(`${url}: ${res.status}`);
    return new File([await res.blob()], name);
  };
  try {
    const form = new FormData();
    form.append("metadata", await fetchFile(example.metadata_url, `${example.name}.json`));
    form.append("channels", await fetchFile(example.channels_url, `${example.name}.csv`));
    await diagnose(form);
  } catch (err) {
    statusEl.textContent = `error: ${err.message}`;
  }
}

async function listExamples() {
  const list = document.getElementById("example-list");
  try {
    const examples = await api("/datasets/examples");
    list.replaceChildren(
      ...examples.map((ex) =>
        el(
          "li",
          { "data-example": ex.name },
          el("strong", {}, ex.title),
          ` (${ex.kind}) · `,
          el("a", { href: ex.metadata_url, download: `${ex.name}.json` }, "metadata JSON"),
          " · ",
          el("a", { href: ex.channels_url, download: `${ex.name}.csv` }, "CSV channels"),
          " ",
          ex.diagnosable
            ? el("button", { type: "button", onclick: () => diagnoseExample(ex) }, "Diagnose this")
            : el("span", { class: "muted" }, "(a summary to compare with, not a record a diagnosis takes)"),
        ),
      ),
    );
  } catch (err) {
    list.replaceChildren(el("li", {}, `Could not list the examples: ${err.message}`));
  }
}

// Delete a stored diagnosis (DELETE /api/diagnoses/{id}; its report stays while another reuses it).
async function remove(id) {
  if (!window.confirm(`Delete diagnosis ${id} and its report?`)) return;
  try {
    await api(`/diagnoses/${id}`, { method: "DELETE" });
  } catch (err) {
    statusEl.textContent = `could not delete diagnosis ${id}: ${err.message}`;
  }
  await listHistory();
}

// The stored diagnoses, newest first, each a link to its report (this page with ?id=N).
async function listHistory() {
  const list = document.getElementById("history-list");
  try {
    const earlier = await api("/diagnoses?limit=20");
    list.replaceChildren(
      ...(earlier.length
        ? earlier.map((d) =>
            el(
              "li",
              { "data-diagnosis-id": d.id },
              el("a", { href: `/diagnosis.html?id=${d.id}` }, `Diagnosis ${d.id}`),
              `: ${d.title || d.kind} · ${d.status}${d.verdict ? `, ${d.verdict}` : ""}${d.reused ? " (reused)" : ""} · `,
              el("time", { datetime: d.created_at }, fmtTime(d.created_at)),
              el("button", { type: "button", class: "small", "aria-label": `Delete diagnosis ${d.id}`, onclick: () => remove(d.id) }, "Delete"),
            ),
          )
        : [el("li", {}, "None yet.")]),
    );
  } catch (err) {
    list.replaceChildren(el("li", {}, `Could not list the diagnoses: ${err.message}`));
  }
}

document.getElementById("upload").addEventListener("submit", (event) => {
  event.preventDefault();
  diagnose(new FormData(event.target));
});
listExamples();
listHistory();
const existing = new URLSearchParams(location.search).get("id");
if (existing) {
  poll(existing).then((out) => { render(out); statusEl.textContent = `diagnosis ${existing}: done`; })
    .catch((err) => { statusEl.textContent = `error: ${err.message}`; });
}
