// Checks a sweep or batch body against GET /api/limits before it is sent, with the API's own
// wording (app.api.errors.describe_error): "<field>=<value> is outside the allowed range <a..b unit>",
// "<field> must have <a..b> items (got <n>)", "<field>: <message>".

// Python's repr() of a JSON value as the API received it, so messages match character for character.
export function pyRepr(value) {
  if (value === null || value === undefined) return "None";
  if (value === true) return "True";
  if (value === false) return "False";
  if (typeof value === "string") {
    const quote = value.includes("'") && !value.includes('"') ? '"' : "'";
    const body = value.replace(/\\/g, "\\\\").replace(/\n/g, "\\n").replace(/\t/g, "\\t");
    return quote + (quote === "'" ? body.replace(/'/g, "\\'") : body) + quote;
  }
  if (typeof value === "number") {
    const json = JSON.stringify(value);
    if (/^-?\d+$/.test(json)) return json; // JSON integer: Python reads an int
    return pyFloatRepr(value);
  }
  if (Array.isArray(value)) return `[${value.map(pyRepr).join(", ")}]`;
  return JSON.stringify(value);
}

// Python float repr: shortest round-trip digits, exponent form below 1e-4 or from 1e16.
function pyFloatRepr(x) {
  if (!Number.isFinite(x)) return Number.isNaN(x) ? "nan" : x > 0 ? "inf" : "-inf";
  const [mantissa, exponentText] = x.toExponential().split("e");
  const exponent = Number(exponentText);
  const negative = mantissa.startsWith("-");
  const digits = mantissa.replace("-", "").replace(".", "");
  const sign = negative ? "-" : "";
  if (exponent < -4 || exponent >= 16) {
    const m = digits.length > 1 ? `${digits[0]}.${digits.slice(1)}` : digits;
    const e = `${exponent < 0 ? "-" : "+"}${String(Math.abs(exponent)).padStart(2, "0")}`;
    return `${sign}${m}e${e}`;
  }
  if (exponent < 0) return `${sign}0.${"0".repeat(-exponent - 1)}${digits}`;
  const whole = digits.slice(0, exponent + 1).padEnd(exponent + 1, "0");
  const fraction = digits.slice(exponent + 1) || "0";
  return `${sign}${whole}.${fraction}`;
}

// Pydantic's lax float parsing: numbers, and strings that read as one.
function asNumber(value) {
  if (typeof value === "number") return Number.isFinite(value) ? value : null;
  if (typeof value === "string" && /^\s*[-+]?(\d+\.?\d*|\.\d+)([eE][-+]?\d+)?\s*$/.test(value)) return Number(value);
  return null;
}

// Pydantic's lax booleans: true/false, 0/1 and the strings it reads as yes or no.
const BOOL_WORDS = new Set(["0", "1", "f", "t", "n", "y", "no", "yes", "off", "on", "false", "true"]);
function isPydanticBool(value) {
  if (typeof value === "boolean") return true;
  if (typeof value === "number") return value === 0 || value === 1;
  return typeof value === "string" && BOOL_WORDS.has(value.toLowerCase());
}

function choices(values) {
  const quoted = values.map((v) => `'${v}'`);
  return quoted.length > 1 ? `${quoted.slice(0, -1).join(", ")} or ${quoted[quoted.length - 1]}` : quoted[0];
}

function rangeMessage(field, value, range) {
  return `${field}=${pyRepr(value)} is outside the allowed range ${range.text}`;
}

function countMessage(field, items, range) {
  return `${field} must have ${range.text} items (got ${items.length})`;
}

const OPTION_TYPES = {
  platform_height_m: "range",
  loads: "bool",
  time_step_s: "range",
  resolution: "choice",
  push: "choice",
  speed_m_per_s: "range",
  drop_height_m: "range",
  absorber_force_n: "range",
  duration_s: "range",
  force_csv: "text",
};

function extraMessage(field, allowed) {
  return `${field}: Extra inputs are not permitted (the fields here are ${allowed.join(", ")})`;
}

function join(prefix, name) {
  return prefix ? `${prefix}.${name}` : name;
}

// Errors [{field, msg}] of one sweep body, `prefix` being e.g. "sweeps[2]" inside a batch.
export function validateSweep(body, limits, prefix = "") {
  const errors = [];
  const add = (field, msg) => errors.push({ field, msg });
  const where = prefix || "body";
  if (body === null || typeof body !== "object" || Array.isArray(body)) {
    add(where, `${where}: Input should be a valid dictionary or object to extract fields from`);
    return errors;
  }
  const fields = limits.fields.sweep;
  for (const key of Object.keys(body)) if (!fields.includes(key)) add(join(prefix, key), extraMessage(join(prefix, key), fields));
  const kind = body.kind === undefined ? "threshold" : body.kind;
  if (!["threshold", "response"].includes(kind)) add(join(prefix, "kind"), `${join(prefix, "kind")}: Input should be 'threshold' or 'response'`);
  if (body.scenario !== undefined && body.scenario !== null && !limits.scenarios.includes(body.scenario)) {
    add(join(prefix, "scenario"), `${join(prefix, "scenario")}: Input should be ${choices(limits.scenarios)}`);
  }
  if (body.test !== undefined && body.test !== null && !limits.response_tests.includes(body.test)) {
    add(join(prefix, "test"), `${join(prefix, "test")}: Input should be ${choices(limits.response_tests)}`);
  }
  const ratiosField = join(prefix, "stiffness_ratios");
  const ratios = body.stiffness_ratios;
  if (!Array.isArray(ratios)) {
    add(ratiosField, rangeMessage(ratiosField, ratios, limits.ranges.stiffness_ratios));
  } else {
    const count = limits.counts.stiffness_ratios;
    if (ratios.length < count.low || ratios.length > count.high) add(ratiosField, countMessage(ratiosField, ratios, count));
    else
      ratios.forEach((ratio, i) => {
        const number = asNumber(ratio);
        const range = limits.ranges.stiffness_ratios;
        if (number === null || number < range.low || number > range.high) add(`${ratiosField}[${i}]`, rangeMessage(`${ratiosField}[${i}]`, ratio, range));
      });
  }
  const options = body.options === undefined ? {} : body.options;
  const optionsField = join(prefix, "options");
  if (options === null || typeof options !== "object" || Array.isArray(options)) {
    add(optionsField, `${optionsField}: Input should be a valid dictionary or object to extract fields from`);
    return errors;
  }
  for (const [name, value] of Object.entries(options)) {
    const field = `${optionsField}.${name}`;
    const type = OPTION_TYPES[name];
    if (type === undefined) add(field, extraMessage(field, limits.fields.options));
    else if (value === null) continue;
    else if (type === "range") {
      const number = asNumber(value);
      const range = limits.ranges[name];
      if (number === null || number < range.low || number > range.high) add(field, rangeMessage(field, value, range));
    } else if (type === "bool" && !isPydanticBool(value)) {
      const readable = typeof value === "number" || typeof value === "string";
      add(field, `${field}: Input should be a valid boolean${readable ? ", unable to interpret input" : ""}`);
    }
    else if (type === "choice" && !limits.choices[name].includes(value)) add(field, `${field}: Input should be ${choices(limits.choices[name])}`);
    else if (type === "text" && typeof value !== "string") add(field, `${field}: Input should be a valid string`);
    else if (type === "text" && value.length > limits.max_force_csv_chars) add(field, `${field}: String should have at most ${limits.max_force_csv_chars} characters`);
  }
  if (errors.length) return errors;
  // The API's cross-field rules (SweepIn._target_matches_kind) run once the fields are valid.
  const whole = (msg) => add(where, `${where}: ${msg}`);
  const has = (key) => body[key] !== undefined && body[key] !== null;
  if (kind === "threshold" && (!has("scenario") || has("test"))) {
    whole(`kind=threshold needs scenario (one of ${limits.scenarios.join(", ")}) and no test`);
  } else if (kind === "response" && (!has("test") || has("scenario"))) {
    whole(`kind=response needs test (one of ${limits.response_tests.join(", ")}) and no scenario`);
  } else {
    const given = (name) => options[name] !== undefined && options[name] !== null;
    for (const name of ["drop_height_m", "force_csv", "absorber_force_n"]) {
      if (given(name) && body.scenario !== "fall-arrest") {
        whole(`options.${name} applies only to scenario fall-arrest`);
        return errors;
      }
    }
    if (given("absorber_force_n") && given("force_csv")) {
      whole("options.absorber_force_n builds the force history, so not with options.force_csv");
      return errors;
    }
    if (given("speed_m_per_s") && kind === "threshold" && body.scenario !== "pothole") {
      whole("options.speed_m_per_s applies only to scenario pothole (the curb threshold is a speed) and to kind=response");
      return errors;
    }
    if (given("push") && body.scenario !== "lateral") {
      whole("options.push applies only to scenario lateral");
      return errors;
    }
    if (given("duration_s") && kind !== "response") {
      whole("options.duration_s applies only to kind=response");
    }
  }
  return errors;
}

export function validateBatch(body, limits) {
  if (body === null || typeof body !== "object" || Array.isArray(body) || !("sweeps" in body)) {
    return [{ field: "sweeps", msg: 'a batch file holds {"sweeps": [sweep, ...]}' }];
  }
  const extra = Object.keys(body).filter((k) => !limits.fields.batch.includes(k));
  if (extra.length) return extra.map((k) => ({ field: k, msg: extraMessage(k, limits.fields.batch) }));
  const items = body.sweeps;
  const count = limits.counts.sweeps;
  if (!Array.isArray(items)) return [{ field: "sweeps", msg: "sweeps: Input should be a valid list" }];
  if (items.length < count.low || items.length > count.high) return [{ field: "sweeps", msg: countMessage("sweeps", items, count) }];
  return items.flatMap((sweep, i) => validateSweep(sweep, limits, `sweeps[${i}]`));
}

// n stiffness ratios spaced evenly in log between low and high, to 3 significant figures.
export function logSpaced(low, high, n) {
  if (n === 1) return [low];
  const out = [];
  for (let i = 0; i < n; i += 1) {
    const value = i === 0 ? low : i === n - 1 ? high : low * (high / low) ** (i / (n - 1));
    out.push(Number(value.toPrecision(3)));
  }
  return out;
}
