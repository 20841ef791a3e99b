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

function metricsTable(row) {
  const results = [];
  if (row && row.threshold !== null && row.threshold !== undefined) {
    results.push(["threshold", row.threshold, row.unit || "–"], ["ISO 16368 rigid value", row.iso16368_rigid, row.unit || "–"]);
  }
  const resultRows = results.map(([label, value, unit]) => el("tr", {}, el("th", { scope: "row" }, label), el("td", { class: "num" }, fmt(value)), el("td", {}, unit)));
  const rows = resultRows.concat(Object.entries((row && row.metrics) || {}).map(([name, value]) => {
    const [label, unit] = labelled(name);
    return el("tr", {}, el("th", { scope: "row" }, label), el("td", { class: "num" }, fmt(value)), el("td", {}, unit));
  }));
  if (!rows.length) return el("p", {}, "This run stored no metrics.");
  return el(
    "div",
    { class: "table-wrap", tabindex: "0", "aria-label": "Metrics" },
    el("table", {}, el("thead", {}, el("tr", {}, ["Metric", "Value", "Unit"].map((h) => el("th", { scope: "col" }, h)))), el("tbody", {}, rows)),
  );
}

async function main() {
  const params = new URLSearchParams(location.search);
  const resultId = Number(params.get("result"));
  const sweepId = Number(params.get("sweep"));
  const hasSweep = Number.isInteger(sweepId) && sweepId > 0;
  const valid = Number.isInteger(resultId) && resultId > 0;
  const fetched = valid // under way while plotly.js is evaluated
    ? Promise.all([api(`/results/${resultId}/figure`), hasSweep ? api(`/sweeps/${sweepId}/results`) : Promise.resolve([])])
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
    const [figure, rows] = await fetched;
    await drawFigure($("plot"), figure);
    const row = rows.find((r) => r.result_id === resultId);
    $("title").textContent = `Run ${resultId}${row ? `: SR ${fmt(row.stiffness_ratio, 3)}` : ""}`;
    document.title = `Run ${resultId} · scissorlift`;
    const prov = row?.provenance || {};
    setStatus(
      $("summary"),
      row
        ? `Computed by code ${prov.code_version ?? "unknown"} on ${prov.engine ?? "unknown engine"}, time step ${prov.time_step_s ?? "?"} s, parameters ${String(prov.params_hash ?? "unknown").slice(0, 12)}.`
        : "",
    );
    $("metrics").replaceChildren(metricsTable(row));
  } catch (error) {
    nothing(`Could not draw the run: ${error.message}`);
    $("plot").dataset.state = "error";
  }
}

main();
