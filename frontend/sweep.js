// The sweep page: the server-built figure (thesis Figs. 14-22), overlays, points, downloads.
import { FINAL, api, domReady, drawFigure, el, fmt, nothingToShow, progressText, renderNav, setStatus, signedPercent } from "./common.js";

const POLL_MS = 1000;
const $ = (id) => document.getElementById(id);
const timings = { start_ms: 0 };
window.scissorlift = { timings };

function sweepIds() {
  const params = new URLSearchParams(location.search);
  // ?ids=1,2 (or ids=1&ids=2); ?id=1 is taken too, being what one types for a single sweep
  const given = [...params.getAll("ids"), ...params.getAll("id")];
  const ids = given.flatMap((v) => v.split(",")).map((v) => Number(v.trim()));
  return [...new Set(ids.filter((v) => Number.isInteger(v) && v > 0))];
}

function figurePath(ids) {
  return ids.length === 1 ? `/sweeps/${ids[0]}/figure` : `/figures/sweeps?${ids.map((i) => `ids=${i}`).join("&")}`;
}

// The threshold at SR 1 from a sweep's successful points: the point itself, else linear in log SR
// between the two points that bracket SR 1; null when the sweep does not reach across SR 1.
export function atUnitRatio(rows) {
  const ok = rows.filter((r) => r.success && Number.isFinite(r.threshold)).sort((a, b) => a.stiffness_ratio - b.stiffness_ratio);
  const exact = ok.find((r) => Math.abs(r.stiffness_ratio - 1) < 1e-9);
  if (exact) return exact.threshold;
  const above = ok.findIndex((r) => r.stiffness_ratio > 1);
  if (above <= 0) return null;
  const [lo, hi] = [ok[above - 1], ok[above]];
  const t = -Math.log(lo.stiffness_ratio) / Math.log(hi.stiffness_ratio / lo.stiffness_ratio);
  return lo.threshold + t * (hi.threshold - lo.threshold);
}

// "+4.2" / "−4.2" (per cent): how far `value` lies from `reference`; "–" when either is missing or zero.
export function percentFrom(value, reference) {
  if (!Number.isFinite(value) || !Number.isFinite(reference) || reference === 0) return "–";
  return signedPercent((100 * (value - reference)) / Math.abs(reference));
}

// The thesis model's value at a ratio, from the figure's thesis trace (already in the result's unit).
function thesisAt(thesis, ratio) {
  const i = thesis ? thesis.x.findIndex((x) => Math.abs(x - ratio) <= 1e-9 * Math.max(1, ratio)) : -1;
  return i >= 0 ? thesis.y[i] : null;
}

function pointsTable(sweep, rows, thesis) {
  const response = sweep.kind === "response";
  const unit = rows.find((r) => r.unit)?.unit;
  const inUnit = (label) => (unit ? `${label} (${unit})` : label);
  const head = response
    ? ["SR (–)", "Pitch frequency (Hz)", "Log decrement (–)", "Result", "Run"]
    : ["SR (–)", inUnit("Threshold"), "vs SR 1 (%)", inUnit("Thesis model"), "vs thesis (%)",
       inUnit("ISO 16368 rigid"), "vs rigid (%)", "Simulations", "Wall time (s)", "Result", "Run"]; // fmt: skip
  const unitRatio = response ? null : atUnitRatio(rows);
  const body = rows.map((r) => {
    const metrics = r.metrics || {};
    const run = r.has_timeseries ? el("a", { href: `/run.html?result=${r.result_id}&sweep=${sweep.id}` }, `Run ${r.result_id}`) : "–";
    const outcome = r.success ? (r.reused ? "ok (reused)" : "ok") : el("span", { class: "error-text" }, r.message || "failed");
    const reported = r.success ? r.threshold : null;
    const theirs = thesisAt(thesis, r.stiffness_ratio);
    const cells = response
      ? [fmt(r.stiffness_ratio, 3), fmt(metrics.pitch_frequency_hz), fmt(metrics.log_decrement, 3), outcome, run]
      : [fmt(r.stiffness_ratio, 3), fmt(reported), percentFrom(reported, unitRatio), fmt(theirs),
         percentFrom(reported, theirs), fmt(r.iso16368_rigid), percentFrom(reported, r.iso16368_rigid),
         fmt(r.simulations), fmt(r.wall_s, 3), outcome, run]; // fmt: skip
    return el("tr", { "data-result-id": r.result_id }, cells.map((c, i) => el("td", { class: i < cells.length - 2 ? "num" : null }, c)));
  });
  const note = response
    ? null
    : el(
        "p",
        { class: "table-note" },
        "vs SR 1: the change from this sweep's value at SR 1 (read between the two nearest ratios on the log axis " +
          "when SR 1 is not in the sweep), i.e. what softer (worn) or stiffer base connections do to the threshold. " +
          "vs thesis and vs rigid: how far ours lies from the thesis's ADAMS model and from the ISO 16368 rigid-body value.",
      );
  return el(
    "div",
    {},
    el(
      "div",
      { class: "table-wrap", tabindex: "0", "aria-label": `Points of sweep ${sweep.id}` },
      el(
        "table",
        { "data-sweep-id": sweep.id },
        el("caption", {}, `Sweep ${sweep.id}: ${sweep.scenario}, ${progressText(sweep.progress)}`),
        el("thead", {}, el("tr", {}, head.map((h) => el("th", { scope: "col" }, h)))),
        el("tbody", {}, body.length ? body : el("tr", {}, el("td", { colspan: head.length }, "No results yet."))),
      ),
    ),
    note,
  );
}

function downloads(sweeps) {
  return sweeps.flatMap((s) => [
    el("li", {}, el("a", { href: `/api/sweeps/${s.id}/results?format=csv`, download: `sweep-${s.id}.csv` }, `Sweep ${s.id} results (CSV)`)),
    el("li", {}, el("a", { href: `/api/sweeps/${s.id}/results`, download: `sweep-${s.id}.json` }, `Sweep ${s.id} results (JSON)`)),
  ]);
}

async function overlayChoices(sweeps, ids) {
  const first = sweeps[0];
  const all = await api("/sweeps?limit=200");
  const same = all.filter((s) => s.kind === first.kind && s.scenario === first.scenario && s.id !== first.id);
  const box = $("overlay-choices");
  if (!same.length) {
    box.replaceChildren(el("p", {}, `No other ${first.scenario} sweeps yet.`));
    return;
  }
  box.replaceChildren(
    ...same.map((s) =>
      el(
        "label",
        {},
        el("input", { type: "checkbox", name: "overlay", value: s.id, checked: ids.includes(s.id) }),
        ` Sweep ${s.id} (${s.stiffness_ratios.length} ratios, ${s.status})`,
      ),
    ),
  );
}

function fetchAll(ids) {
  return Promise.all([
    Promise.all(ids.map((id) => api(`/sweeps/${id}`))),
    api(figurePath(ids)),
    Promise.all(ids.map((id) => api(`/sweeps/${id}/results`))),
  ]);
}

async function draw(ids, fetched = fetchAll(ids)) {
  const [sweeps, figure, results] = await fetched;
  await drawFigure($("plot"), figure);
  if (!timings.first_drawn_ms) timings.first_drawn_ms = performance.now();
  const thesis = figure.data.find((t) => t.meta?.role === "thesis" && t.x?.length);
  $("points").replaceChildren(...sweeps.map((s, i) => pointsTable(s, results[i], thesis)));
  if (sweeps[0].kind === "response") {
    $("plot-caption").textContent =
      "Pitch frequency and log decrement of each response run against bushing stiffness ratio (log axis). " +
      "Points: this service's results (hover for what produced each); open diamond: the thesis's ADAMS model " +
      "at SR 1; green band: measured on the real lift (thesis section 4.1).";
  }
  const names = sweeps.map((s) => `Sweep ${s.id}`).join(" + ");
  $("title").textContent = `${names}: ${sweeps[0].scenario}${sweeps[0].kind === "response" ? " response runs" : ""}`;
  document.title = `${names} · scissorlift`;
  const summary = sweeps.map((s, i) => {
    const missing = results[i].filter((r) => !r.success).length;
    return `Sweep ${s.id} ${s.status}: ${progressText(s.progress)}${missing ? `, ${missing} without a result` : ""}`;
  });
  setStatus($("summary"), summary.join(" · "), results.some((rows) => rows.some((r) => !r.success)) ? "error" : "info");
  return sweeps;
}

async function main() {
  const ids = sweepIds();
  const fetched = ids.length ? fetchAll(ids) : null; // under way while plotly.js is evaluated
  fetched?.catch(() => {}); // reported by draw() below
  await domReady();
  renderNav("/sweep.html");
  const nothing = (message) => nothingToShow($("summary"), message, ["figure", "tools", "points-section"]);
  if (!ids.length) {
    nothing("No sweep given: open a sweep from the list (sweep.html?ids=1).");
    return;
  }
  let sweeps;
  try {
    sweeps = await draw(ids, fetched);
  } catch (error) {
    nothing(`Could not draw: ${error.message}`);
    $("plot").dataset.state = "error";
    return;
  }
  $("downloads").replaceChildren(...downloads(sweeps));
  overlayChoices(sweeps, ids);
  $("overlay-form").addEventListener("submit", (event) => {
    event.preventDefault();
    const chosen = [...document.querySelectorAll('input[name="overlay"]:checked')].map((n) => Number(n.value));
    location.search = `?ids=${[ids[0], ...chosen].join(",")}`;
  });
  // Live: redraw while any of the sweeps still has points queued or running.
  let last = JSON.stringify(sweeps.map((s) => s.progress));
  const poll = async () => {
    if (sweeps.every((s) => FINAL.has(s.status))) return;
    try {
      const now = await Promise.all(ids.map((id) => api(`/sweeps/${id}`)));
      const key = JSON.stringify(now.map((s) => s.progress));
      sweeps = key !== last || now.some((s, i) => s.status !== sweeps[i].status) ? await draw(ids) : now;
      last = key;
    } catch (error) {
      setStatus($("summary"), `Lost contact with the service: ${error.message}`, "error");
    }
    setTimeout(poll, POLL_MS);
  };
  setTimeout(poll, POLL_MS);
}

main();
