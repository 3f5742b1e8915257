// Runup pages: live progress over server-sent events, job submission with fetch, a frame
// player. Plain JavaScript, no libraries, so the pages work without any CDN.
"use strict";

const FINAL = ["succeeded", "failed", "cancelled"];

function fmtDuration(s) {
  if (s === null || s === undefined) return "";
  s = Math.round(s);
  if (s < 60) return s + " s";
  if (s < 3600) return Math.floor(s / 60) + " min " + String(s % 60).padStart(2, "0") + " s";
  return Math.floor(s / 3600) + " h " + String(Math.floor((s % 3600) / 60)).padStart(2, "0") + " min";
}

// Update every element showing job `job` (bars, state labels, ETA, step) from its resource.
function showJob(job) {
  const pct = Math.round(job.progress * 1000) / 10;
  document.querySelectorAll('.bar[data-job="' + job.id + '"]').forEach((bar) => {
    bar.setAttribute("aria-valuenow", String(pct));
    bar.dataset.state = job.state;
    bar.className = "bar state-" + job.state;
    bar.querySelector(".fill").style.width = pct + "%";
    bar.querySelector(".pct").textContent = pct + " %";
  });
  document.querySelectorAll('[data-job="' + job.id + '"] [data-role="state"]').forEach((el) => {
    el.textContent = job.state;
    el.className = "state state-" + job.state;
  });
  document.querySelectorAll('[data-job="' + job.id + '"] [data-role="eta"]').forEach((el) => {
    const running = job.state === "running" && job.eta_s !== null;
    el.textContent = running ? (el.closest("td") ? fmtDuration(job.eta_s)
                                                 : "· about " + fmtDuration(job.eta_s) + " left") : "";
  });
  document.querySelectorAll('[data-job="' + job.id + '"] [data-role="step"]').forEach((el) => {
    el.textContent = String(job.step);
  });
  document.querySelectorAll('[data-job="' + job.id + '"] [data-role="sim"]').forEach((el) => {
    el.textContent = job.sim_time.toPrecision(3).replace(/\.?0+$/, "");
  });
}

// Follow one job until it ends; onEnd gets the final state. A browser opens only ~6
// connections per server over HTTP/1.1 and every EventSource holds one, so at most
// MAX_STREAMS jobs stream at once; the others wait in `pending` and are polled meanwhile.
const MAX_STREAMS = 3;
const following = new Set();
const pending = new Map(); // job id -> onEnd
let pollTimer = null;

function follow(jobId, onEnd) {
  if (following.has(jobId) || !window.EventSource) return;
  if (following.size >= MAX_STREAMS) {
    pending.set(jobId, onEnd);
    startPolling();
    return;
  }
  pending.delete(jobId);
  following.add(jobId);
  const es = new EventSource("/v1/jobs/" + jobId + "/events");
  const done = () => {
    es.close();
    following.delete(jobId);
    const next = pending.keys().next();
    if (!next.done) follow(next.value, pending.get(next.value));
  };
  es.addEventListener("progress", (ev) => showJob(JSON.parse(ev.data)));
  es.addEventListener("end", (ev) => {
    done();
    if (onEnd) onEnd(JSON.parse(ev.data));
  });
  es.onerror = () => {
    // The browser reconnects by itself; a closed stream (404, server gone) stops here.
    if (es.readyState === EventSource.CLOSED) done();
  };
}

function startPolling() {
  if (pollTimer) return;
  pollTimer = setInterval(async () => {
    if (pending.size === 0) {
      clearInterval(pollTimer);
      pollTimer = null;
      return;
    }
    try {
      const resp = await fetch("/v1/jobs?limit=200", { credentials: "same-origin" });
      if (!resp.ok) return;
      for (const job of (await resp.json()).items) {
        if (!pending.has(job.id)) continue;
        showJob(job);
        if (FINAL.includes(job.state)) {
          const onEnd = pending.get(job.id);
          pending.delete(job.id);
          if (onEnd) onEnd({ state: job.state, error: job.error });
        }
      }
    } catch (e) {
      // the server is away for a moment: try again on the next tick
    }
  }, 2000);
}

function addRow(job) {
  const tbody = document.querySelector("#jobs tbody");
  if (!tbody || tbody.querySelector('tr[data-job="' + job.id + '"]')) return;
  const pct = Math.round(job.progress * 1000) / 10;
  const tr = document.createElement("tr");
  tr.dataset.job = job.id;
  const cells = [
    ["a", job.name], ["state", job.state], ["bar", pct], ["eta", ""],
    ["time", job.created_at], ["code", job.id.slice(0, 8)],
  ];
  for (const [kind, value] of cells) {
    const td = document.createElement("td");
    if (kind === "a") {
      const a = document.createElement("a");
      a.className = "job-link";
      a.href = "/jobs/" + job.id;
      a.textContent = value;
      td.appendChild(a);
    } else if (kind === "state") {
      const s = document.createElement("span");
      s.className = "state state-" + value;
      s.dataset.role = "state";
      s.textContent = value;
      td.appendChild(s);
    } else if (kind === "bar") {
      const bar = document.createElement("div");
      bar.className = "bar state-" + job.state;
      bar.setAttribute("role", "progressbar");
      bar.setAttribute("aria-label", "progress of " + job.name);
      bar.setAttribute("aria-valuemin", "0");
      bar.setAttribute("aria-valuemax", "100");
      bar.setAttribute("aria-valuenow", String(value));
      bar.dataset.job = job.id;
      bar.dataset.state = job.state;
      const fill = document.createElement("div");
      fill.className = "fill";
      fill.style.width = value + "%";
      const label = document.createElement("span");
      label.className = "pct";
      label.textContent = value + " %";
      bar.append(fill, label);
      td.appendChild(bar);
    } else if (kind === "eta") {
      td.dataset.role = "eta";
    } else if (kind === "time") {
      const t = document.createElement("time");
      t.dateTime = value;
      t.textContent = value.slice(0, 19).replace("T", " ");
      td.appendChild(t);
    } else {
      const c = document.createElement("code");
      c.textContent = value;
      td.appendChild(c);
    }
    tr.appendChild(td);
  }
  tbody.prepend(tr);
  const empty = document.getElementById("no-jobs");
  if (empty) empty.hidden = true;
}

// Indented JSON with number lists on one line, as the server writes the default scene.
function prettyJson(obj) {
  return JSON.stringify(obj, null, 2).replace(/\[\s+([-+\d.eE,\s]+?)\s+\]/g,
    (_, inner) => "[" + inner.split(",").map((v) => v.trim()).join(", ") + "]");
}

function setupSubmit() {
  const form = document.getElementById("submit-form");
  if (!form) return;
  const status = document.getElementById("submit-status");
  const errors = document.getElementById("submit-errors");
  const textarea = document.getElementById("scene");
  const picker = document.getElementById("example");
  if (picker) {
    const defaultText = textarea.value;
    const scenes = Array.from(document.querySelectorAll(".example-scene")).map((s) => s.textContent);
    picker.addEventListener("change", () => {
      textarea.value = picker.value === "" ? defaultText
        : prettyJson(JSON.parse(scenes[Number(picker.value)]));
    });
  }
  form.addEventListener("submit", async (ev) => {
    ev.preventDefault();
    errors.replaceChildren();
    let body;
    try {
      body = JSON.stringify(JSON.parse(textarea.value));
    } catch (e) {
      status.textContent = "The scene is not valid JSON: " + e.message;
      return;
    }
    status.textContent = "Submitting…";
    try {
      const resp = await fetch("/v1/jobs", {
        method: "POST",
        headers: { "Content-Type": "application/json", "Accept": "application/json" },
        body: body,
        credentials: "same-origin",
      });
      const data = await resp.json().catch(() => ({}));
      if (!resp.ok) {
        status.textContent = (data.title || "Error " + resp.status) + (data.detail ? ": " + data.detail : "");
        for (const e of data.errors || []) {
          const li = document.createElement("li");
          li.textContent = (e.field ? e.field + ": " : "") + e.message;
          errors.appendChild(li);
        }
        return;
      }
      status.textContent = "Queued as " + data.id.slice(0, 8) + ".";
      addRow(data);
      follow(data.id);
    } catch (e) {
      status.textContent = "Could not reach the server: " + e.message;
    }
  });
}

function setupJobList() {
  document.querySelectorAll("#jobs .bar[data-job]").forEach((bar) => {
    if (!FINAL.includes(bar.dataset.state)) follow(bar.dataset.job);
  });
}

function setupJobPage() {
  const head = document.querySelector(".job-head[data-job]");
  if (!head) return;
  if (!FINAL.includes(head.dataset.state)) {
    // Reload when the job ends so that the images, scores and downloads appear.
    follow(head.dataset.job, () => window.location.reload());
  }
  const cancel = document.getElementById("cancel");
  if (cancel) {
    cancel.addEventListener("click", async () => {
      cancel.disabled = true;
      await fetch(cancel.dataset.url, { method: "POST", credentials: "same-origin" });
    });
  }
  const list = document.getElementById("frame-list");
  const view = document.getElementById("frame-view");
  const slider = document.getElementById("frame-slider");
  if (!list || !view || !slider) return;
  const frames = JSON.parse(list.textContent);
  const label = document.getElementById("frame-label");
  const show = (k) => {
    view.src = frames[k].src;
    view.alt = frames[k].caption;
    label.textContent = frames[k].caption;
    slider.value = String(k);
  };
  slider.addEventListener("input", () => show(Number(slider.value)));
  let timer = null;
  const play = document.getElementById("play");
  play.addEventListener("click", () => {
    if (timer) {
      clearInterval(timer);
      timer = null;
      play.textContent = "Play";
      return;
    }
    play.textContent = "Pause";
    timer = setInterval(() => show((Number(slider.value) + 1) % frames.length), 400);
  });
}

document.addEventListener("DOMContentLoaded", () => {
  setupSubmit();
  setupJobList();
  setupJobPage();
});
