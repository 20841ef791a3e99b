// The Chapter 4 page: the five scenarios' panels (GET /api/figures/chapter4), the readings beside the
// thesis (GET /api/chapter4), and one button that queues the whole chapter (POST /api/batches).
import { FINAL, api, domReady, drawFigure, el, fmt, renderNav, setStatus, signedPercent } from "./common.js";

const POLL_MS = 2000;
const $ = (id) => document.getElementById(id);
const state = { chapter: null, timer: null, columns: null, resized: null };

function pct(value) {
  return Number.isFinite(value) ? `${signedPercent(value)} %` : "";
}

function cell(point) {
  if (!point) return "–";
  const ours = fmt(point.threshold);
  if (!Number.isFinite(point.thesis)) return ours;
  return el("span", {}, ours, el("span", { class: "muted sub" }, `(${fmt(point.thesis)}, ${pct(point.vs_thesis_pct)})`));
}

function table(chapter) {
  const ratios = chapter.stiffness_ratios;
  const head = el(
    "tr",
    {},
    el("th", { scope: "col" }, "Reading"),
    ...ratios.map((r) => el("th", { scope: "col" }, `SR ${fmt(r, 3)}`)),
    el("th", { scope: "col" }, "Worn: SR 0.2 vs 1"),
    el("th", { scope: "col" }, "Stiff: SR 10 vs 1"),
    el("th", { scope: "col" }, "Sweep"),
  );
  const change = (ours, theirs) =>
    el("span", {}, Number.isFinite(ours) ? pct(ours) : "–", Number.isFinite(theirs) ? el("span", { class: "muted sub" }, `(thesis ${pct(theirs)})`) : "");
  const rows = chapter.readings.map((reading) => {
    const at = (ratio) => reading.points.find((p) => Math.abs(p.stiffness_ratio - ratio) < 1e-9);
    const sweep = reading.sweep_id
      ? el("a", { href: `/sweep.html?id=${reading.sweep_id}` }, `${reading.sweep_id} (${reading.status}${reading.resolution ? `, ${reading.resolution}` : ""})`)
      : "none yet";
    const pending = reading.pending_sweep_id
      ? [" · newer ", el("a", { href: `/sweep.html?id=${reading.pending_sweep_id}` }, `${reading.pending_sweep_id}`), " running"]
      : [];
    const label = reading.unit ? `${reading.label} (${reading.unit})` : reading.label;
    return el("tr", { "data-reading": reading.key }, el("th", { scope: "row" }, label), ...ratios.map((r) => el("td", { class: "num" }, cell(at(r)))),
      el("td", { class: "num", "data-column": "worn" }, change(reading.sr_0_2_vs_sr_1_pct, reading.thesis_sr_0_2_vs_sr_1_pct)),
      el("td", { class: "num", "data-column": "stiff" }, change(reading.sr_10_vs_sr_1_pct, reading.thesis_sr_10_vs_sr_1_pct)),
      el("td", {}, sweep, ...pending));
  });
  return el("table", { class: "chapter-table" }, el("caption", { class: "visually-hidden" }, "Each reading's threshold at the thesis's ratios, beside the thesis's value"), el("thead", {}, head), el("tbody", {}, rows));
}

// panels per row: one on a phone, two on a tablet, three on a laptop
function columnsFor(width) {
  return width < 640 ? 1 : width < 960 ? 2 : 3;
}

async function refresh() {
  clearTimeout(state.timer);
  try {
    const columns = columnsFor($("plot").clientWidth);
    state.columns = columns;
    const [chapter, figure] = await Promise.all([api("/chapter4"), api(`/figures/chapter4?columns=${columns}`)]);
    state.chapter = chapter;
    $("table").replaceChildren(table(chapter));
    await drawFigure($("plot"), figure);
    const stored = chapter.readings.filter((r) => r.sweep_id);
    const active = stored.filter((r) => !FINAL.has(r.status) || r.pending_sweep_id);
    const missing = chapter.readings.length - stored.length;
    const parts = [`${stored.length - active.length} of ${chapter.readings.length} readings finished`];
    if (active.length) parts.push(`${active.length} running or queued (refreshing)`);
    if (missing) parts.push(`${missing} not run yet: queue them above`);
    setStatus($("summary"), parts.join("; "), "info");
    if (active.length) state.timer = setTimeout(refresh, POLL_MS);
  } catch (error) {
    setStatus($("summary"), `Could not load the chapter: ${error.message}`, "error");
  }
}

async function queue(event) {
  event.preventDefault();
  const button = $("queue");
  button.disabled = true;
  setStatus($("queue-status"), "Queuing…");
  try {
    const chosen = $("resolution").value;
    const preset = (await api(`/chapter4${chosen ? `?resolution=${chosen}` : ""}`)).batch;
    const batch = await api("/batches", { method: "POST", body: preset });
    setStatus($("queue-status"), `Queued batch ${batch.id}: sweeps ${batch.sweeps.map((s) => s.id).join(", ")}.`, "ok");
    await refresh();
  } catch (error) {
    setStatus($("queue-status"), error.message, "error");
  } finally {
    button.disabled = false;
  }
}

async function main() {
  renderNav("/chapter4.html");
  await domReady();
  const limits = await api("/limits");
  const select = $("resolution");
  select.append(el("option", { value: "" }, "default (normal)"), ...limits.choices.resolution.map((r) => el("option", { value: r }, r)));
  $("resolution-help").textContent = limits.resolution_help;
  $("queue-form").addEventListener("submit", queue);
  window.addEventListener("resize", () => {
    clearTimeout(state.resized);
    state.resized = setTimeout(() => {
      if (columnsFor($("plot").clientWidth) !== state.columns) refresh();
    }, 250);
  });
  await refresh();
}

main();
