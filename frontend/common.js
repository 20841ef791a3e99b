// Shared by every page: the /api client, the nav bar, small DOM and number helpers.

export class ApiError extends Error {
  constructor(status, detail) {
    super(ApiError.describe(status, detail));
    this.status = status;
    this.detail = detail;
  }

  // The API's 422 body is {"detail": [{"field", "msg"}, ...]}; other errors {"detail": "text"}.
  static describe(status, detail) {
    if (Array.isArray(detail)) return detail.map((d) => d.msg || JSON.stringify(d)).join("; ");
    return `${status}: ${typeof detail === "string" ? detail : JSON.stringify(detail)}`;
  }
}

export async function api(path, { method = "GET", body, form } = {}) {
  const init = { method, headers: { Accept: "application/json" } };
  const token = sessionStorage.getItem("scissorlift-token");
  if (token) init.headers.Authorization = `Bearer ${token}`;
  if (body !== undefined) {
    init.headers["Content-Type"] = "application/json";
    init.body = JSON.stringify(body);
  } else if (form !== undefined) {
    init.body = form;
  }
  const response = await fetch(`/api${path}`, init);
  const text = await response.text();
  let parsed = null;
  try {
    parsed = text ? JSON.parse(text) : null;
  } catch {
    parsed = text;
  }
  if (!response.ok) throw new ApiError(response.status, parsed && parsed.detail !== undefined ? parsed.detail : parsed);
  return parsed;
}

export function el(tag, attrs = {}, ...children) {
  const node = document.createElement(tag);
  for (const [key, value] of Object.entries(attrs)) {
    if (value === undefined || value === null || value === false) continue;
    if (key === "class") node.className = value;
    else if (key === "text") node.textContent = value;
    else if (key.startsWith("on")) node.addEventListener(key.slice(2), value);
    else node.setAttribute(key, value === true ? "" : value);
  }
  for (const child of children.flat()) {
    if (child === undefined || child === null || child === false) continue;
    node.append(child instanceof Node ? child : document.createTextNode(String(child)));
  }
  return node;
}

export const NAV = [
  { href: "/", label: "Sweeps" },
  { href: "/chapter4.html", label: "Chapter 4" },
  { href: "/diagnosis.html", label: "Diagnosis" },
  { href: "/docs", label: "API docs" },
];

export function renderNav(current) {
  const nav = document.getElementById("nav");
  if (!nav) return;
  const list = el("ul");
  for (const item of NAV) {
    const link = el("a", { href: item.href, "aria-current": item.href === current ? "page" : null }, item.label);
    list.append(el("li", {}, link));
  }
  nav.replaceChildren(el("a", { href: "/", class: "brand" }, "scissorlift"), list);
}

export function fmt(value, digits = 4) {
  if (value === null || value === undefined) return "–";
  if (typeof value === "number") return Number.isInteger(value) ? String(value) : value.toPrecision(digits).replace(/\.?0+$/, "");
  return String(value);
}

// A change in per cent as "+4.2" / "−4.2" / "±0.0" (one decimal; the sign of what is shown).
export function signedPercent(change) {
  const text = Math.abs(change).toFixed(1);
  return `${Number(text) === 0 ? "±" : change > 0 ? "+" : "−"}${text}`;
}

export function fmtTime(iso) {
  const date = new Date(iso);
  return Number.isNaN(date.getTime()) ? iso : date.toLocaleString([], { dateStyle: "short", timeStyle: "medium" });
}

// A compact view of a sweep's ratios: the list when short, else "low … high (n)".
export function fmtRatios(ratios) {
  if (!ratios || ratios.length === 0) return "–";
  if (ratios.length <= 6) return ratios.map((r) => fmt(r, 3)).join(", ");
  return `${fmt(ratios[0], 3)} … ${fmt(ratios[ratios.length - 1], 3)} (${ratios.length})`;
}

export function progressText(p) {
  const parts = [`${p.done}/${p.total} done`];
  if (p.running) parts.push(`${p.running} running`);
  if (p.failed) parts.push(`${p.failed} failed`);
  if (p.cancelled) parts.push(`${p.cancelled} cancelled`);
  return parts.join(", ");
}

export const FINAL = new Set(["done", "failed", "cancelled"]);

export function setStatus(node, text, kind = "info") {
  node.textContent = text;
  node.dataset.kind = kind;
}

// A page with nothing to draw: say why in `summary` and hide the parts (ids) that would stand empty.
export function nothingToShow(summary, message, parts) {
  setStatus(summary, message, "error");
  for (const id of parts) document.getElementById(id).hidden = true;
}

// Draw a server-built figure; resolves when plotly.js has drawn it. Marks the container for tests.
// Plot pages load their module async, so it can fetch while plotly.js (deferred) is evaluated.
// readyState turns "interactive" once the document is parsed, before deferred scripts run.
export async function domReady() {
  if (document.readyState === "loading") {
    await new Promise((resolve) => document.addEventListener("DOMContentLoaded", resolve, { once: true }));
  }
}

export async function plotlyReady() {
  if (!window.Plotly && document.readyState !== "complete") {
    await new Promise((resolve) => window.addEventListener("load", resolve, { once: true }));
  }
  if (!window.Plotly) throw new Error("plotly.js did not load (/vendor/plotly.min.js)");
  return window.Plotly;
}

// Plotly does not wrap titles: break the server's title to the container's width.
function fitTitle(layout, width) {
  const title = layout.title;
  if (!title || typeof title.text !== "string" || !width) return layout;
  const perLine = Math.max(20, Math.floor(width / 9.5));
  const lines = [];
  for (const word of title.text.split(" ")) {
    const last = lines.length - 1;
    if (last >= 0 && (lines[last] + " " + word).length <= perLine) lines[last] += ` ${word}`;
    else lines.push(word);
  }
  const margin = { ...(layout.margin || {}) };
  margin.t = (margin.t ?? 60) + 20 * (lines.length - 1);
  const narrow = width < 600 ? { font: { ...(layout.font || {}), size: 12 }, margin: { ...margin, l: 56, r: 8 } } : {};
  return { ...layout, margin, title: { ...title, text: lines.join("<br>") }, ...narrow };
}

export async function drawFigure(container, figure) {
  await plotlyReady();
  figure = { ...figure, layout: fitTitle(figure.layout, container.clientWidth) };
  const config = { responsive: true, displaylogo: false, toImageButtonOptions: { format: "png" } };
  await window.Plotly.react(container, figure.data, figure.layout, config);
  container.dataset.state = "drawn";
  container.dataset.drawnMs = String(Math.round(performance.now()));
  return container;
}
