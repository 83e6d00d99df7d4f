// limmt view: the clip table (paged, sorted and filtered on the server through /api/clips, with the --where language
// of `limmt corpus ls`) and the panel of the clip a click chooses. Every value goes in as text, never as markup:
// clip names come from files anyone may have written.
"use strict";

const state = { offset: 0, limit: 100, sort: null, where: "", chosen: null, asked: 0 };
const $ = (id) => document.getElementById(id);

async function fetchJson(url) {
  const response = await fetch(url);
  const body = await response.json();
  if (!response.ok) throw new Error(body.message || `${response.status} ${response.statusText}`);
  return body;
}

function showError(error) {
  $("error").textContent = error ? error.message : "";
  $("error").hidden = !error;
}

// A cell's text: booleans of selections as a tick, floats to 4 significant digits, unknown (null, NaN) as a dash.
function cellText(value, isSelection) {
  if (value === null || value === undefined) return "\u2014";
  if (typeof value === "boolean") return isSelection ? (value ? "\u2713" : "") : String(value);
  if (typeof value === "number" && !Number.isInteger(value)) return String(Number(value.toPrecision(4)));
  return String(value);
}

function renderHeader(columns) {
  const row = $("clips").tHead.rows[0];
  row.replaceChildren();
  const [sorted, direction] = (state.sort || "").split(":");
  for (const column of columns) {
    const th = document.createElement("th");
    th.textContent = column.header;
    th.title = `${column.path} (click to sort)`;
    if (column.path === sorted) th.setAttribute("aria-sort", direction === "desc" ? "descending" : "ascending");
    th.addEventListener("click", () => {
      // A first click sorts ascending, the next descending, and so on; read from the state now, as a second click
      // may come before the first one's page has redrawn this header.
      const [now, way] = (state.sort || "").split(":");
      const descending = column.path === now && way !== "desc";
      state.sort = `${column.path}:${descending ? "desc" : "asc"}`;
      state.offset = 0;
      load();
    });
    row.appendChild(th);
  }
}

function renderRows(page) {
  const body = $("clips").tBodies[0];
  body.replaceChildren();
  page.rows.forEach((values, i) => {
    const tr = document.createElement("tr");
    tr.dataset.index = page.indices[i];
    if (page.indices[i] === state.chosen) tr.classList.add("chosen");
    values.forEach((value, j) => {
      const td = document.createElement("td");
      const path = page.columns[j].path;
      td.textContent = cellText(value, path.startsWith("selections/"));
      if (typeof value === "number") td.classList.add("number");
      tr.appendChild(td);
    });
    tr.addEventListener("click", () => choose(page.indices[i]));
    body.appendChild(tr);
  });
}

async function load() {
  const query = new URLSearchParams({ offset: state.offset, limit: state.limit });
  if (state.sort) query.set("sort", state.sort);
  if (state.where) query.set("where", state.where);
  const asked = ++state.asked;
  try {
    const page = await fetchJson(`/api/clips?${query}`);
    if (asked !== state.asked) return; // a later request is on its way: its page is the one to show
    showError(null);
    renderHeader(page.columns);
    renderRows(page);
    const last = page.offset + page.rows.length;
    $("range").textContent = page.rows.length
      ? `clips ${page.offset + 1}\u2013${last} of ${page.matched.toLocaleString()}` +
        (page.matched === page.total ? "" : ` matching (${page.total.toLocaleString()} in all)`)
      : `no clips match (${page.total.toLocaleString()} in all)`;
    $("prev").disabled = page.offset === 0;
    $("next").disabled = last >= page.matched;
  } catch (error) {
    if (asked === state.asked) showError(error);
  }
}

async function choose(index) {
  state.chosen = index;
  for (const tr of $("clips").tBodies[0].rows) tr.classList.toggle("chosen", Number(tr.dataset.index) === index);
  try {
    const clip = await fetchJson(`/api/clip/${index}`);
    if (index !== state.chosen) return; // another row was clicked meanwhile: its answer fills the panel
    showError(null);
    $("panel").hidden = false;
    document.dispatchEvent(new CustomEvent("limmt:open", { detail: { index } })); // the player loads the clip
    $("clip-name").textContent = clip.name;
    const reason = $("clip-reason");
    reason.classList.toggle("dropped", clip.keep === false);
    if (clip.keep === null) reason.textContent = "Not scored by Stage I (run `limmt score`).";
    else if (clip.keep) reason.textContent = "Kept by Stage I.";
    else reason.textContent = `Dropped: ${clip.reason || "(no reason given)"}`;
    const list = $("clip-columns");
    list.replaceChildren();
    for (const [path, value] of Object.entries(clip.columns)) {
      const dt = document.createElement("dt");
      dt.textContent = clip.headers[path];
      dt.title = path;
      const dd = document.createElement("dd");
      dd.textContent = cellText(value, false);
      list.append(dt, dd);
    }
  } catch (error) {
    showError(error);
  }
}

async function start() {
  try {
    const info = await fetchJson("/api/corpus");
    $("title").textContent = info.name;
    document.title = `${info.name} \u2014 limmt view`;
    $("summary").textContent = `${info.kind} store (${info.subject}): ${info.clips.toLocaleString()} clips, ` +
      `${info.frames.toLocaleString()} frames` + (info.roles ? ", scored by Stage I" : ", not scored") +
      (info.run_dir ? ` \u2014 run ${info.run_dir}` : "");
    $("report-link").hidden = !info.report; // a run directory's report, served at /report
    if (info.selection) state.where = `selections/${info.selection}`;
    $("where").value = state.where;
  } catch (error) {
    showError(error);
    return;
  }
  await load();
}

$("filter").addEventListener("submit", (event) => {
  event.preventDefault();
  state.where = $("where").value.trim();
  state.offset = 0;
  load();
});
$("clear").addEventListener("click", () => {
  $("where").value = "";
  state.where = "";
  state.offset = 0;
  load();
});
$("prev").addEventListener("click", () => {
  state.offset = Math.max(0, state.offset - state.limit);
  load();
});
$("next").addEventListener("click", () => {
  state.offset += state.limit;
  load();
});
start();
