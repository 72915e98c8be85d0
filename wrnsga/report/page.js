// The report page: draws the figures embedded in #report-data (wrnsga-report/1, see
// docs/REPORT.md) with the inline plotly.js, and wires brushing, the picks table and the plan
// selector. Nothing is fetched; every DOM text is set with textContent (mission strings are data).
"use strict";
// body[data-ready] is "true" once every figure is drawn, "failed" if anything threw: tests and
// scripts wait for the attribute instead of guessing a delay; the error also goes to the console.
function reportPage() {
  const DATA = JSON.parse(document.getElementById("report-data").textContent);
  const NAMES = DATA.objectives;
  const TABLE = DATA.table;
  const N = TABLE.index.length;
  const CONFIG = { displaylogo: false, responsive: true };
  const PICKED = new Set(DATA.picks.map((p) => p.index));
  const ROW_OF = new Map(TABLE.index.map((index, row) => [index, row]));
  const LIST_LIMIT = 60; // brushed plans listed by index; more are only counted

  function element(tag, text, className) {
    const node = document.createElement(tag);
    if (text !== undefined && text !== null) node.textContent = text;
    if (className) node.className = className;
    return node;
  }

  // Objectives in an operator's units (as `wrnsga pick` prints them); null: an invalid plan.
  function formatObjective(name, value) {
    if (value === null || value === undefined) return "\u2014";
    switch (name) {
      case "cost": return Math.round(value).toLocaleString("en");
      case "makespan_s":
      case "flight_time_s": return (value / 60).toFixed(0) + " min";
      case "risk_pct": return value.toFixed(2) + " %";
      case "uavs": return String(Math.round(value));
      case "fuel_kg": return value.toFixed(0) + " kg";
      case "distance_nm": return value.toFixed(0) + " NM";
      default: return String(value);
    }
  }
  const SHORT = { cost: "cost", makespan_s: "makespan", risk_pct: "risk", uavs: "UAVs", fuel_kg: "fuel",
                  flight_time_s: "flight time", distance_nm: "distance" };

  function objectivesLine(objectives) {
    return NAMES.map((name) => SHORT[name] + " " + formatObjective(name, objectives[name])).join(", ");
  }

  function rowObjectives(row) {
    const out = {};
    NAMES.forEach((name) => { out[name] = TABLE[name][row]; });
    return out;
  }

  // ---- header ----------------------------------------------------------------------------
  document.getElementById("title").textContent = "wrnsga report: " + DATA.title;
  const run = DATA.run;
  const facts = [DATA.mission, N + " valid plans of " + DATA.n_plans + " in front.json"];
  if (run.seed !== undefined) facts.push("seed " + run.seed);
  if (run.generations !== undefined) facts.push(run.generations + " generations");
  if (run.stopped_by !== undefined) facts.push("stopped by " + run.stopped_by);
  if (run.n_islands !== undefined) facts.push(run.n_islands + " island(s)");
  facts.push("run directory " + run.dir);
  document.getElementById("run-info").textContent = facts.join(" \u00b7 ");
  const notes = document.getElementById("notes");
  DATA.notes.forEach((note) => notes.appendChild(element("li", note)));

  const rendering = [];

  // ---- parallel coordinates and brushing -------------------------------------------------
  const parcoords = DATA.figures.parcoords;
  // the axis values are not repeated in the figure: they are the objective table's columns
  parcoords.data[0].dimensions.forEach((dimension, m) => { dimension.values = TABLE[NAMES[m]]; });
  const parcoordsDiv = document.getElementById("parcoords");

  // A dimension's constraintrange is null, [lo, hi] or [[lo, hi], ...] (several ranges).
  function ranges(constraint) {
    if (!constraint || constraint.length === 0) return null;
    return Array.isArray(constraint[0]) ? constraint : [constraint];
  }

  function brushedRows() {
    const dimensions = parcoordsDiv.data ? parcoordsDiv.data[0].dimensions : [];
    // each axis's own values: dragging an axis title reorders `dimensions`
    const active = dimensions.map((d) => [d.values, ranges(d.constraintrange)]).filter((pair) => pair[1] !== null);
    const rows = [];
    for (let row = 0; row < N; row++) {
      const inside = active.every(([values, rs]) => rs.some((r) => values[row] >= r[0] && values[row] <= r[1]));
      if (inside) rows.push(row);
    }
    return { rows: rows, brushed: active.length };
  }

  function updateBrush() {
    const { rows, brushed } = brushedRows();
    const count = document.getElementById("brush-count");
    count.textContent = brushed
      ? rows.length + " of " + N + " plans inside the brushed ranges (on " + brushed + (brushed === 1 ? " axis)" : " axes)")
      : "No brushing: all " + N + " plans shown.";
    count.dataset.selected = String(rows.length);
    const list = document.getElementById("brushed-plans");
    list.replaceChildren();
    if (!brushed) return;
    const indices = rows.map((row) => TABLE.index[row]).sort((a, b) => a - b);
    indices.slice(0, LIST_LIMIT).forEach((index) => {
      const button = element("button", "plan " + index, PICKED.has(index) ? "picked" : "");
      button.type = "button";
      button.title = objectivesLine(rowObjectives(ROW_OF.get(index)));
      button.addEventListener("click", () => showPlan(index));
      list.appendChild(button);
    });
    if (indices.length > LIST_LIMIT) list.appendChild(element("span", " and " + (indices.length - LIST_LIMIT) + " more"));
  }

  rendering.push(Plotly.newPlot(parcoordsDiv, parcoords.data, parcoords.layout, CONFIG).then((gd) => {
    gd.on("plotly_restyle", updateBrush);
    updateBrush();
  }));
  document.getElementById("clear-brush").addEventListener("click", () => {
    const update = {};
    NAMES.forEach((_, m) => { update["dimensions[" + m + "].constraintrange"] = null; });
    Plotly.restyle(parcoordsDiv, update, [0]);
  });

  // ---- picks table -----------------------------------------------------------------------
  document.getElementById("picks-help").textContent =
    "What `wrnsga pick --profile P` proposes (-k " + DATA.pick.k + ", " + DATA.pick.method +
    "), each explained against the front's median plan. Click a row to see the plan.";
  const picksTable = document.getElementById("picks-table");
  const head = element("tr");
  ["profile", "rank", "plan", "why"].concat(NAMES.map((n) => SHORT[n])).forEach((h) => head.appendChild(element("th", h)));
  picksTable.tHead.appendChild(head);
  DATA.picks.forEach((pick) => {
    const tr = element("tr");
    tr.dataset.index = String(pick.index);
    [pick.profile, String(pick.rank), String(pick.index), pick.explanation].forEach((cell) => tr.appendChild(element("td", cell)));
    NAMES.forEach((name) => tr.appendChild(element("td", formatObjective(name, pick.objectives[name]), "number")));
    tr.addEventListener("click", () => showPlan(pick.index));
    picksTable.tBodies[0].appendChild(tr);
  });

  // ---- chosen plan -----------------------------------------------------------------------
  const select = document.getElementById("plan-select");
  DATA.order.forEach((index) => {
    const plan = DATA.plans[String(index)];
    const option = element("option", "plan " + index + " (" + plan.reasons.join(", ") + ")");
    option.value = String(index);
    select.appendChild(option);
  });
  select.addEventListener("change", () => showPlan(Number(select.value)));
  const indexInput = document.getElementById("plan-index");
  function showTypedIndex() { if (indexInput.value !== "") showPlan(Number(indexInput.value)); }
  document.getElementById("plan-index-show").addEventListener("click", showTypedIndex);
  indexInput.addEventListener("keydown", (event) => { if (event.key === "Enter") showTypedIndex(); });

  function copy(value) { return JSON.parse(JSON.stringify(value)); } // plotly keeps and edits what it is given

  function showPlan(index) {
    const summary = document.getElementById("plan-summary");
    const plan = DATA.plans[String(index)];
    picksTable.querySelectorAll("tbody tr").forEach((tr) => tr.classList.toggle("chosen", tr.dataset.index === String(index)));
    indexInput.value = String(index);
    if (plan) {
      select.value = String(index);
      const state = plan.valid ? "valid" : "INVALID (" + plan.violations + " violations)";
      summary.textContent = "Plan " + index + ", " + state + ", in the page as " + plan.reasons.join(", ") + ": " +
        objectivesLine(plan.objectives) + ".";
      const map = DATA.figures.map;
      document.getElementById("plan-file").hidden = false;
      document.getElementById("plan-json").textContent = JSON.stringify(plan.plan, null, 2);
      return Promise.all([
        Plotly.react("map", copy(map.data).concat(copy(plan.routes)), copy(map.layout), CONFIG),
        Plotly.react("gantt", copy(plan.gantt.data), copy(plan.gantt.layout), CONFIG),
      ]);
    }
    Plotly.purge("map");
    Plotly.purge("gantt");
    document.getElementById("plan-file").hidden = true;
    const row = ROW_OF.get(index);
    if (row === undefined) {
      summary.textContent = "No valid plan with index " + index + " in front.json.";
    } else {
      summary.textContent = "Plan " + index + ": " + objectivesLine(rowObjectives(row)) + ". Its map and timeline " +
        "are not in this page (only the picked plans are); `wrnsga report " + run.dir + " --plan " + index +
        "` adds them.";
    }
    return Promise.resolve();
  }

  if (DATA.order.length) rendering.push(showPlan(DATA.order[0]));

  // ---- convergence -----------------------------------------------------------------------
  const convergence = DATA.figures.convergence;
  if (convergence) {
    rendering.push(Plotly.newPlot("convergence", convergence.data, convergence.layout, CONFIG));
  } else {
    document.getElementById("convergence-note").textContent = "The run kept no per-generation history.";
  }

  return Promise.all(rendering);
}

try {
  reportPage().then(
    () => { document.body.dataset.ready = "true"; },
    (error) => { document.body.dataset.ready = "failed"; console.error("report: a figure failed to draw:", error); });
} catch (error) {
  document.body.dataset.ready = "failed";
  throw error;
}
