// The run page: one stored time series (thesis Figs. 10-12) with its metrics.
import { api, domReady, drawFigure, el, fmt, nothingToShow, renderNav, setStatus } from "./common.js";

const $ = (id) => document.getElementById(id);
const UNITS = [["_m_per_s2", "m/s²"], ["_hz", "Hz"], ["_N", "N"], ["_s", "s"], ["_deg", "deg"], ["_mm", "mm"], ["_m", "m"]];

function labelled(name) {
  for (const [suffix, unit] of UNITS) {
    if (name.endsWith(suffix)) return [name.slice(0, -suffix.length).replace(/_/g, " "), unit];
  }
  return [name.replace(/_/g, " "), "–"];
}

function measuredText(target) {
  if (!target || target.measured_low === null || target.measured_low === undefined) return "–";
  return target.measured_low === target.measured_high ? fmt(target.measured_low) : `${fmt(target.measured_low)}–${fmt(target.measured_high)}`;
}

// Ours beside the thesis: a threshold with the thesis model's value at this SR; a response run's
// metrics with section 4.1's thesis model (at SR 1) and measured values, where the thesis has them.
function metricsTable(result) {
  const validation = result.thesis_validation || {};
  const lines = [];
  if (result.threshold !== null && result.threshold !== undefined) {
    lines.push(["threshold", result.threshold, result.unit || "–", fmt(result.thesis_threshold), "–"]);
    lines.push(["ISO 16368 rigid value", result.iso16368_rigid, result.unit || "–", "–", "–"]);
  }
  for (const [name, value] of Object.entries(result.metrics || {})) {
    const [label, unit] = labelled(name);
    const target = validation[name];
    lines.push([label, value, unit, fmt(target?.thesis_model), measuredText(target)]);
  }
  if (!lines.length) return el("p", {}, "This run stored no metrics.");
  const head = ["Metric", "Ours", "Thesis model", "Measured (thesis 4.1)", "Unit"];
  const rows = lines.map(([label, value, unit, thesis, measured]) =>
    el("tr", { "data-metric": label }, el("th", { scope: "row" }, label), el("td", { class: "num" }, fmt(value)), el("td", { class: "num" }, thesis), el("td", { class: "num" }, measured), el("td", {}, unit)),
  );
  return el(
    "div",
    { class: "table-wrap", tabindex: "0", "aria-label": "Metrics" },
    el("table", {}, el("thead", {}, el("tr", {}, head.map((h) => el("th", { scope: "col" }, h)))), el("tbody", {}, rows)),
  );
}

async function main() {
  const params = new URLSearchParams(location.search);
  const resultId = Number(params.get("result"));
  const sweepId = Number(params.get("sweep"));
  const hasSweep = Number.isInteger(sweepId) && sweepId > 0;
  const valid = Number.isInteger(resultId) && resultId > 0;
  const fetched = valid // under way while plotly.js is evaluated
    ? Promise.all([api(`/results/${resultId}/figure`), api(`/results/${resultId}`)])
    : null;
  fetched?.catch(() => {}); // reported below
  await domReady();
  renderNav("/run.html");
  const nothing = (message) => nothingToShow($("summary"), message, ["figure", "metrics-section"]);
  if (!valid) {
    nothing("No run given: open one from a sweep's points (run.html?result=1).");
    return;
  }
  if (hasSweep) {
    $("back").href = `/sweep.html?ids=${sweepId}`;
    $("back").textContent = `← Sweep ${sweepId}`;
  }
  $("download").href = `/api/results/${resultId}/timeseries`;
  $("download").setAttribute("download", `run-${resultId}.json`);
  try {
    const [figure, result] = await fetched;
    await drawFigure($("plot"), figure);
    $("title").textContent = `Run ${resultId}: ${result.scenario ?? result.kind} at SR ${fmt(result.stiffness_ratio, 3)}`;
    document.title = `Run ${resultId} · scissorlift`;
    if (!hasSweep && result.sweep_ids.length) {
      $("back").href = `/sweep.html?ids=${result.sweep_ids[0]}`;
      $("back").textContent = `← Sweep ${result.sweep_ids[0]}`;
    }
    const prov = result.provenance || {};
    // a fall arrest steps its model finer than the requested step (docs/model.md): say both
    const modelStep = prov.conditions?.model_time_step_s;
    const step = `time step ${prov.time_step_s ?? "?"} s${modelStep && modelStep !== prov.time_step_s ? ` (model stepped at ${modelStep} s)` : ""}`;
    setStatus(
      $("summary"),
      `Computed by code ${prov.code_version ?? "unknown"} on ${prov.engine ?? "unknown engine"}, ${step}, parameters ${String(prov.params_hash ?? "unknown").slice(0, 12)}.`,
    );
    $("metrics").replaceChildren(metricsTable(result));
  } catch (error) {
    nothing(`Could not draw the run: ${error.message}`);
    $("plot").dataset.state = "error";
  }
}

main();
