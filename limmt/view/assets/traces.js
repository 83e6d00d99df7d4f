// limmt view: the per-frame traces of what Stage I measured on the chosen clip (/api/clip/<index>/traces), one small
// line plot per series under the player, with the worst window shaded, the frames that decided a drop marked and the
// limit a series is judged against dashed. A click on a plot asks the player to go to that frame: a `limmt:seek`
// event on document with `detail: {frame}`; the cursor follows the frame the player announces (`limmt:frame`), so
// it moves with playback too. Text goes in as text, never as markup.
"use strict";

(() => {
  const HEIGHT = 56; // CSS px of one plot
  const COLOURS = { line: "#37474f", window: "rgba(255, 193, 7, 0.28)", decided: "rgba(198, 40, 40, 0.45)",
                    limit: "#e65100", cursor: "#1565c0", zero: "#cfd8dc" };
  const pane = document.getElementById("traces");
  const status = document.getElementById("traces-status");
  const plots = document.getElementById("traces-plots");
  let wanted = null; // the clip whose traces were asked for last: an older answer arriving later is dropped
  let shown = null; // the traces on the page
  let cursor = null; // the frame the player shows, drawn on every plot

  // The smallest and largest of the values that are not null ([null, null] for none); a loop, as spreading a long
  // clip's frames into Math.max overflows the stack.
  function extent(values) {
    let low = null;
    let high = null;
    for (const value of values) {
      if (value === null) continue;
      if (low === null || value < low) low = value;
      if (high === null || value > high) high = value;
    }
    return [low, high];
  }

  async function open(index) {
    wanted = index;
    shown = null;
    cursor = null;
    pane.hidden = false;
    plots.replaceChildren();
    status.textContent = "Replaying the clip for its Stage I traces\u2026";
    try {
      const response = await fetch(`/api/clip/${index}/traces`);
      const body = await response.json();
      if (index !== wanted) return;
      if (!response.ok) throw new Error(body.message || `${response.status} ${response.statusText}`);
      shown = body;
      render();
    } catch (error) {
      if (index === wanted) status.textContent = `No traces: ${error.message}`;
    }
  }

  function describe(traces) {
    const parts = [`${traces.frames} frames at ${traces.fps} fps`];
    const worst = traces.window;
    if (worst) {
      const stop = (worst.start + worst.length) / traces.fps;
      parts.push(`worst window ${worst.start_s.toFixed(1)}\u2013${stop.toFixed(1)} s shaded`);
    }
    const drop = traces.drop;
    if (drop) {
      const by = drop.term ? `${drop.term} (${drop.rule})` : drop.rule;
      parts.push(`dropped by ${by}` + (drop.frames.length ? `, its ${drop.frames.length} frames marked in red` : ""));
    }
    return parts.join("; ") + ". Click a trace to go to that frame.";
  }

  function describeAt() {
    const at = cursor === null ? "" : `Frame ${cursor} (${(cursor / shown.fps).toFixed(2)} s). `;
    status.textContent = at + describe(shown);
  }

  function render() {
    describeAt();
    plots.replaceChildren();
    for (const series of shown.series) {
      const figure = document.createElement("figure");
      figure.className = "trace";
      figure.dataset.series = series.name;
      const caption = document.createElement("figcaption");
      const peak = extent(series.values)[1];
      caption.textContent = `${series.label} (${series.unit})` +
        (peak === null ? ": no value" : `: max ${Number(peak.toPrecision(3))}`) +
        (series.limit === null ? "" : `, limit ${series.limit}`);
      const canvas = document.createElement("canvas");
      canvas.title = `${series.name}: click to go to a frame`;
      canvas.addEventListener("click", (event) => {
        const box = canvas.getBoundingClientRect();
        const share = Math.min(Math.max((event.clientX - box.left) / box.width, 0), 1);
        const frame = Math.round(share * Math.max(shown.frames - 1, 0));
        document.dispatchEvent(new CustomEvent("limmt:seek", { detail: { frame } }));
      });
      figure.append(caption, canvas);
      plots.appendChild(figure);
    }
    drawAll();
  }

  function drawAll() {
    if (!shown) return;
    for (const canvas of plots.querySelectorAll("canvas")) {
      draw(canvas, shown.series.find((series) => series.name === canvas.parentElement.dataset.series));
    }
  }

  function draw(canvas, series) {
    const ratio = window.devicePixelRatio || 1;
    const width = canvas.clientWidth || plots.clientWidth || 320;
    canvas.width = Math.round(width * ratio);
    canvas.height = Math.round(HEIGHT * ratio);
    const context = canvas.getContext("2d");
    context.scale(ratio, ratio);
    const frames = shown.frames;
    const x = (frame) => (frames > 1 ? (frame / (frames - 1)) * (width - 1) : width / 2);
    const step = frames > 1 ? (width - 1) / (frames - 1) : width;
    // The value range: the series, its limit and 0, so that a limit out of reach and the floor are both in view.
    let [low, high] = extent([...extent(series.values), series.limit, 0]);
    if (high - low < 1e-9) high = low + 1;
    const margin = 0.08 * (high - low);
    low -= margin;
    high += margin;
    const y = (value) => HEIGHT - ((value - low) / (high - low)) * HEIGHT;

    if (shown.window) {
      context.fillStyle = COLOURS.window;
      const left = x(shown.window.start) - step / 2;
      context.fillRect(left, 0, shown.window.length * step, HEIGHT);
    }
    const drop = shown.drop;
    if (drop && drop.series.includes(series.name)) {
      context.fillStyle = COLOURS.decided;
      for (const frame of drop.frames) context.fillRect(x(frame) - step / 2, 0, Math.max(step, 1), HEIGHT);
    }
    context.strokeStyle = COLOURS.zero;
    context.beginPath();
    context.moveTo(0, y(0));
    context.lineTo(width, y(0));
    context.stroke();
    if (series.limit !== null) {
      context.strokeStyle = COLOURS.limit;
      context.setLineDash([4, 3]);
      context.beginPath();
      context.moveTo(0, y(series.limit));
      context.lineTo(width, y(series.limit));
      context.stroke();
      context.setLineDash([]);
    }
    // The line, broken where a frame has no value (a foot that is not planted has no slip); a value alone between
    // gaps is a dot, as a line of one point draws nothing.
    const values = series.values;
    context.strokeStyle = COLOURS.line;
    context.fillStyle = COLOURS.line;
    context.lineWidth = 1.25;
    context.beginPath();
    values.forEach((value, frame) => {
      if (value === null) return;
      const before = frame > 0 && values[frame - 1] !== null;
      if (before) context.lineTo(x(frame), y(value));
      else context.moveTo(x(frame), y(value));
      if (!before && (frame + 1 >= values.length || values[frame + 1] === null)) {
        context.fillRect(x(frame) - 1, y(value) - 1, 2, 2);
      }
    });
    context.stroke();
    if (cursor !== null) {
      context.strokeStyle = COLOURS.cursor;
      context.lineWidth = 1;
      context.beginPath();
      context.moveTo(x(cursor), 0);
      context.lineTo(x(cursor), HEIGHT);
      context.stroke();
    }
  }

  document.addEventListener("limmt:open", (event) => open(event.detail.index));
  // The player's frame, however it got there; kept while the traces are still on their way, so they open at it.
  document.addEventListener("limmt:frame", (event) => {
    cursor = event.detail.frame;
    if (!shown) return;
    describeAt();
    drawAll();
  });
  window.addEventListener("resize", drawAll);
})();
