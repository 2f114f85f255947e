#include "app/edge/status_page_html.h"

namespace dfgap::edge {

std::string_view status_page_html() {
  return R"html(<!DOCTYPE html>
<html lang="en">
<head>
<meta charset="utf-8">
<meta name="viewport" content="width=device-width, initial-scale=1">
<title>DFGAP Edge status</title>
<style>
body { font: 14px/1.4 system-ui, sans-serif; margin: 0; background: #f4f5f7; color: #1d2330; }
header { background: #1d2330; color: #fff; padding: 8px 16px; display: flex; gap: 24px; align-items: baseline; flex-wrap: wrap; }
header h1 { font-size: 18px; margin: 0; }
.badge { padding: 2px 8px; border-radius: 4px; background: #596275; }
.badge.ok { background: #1e8e3e; } .badge.bad { background: #c5221f; } .badge.warn { background: #b06000; }
main { display: grid; grid-template-columns: minmax(320px, 640px) minmax(0, 1fr); gap: 16px; padding: 16px; }
section.wide { overflow-x: auto; }
section { background: #fff; border-radius: 6px; padding: 12px; box-shadow: 0 1px 2px rgba(0,0,0,.12); }
h2 { font-size: 15px; margin: 0 0 8px; }
#frame { width: 100%; image-rendering: pixelated; background: #000; min-height: 120px; display: block; }
table { border-collapse: collapse; width: 100%; font-variant-numeric: tabular-nums; }
th, td { text-align: right; padding: 2px 6px; border-bottom: 1px solid #e3e5ea; white-space: nowrap; }
th:first-child, td:first-child, td.l, th.l { text-align: left; }
.grid2 { display: grid; grid-template-columns: 1fr 1fr; gap: 16px; }
#log td { text-align: left; white-space: normal; }
.muted { color: #596275; }
</style>
</head>
<body>
<header>
  <h1>DFGAP Edge</h1>
  <span id="mode" class="badge">-</span>
  <span>camera <span id="camera-state" class="badge">-</span> <span id="camera-source" class="muted"></span></span>
  <span>PLC <span id="plc-state" class="badge">-</span></span>
  <span id="fps">- frames/s</span>
  <span id="updated" class="muted">not connected</span>
</header>
<main>
  <div>
    <section>
      <h2>Latest frame <span id="frame-info" class="muted"></span></h2>
      <img id="frame" alt="the latest frame with its parts drawn on it">
    </section>
    <section style="margin-top:16px">
      <h2>Latency per stage (latest frame, ms)</h2>
      <table id="stages"><tbody></tbody></table>
    </section>
  </div>
  <div>
    <section class="wide">
      <h2>Parts <span id="part-count" class="muted"></span></h2>
      <table id="parts">
        <thead><tr><th class="l">#</th><th class="l">class</th><th>score</th><th>&sigma;rot&nbsp;deg</th><th>&sigma;t&nbsp;mm</th>
        <th>position (camera) mm</th><th>rotation wxyz</th><th>grasp mm</th><th>pre-grasp mm</th></tr></thead>
        <tbody></tbody>
      </table>
    </section>
    <div class="grid2" style="margin-top:16px">
      <section><h2>Counters</h2><table id="counters"><tbody></tbody></table></section>
      <section><h2>Modbus clients</h2><table id="modbus"><tbody></tbody></table></section>
    </div>
    <section style="margin-top:16px">
      <h2>Warnings and errors <span id="log-total" class="muted"></span></h2>
      <table id="log"><tbody></tbody></table>
    </section>
  </div>
</main>
<script>
"use strict";
let shown = 0;
const $ = (id) => document.getElementById(id);
const fmt = (v, d) => (v === undefined || v === null) ? "-" : Number(v).toFixed(d);
const mm = (a) => a ? a.map((x) => (x * 1000).toFixed(0)).join(" ") : "-";
function rows(tbody, list) {
  tbody.replaceChildren(...list.map(([k, v, cls]) => {
    const tr = document.createElement("tr");
    if (cls) tr.className = cls;
    const a = document.createElement("td"); a.textContent = k;
    const b = document.createElement("td"); b.textContent = v;
    tr.append(a, b);
    return tr;
  }));
}
function badge(el, text, kind) { el.textContent = text; el.className = "badge " + kind; }
const img = $("frame");
img.addEventListener("load", () => { img.dataset.loaded = img.naturalWidth + "x" + img.naturalHeight; });
function update(s) {
  $("mode").textContent = s.mode;
  const cs = s.camera.state;
  badge($("camera-state"), cs, cs === "streaming" ? "ok" : cs === "lost" ? "bad" : "warn");
  $("camera-source").textContent = s.camera.source;
  badge($("plc-state"), s.plc.error_code ? "error " + s.plc.error_code + ": " + s.plc.error : (s.plc.online ? "online" : "offline"),
        s.plc.error_code ? "bad" : s.plc.online ? "ok" : "warn");
  $("fps").textContent = fmt(s.frames_per_second, 2) + " frames/s";
  $("updated").textContent = "updated " + new Date().toLocaleTimeString();
  const c = s.counters;
  rows($("counters").tBodies[0], [["captured", c.captured], ["processed", c.processed], ["published", c.published],
    ["dropped", c.dropped], ["failed", c.failed], ["parts found", c.parts], ["triggers", c.triggers],
    ["trigger timeouts", c.trigger_timeouts],
    ["watchdog keep-alives", s.watchdog.enabled ? s.watchdog.keepalives : "no watchdog"],
    ["uptime s", fmt(s.uptime_s, 0)]]);
  const m = [];
  if (s.modbus.tcp) {
    const t = s.modbus.tcp;
    m.push(["TCP port", t.port], ["TCP clients now", t.clients], ["TCP accepted", t.accepted], ["TCP requests", t.requests],
           ["TCP exceptions", t.exceptions], ["TCP refused", t.refused_address + t.refused_limit],
           ["TCP dropped", t.dropped_timeout + t.dropped_malformed + t.dropped_not_reading]);
  } else m.push(["TCP", "off"]);
  if (s.modbus.rtu) {
    const u = s.modbus.rtu;
    m.push(["RTU device", u.device], ["RTU requests", u.requests], ["RTU exceptions", u.exceptions],
           ["RTU bad frames", u.bad_frames], ["RTU reopens", u.reopens]);
  } else m.push(["RTU", "off"]);
  rows($("modbus").tBodies[0], m);
  $("log-total").textContent = s.log.total + " since the start";
  rows($("log").tBodies[0], s.log.lines.slice().reverse().map((l) =>
    [new Date(l.unix_ms).toLocaleTimeString() + " " + l.level, l.text]));
  const f = s.frame;
  if (!f) { $("frame-info").textContent = "none yet"; return; }
  $("frame-info").textContent = "sequence " + f.sequence + ", " + f.width + "x" + f.height + ", latency " + fmt(f.latency_ms, 1) + " ms";
  const st = f.stages_ms;
  rows($("stages").tBodies[0], [["capture", fmt(st.capture, 2)], ["preprocess", fmt(st.preprocess, 2)],
    ["segmentation", fmt(st.segmentation, 1)], ["pose", fmt(st.pose, 1)], ["publish", fmt(st.publish, 2)],
    ["capture to published", fmt(f.latency_ms, 1)]]);
  $("part-count").textContent = f.parts.length + " in frame " + f.sequence;
  $("parts").tBodies[0].replaceChildren(...f.parts.map((p) => {
    const tr = document.createElement("tr");
    tr.className = "part";
    const cam = p.camera || {};
    const cells = [p.index, p.class_short + " (" + p.class + ")", fmt(p.score, 3),
      p.has_pose ? fmt(p.sigma_rotation_deg, 1) : "-", p.has_pose ? fmt(p.sigma_translation_m * 1000, 0) : "-",
      mm(cam.position), cam.rotation_wxyz ? cam.rotation_wxyz.map((x) => x.toFixed(3)).join(" ") : "-",
      mm(cam.grasp), mm(cam.pre_grasp)];
    cells.forEach((v, i) => { const td = document.createElement("td"); td.textContent = v; if (i < 2) td.className = "l"; tr.append(td); });
    return tr;
  }));
  if (f.id !== shown) { shown = f.id; img.src = "frame.jpg?id=" + f.id; }
}
async function poll() {
  try {
    const r = await fetch("status.json", {cache: "no-store"});
    if (r.ok) update(await r.json());
  } catch (e) {
    $("updated").textContent = "not connected";
  }
  setTimeout(poll, 500);
}
poll();
</script>
</body>
</html>
)html";
}

}  // namespace dfgap::edge
