// inei's lighting explorer: controls for the scene's description, frames over a WebSocket.
// Every control sends {type: "set", path, value}; the server validates the change with the
// scene file's schema, re-renders, and sends a frame naming the last message it shows (seq).
"use strict";

const $ = (id) => document.getElementById(id);
const explorer = {latencies: [], frames: 0, header: null, state: null, explained: null, errors: []};
window.explorer = explorer;

// --- the connection ---------------------------------------------------------------------

let socket = null;
let seq = 0;
const sentAt = new Map();          // seq -> time of the input event that caused it

function connect() {
  socket = new WebSocket(`${location.protocol === "https:" ? "wss" : "ws"}://${location.host}/ws`);
  socket.binaryType = "arraybuffer";
  socket.onopen = start;
  socket.onmessage = (event) => (typeof event.data === "string" ? onText(JSON.parse(event.data)) : onBinary(event.data));
  socket.onclose = () => showError("the connection to the explorer closed: reload the page");
}

function send(message, inputTime) {
  message.seq = ++seq;
  sentAt.set(seq, inputTime ?? performance.now());
  if (socket.readyState === WebSocket.OPEN) socket.send(JSON.stringify(message));
  return seq;
}
explorer.send = send;
explorer.lastSeq = () => seq;

async function start() {
  const listed = await (await fetch("/api/scenes")).json();
  const select = $("scene");
  select.innerHTML = "";
  const group = (label) => { const g = document.createElement("optgroup"); g.label = label; select.append(g); return g; };
  const scenes = group("scenes");
  for (const scene of listed.scenes) scenes.append(new Option(scene, JSON.stringify({scene})));
  const gallery = group("gallery");
  for (const item of listed.gallery) gallery.append(new Option(item.entry, JSON.stringify(item)));
  const first = listed.default ?? listed.scenes[0];
  if (first) {
    select.value = JSON.stringify({scene: first});
    send({type: "open", scene: first});
  }
}

function onText(message) {
  if (message.type === "state") onState(message);
  else if (message.type === "explain") onExplain(message);
  else if (message.type === "error") showError(message.message);
}

function onBinary(buffer) {
  const length = new DataView(buffer).getUint32(0, true);
  const header = JSON.parse(new TextDecoder().decode(new Uint8Array(buffer, 4, length)));
  const payload = new Uint8Array(buffer, 4 + length);
  header.arrived = performance.now();
  if (header.type === "frame") paint(header, payload);
  else if (header.type === "file") save(header, payload);
}

function showError(text) {
  explorer.errors.push(text);
  const box = $("error");
  box.textContent = text;
  box.hidden = false;
}

// --- frames ------------------------------------------------------------------------------

const image = $("image"), overlay = $("overlay");

function paint(header, payload) {
  if (image.width !== header.width || image.height !== header.height) {
    image.width = header.width;
    image.height = header.height;
    fitImage();
  }
  // RGB as sent (a quarter less to send than RGBA), RGBA as painted: one 32-bit write a pixel,
  // alpha in the high byte (every browser's typed arrays are little-endian on the machines it runs on)
  const count = header.width * header.height, pixels = new ImageData(header.width, header.height);
  const rgba = new Uint32Array(pixels.data.buffer);
  for (let p = 0, q = 0; p < count; p += 1, q += 3) {
    rgba[p] = 0xff000000 | (payload[q + 2] << 16) | (payload[q + 1] << 8) | payload[q];
  }
  image.getContext("2d").putImageData(pixels, 0, 0);
  explorer.header = header;
  drawOverlay();
  showSides(header);
  // Latency: from the input event to the frame that shows it, measured once the frame is committed for painting.
  requestAnimationFrame(() => {
    const channel = new MessageChannel();
    channel.port1.onmessage = () => {
      const now = performance.now();
      for (const [s, time] of sentAt) {
        if (s <= header.seq) {
          explorer.latencies.push({seq: s, ms: now - time, arrived_ms: header.arrived - time, render_ms: header.render_ms});
          sentAt.delete(s);
        }
      }
      explorer.frames += 1;
    };
    channel.port2.postMessage(null);
  });
}

function showSides(header) {
  const parts = [`${header.width}×${header.height}`, `${header.render_ms.toFixed(1)} ms`];
  for (const side of header.sides) {
    if (side.samples !== undefined) parts.push(`${side.label ? side.label + ": " : ""}${side.samples}/${side.target} spp`);
  }
  const last = explorer.latencies[explorer.latencies.length - 1];
  if (last) parts.push(`latency ${last.ms.toFixed(0)} ms`);
  $("status").textContent = parts.join(" · ");
  $("labels").innerHTML = "";
  for (const side of header.sides) if (side.label) $("labels").append(Object.assign(document.createElement("span"), {textContent: side.label}));
  const bar = header.sides.find((side) => side.colorbar);
  $("colorbar").hidden = !bar;
  if (bar) {
    $("colorbar-ramp").style.background = `linear-gradient(to right, ${bar.colorbar.colours.join(",")})`;
    $("colorbar-low").textContent = bar.colorbar.low.toFixed(2);
    $("colorbar-high").textContent = bar.colorbar.high.toPrecision(3);
    $("colorbar-term").textContent = bar.term;
  }
}

// The image is shown as large as the window allows; the overlay is drawn at the shown size.
let shownScale = 1;
const ENLARGED_BELOW = 384;   // pixels along the longer side
function fitImage() {
  const room = [Math.max(200, window.innerWidth - 740), Math.max(200, window.innerHeight - 120)];
  // Only small images are enlarged (by whole multiples): larger frames are painted 1:1, which is cheapest.
  shownScale = Math.min(room[0] / image.width, room[1] / image.height);
  if (shownScale > 1) shownScale = Math.max(image.width, image.height) >= ENLARGED_BELOW ? 1 : Math.floor(shownScale);
  image.style.width = `${Math.round(image.width * shownScale)}px`;
  image.style.height = `${Math.round(image.height * shownScale)}px`;
  overlay.width = Math.round(image.width * shownScale);
  overlay.height = Math.round(image.height * shownScale);
  drawOverlay();
}
window.addEventListener("resize", () => { if (explorer.header) fitImage(); });

const ARROWS = {N: "#ffffff", V: "#f0e040", L: "#ff9930", R: "#ff50ff", H: "#40e0ff"};

function drawOverlay() {
  const g = overlay.getContext("2d");
  g.setTransform(1, 0, 0, 1, 0, 0);
  g.clearRect(0, 0, overlay.width, overlay.height);
  g.setTransform(shownScale, 0, 0, shownScale, 0, 0);
  for (const light of explorer.header?.lights ?? []) {
    g.strokeStyle = light.on ? "#ffd84a" : "#777";
    g.lineWidth = 1.5 / shownScale;
    g.beginPath(); g.arc(light.x, light.y, 7 / shownScale, 0, 2 * Math.PI); g.stroke();
  }
  const e = explorer.explained;
  if (!e || !e.N) return;
  const k = Math.min(+$("explain-light").value || 0, e.lights.length - 1);
  const arrows = {N: e.N, V: e.V, ...(k >= 0 ? {L: e.lights[k].L, R: e.lights[k].R, H: e.lights[k].H} : {})};
  g.font = `${12 / shownScale}px sans-serif`;
  const head = 8 / shownScale;
  for (const [name, [x0, y0, x1, y1]] of Object.entries(arrows)) {
    g.strokeStyle = g.fillStyle = ARROWS[name];
    g.lineWidth = 2 / shownScale;
    g.beginPath(); g.moveTo(x0, y0); g.lineTo(x1, y1); g.stroke();
    const angle = Math.atan2(y1 - y0, x1 - x0);
    g.beginPath(); g.moveTo(x1, y1);
    g.lineTo(x1 - head * Math.cos(angle - 0.4), y1 - head * Math.sin(angle - 0.4));
    g.lineTo(x1 - head * Math.cos(angle + 0.4), y1 - head * Math.sin(angle + 0.4));
    g.fill();
    g.fillText(name, x1 + head / 2, y1 - head / 2);
  }
}

function save(header, payload) {
  const link = document.createElement("a");
  link.href = URL.createObjectURL(new Blob([payload], {type: header.mime}));
  link.download = header.name;
  document.body.append(link);
  link.click();
  link.remove();
  setTimeout(() => URL.revokeObjectURL(link.href), 60000);
}

// --- explaining a pixel -----------------------------------------------------------------

function onExplain(e) {
  explorer.explained = e;
  $("explain-pixel").textContent = `(${e.x}, ${e.y})`;
  $("explain").textContent = e.text;
  const select = $("explain-light");
  const chosen = select.value;
  select.innerHTML = "";
  (e.lights ?? []).forEach((light, k) => select.append(new Option(light.name, k)));
  if (chosen && +chosen < (e.lights ?? []).length) select.value = chosen;
  drawOverlay();
  drawLobes();
}
$("explain-light").onchange = () => { drawOverlay(); drawLobes(); };

function drawLobes() {
  const canvas = $("lobes"), g = canvas.getContext("2d");
  g.clearRect(0, 0, canvas.width, canvas.height);
  const e = explorer.explained;
  const lobe = e?.lobes?.[+$("explain-light").value || 0];
  const cx = canvas.width / 2, cy = canvas.height - 10, scale = canvas.height - 25;
  g.strokeStyle = "#555"; g.beginPath(); g.moveTo(10, cy); g.lineTo(canvas.width - 10, cy); g.stroke();
  g.fillStyle = "#aaa"; g.font = "11px sans-serif";
  if (!lobe) { g.fillText(e?.lobes ? "the light is behind the surface" : "click the image", 10, 14); return; }
  const ray = (angle, colour, name) => {
    g.strokeStyle = g.fillStyle = colour; g.beginPath(); g.moveTo(cx, cy);
    g.lineTo(cx + scale * Math.sin(angle), cy - scale * Math.cos(angle)); g.stroke();
    g.fillText(name, cx + (scale + 6) * Math.sin(angle), cy - (scale + 6) * Math.cos(angle));
  };
  const incidence = lobe.incidence * Math.PI / 180;
  ray(0, ARROWS.N, "N"); ray(-incidence, ARROWS.L, "L"); ray(incidence, ARROWS.R, "R");
  for (const [name, colour] of [["phong", "#ff5050"], ["blinn", "#5090ff"]]) {
    g.strokeStyle = colour; g.lineWidth = 1.5; g.beginPath();
    lobe.angles.forEach((angle, i) => {
      const r = lobe[name][i] * scale, x = cx + r * Math.sin(angle), y = cy - r * Math.cos(angle);
      i ? g.lineTo(x, y) : g.moveTo(x, y);
    });
    g.stroke();
  }
  g.fillStyle = "#ccc";
  g.fillText(`K_shi = ${lobe.shininess.toPrecision(4)}   θ_in = ${lobe.incidence.toFixed(1)}°   Phong (red) · Blinn-Phong (blue)`, 6, 12);
}

// --- the image: explain, orbit, pan, zoom, drag lights ---------------------------------

function imagePixel(event) {
  const box = image.getBoundingClientRect();
  return [(event.clientX - box.left) * image.width / box.width, (event.clientY - box.top) * image.height / box.height];
}

let drag = null;
image.addEventListener("contextmenu", (event) => event.preventDefault());
image.addEventListener("pointerdown", (event) => {
  const [x, y] = imagePixel(event);
  const light = (explorer.header?.lights ?? []).find((h) => Math.hypot(h.x - x, h.y - y) <= 10 / shownScale);
  drag = {x, y, startX: x, startY: y, moved: false, light: light?.index,
          op: light ? "light" : (event.shiftKey || event.button !== 0 ? "pan" : "orbit")};
  image.setPointerCapture(event.pointerId);
});
image.addEventListener("pointermove", (event) => {
  if (!drag) return;
  const [x, y] = imagePixel(event);
  if (Math.hypot(x - drag.startX, y - drag.startY) > 3) drag.moved = true;
  if (!drag.moved) return;
  if (drag.op === "light") send({type: "move_light", index: drag.light, x, y}, event.timeStamp);
  else send({type: "camera", op: drag.op, dx: x - drag.x, dy: y - drag.y}, event.timeStamp);
  drag.x = x; drag.y = y;
});
image.addEventListener("pointerup", (event) => {
  if (drag && !drag.moved) {
    const [x, y] = imagePixel(event);
    send({type: "explain", x: Math.floor(x), y: Math.floor(y)}, event.timeStamp);
  }
  drag = null;
});
image.addEventListener("wheel", (event) => {
  event.preventDefault();
  send({type: "camera", op: "zoom", dx: 0, dy: Math.sign(event.deltaY) * Math.min(Math.abs(event.deltaY), 200)}, event.timeStamp);
}, {passive: false});

// --- controls ----------------------------------------------------------------------------

const controls = new Map();        // JSON path -> function(value) that shows a value

function element(tag, properties = {}, children = []) {
  const node = Object.assign(document.createElement(tag), properties);
  node.append(...children);
  return node;
}

function row(label, ...children) {
  return element("div", {className: "row"}, [element("label", {textContent: label}), ...children]);
}

function setKey(path, value, event) { send({type: "set", path, value}, event?.timeStamp); }

function slider(label, path, value, min, max, step, options = {}) {
  const range = element("input", {type: "range", min, max, step, value});
  const number = element("input", {type: "number", min: options.numberMin ?? min, max: options.numberMax ?? "", step, value});
  range.dataset.path = number.dataset.path = JSON.stringify(path);
  const cast = options.integer ? (v) => Math.round(+v) : (v) => +v;
  range.addEventListener("input", (event) => { number.value = range.value; setKey(path, cast(range.value), event); });
  number.addEventListener("change", (event) => { range.value = number.value; setKey(path, cast(number.value), event); });
  controls.set(JSON.stringify(path), (v) => { if (document.activeElement !== range && document.activeElement !== number) range.value = number.value = v; });
  return row(label, range, number);
}

function rgb(value) { return Array.isArray(value) ? value.map(Number) : [value, value, value].map(Number); }

function colour(label, path, value, max = 1) {
  let current = rgb(value);
  const swatch = element("span", {className: "swatch"});
  const show = () => { swatch.style.background = `rgb(${current.map((c) => Math.round(255 * Math.min(c, 1))).join(",")})`; };
  const inputs = current.map((c, i) => {
    const input = element("input", {type: "range", min: 0, max, step: 0.005, value: c, title: "RGB"[i]});
    input.dataset.path = JSON.stringify([...path, i]);
    input.addEventListener("input", (event) => {
      current = current.slice(); current[i] = +input.value; show();
      setKey(path, current, event);
    });
    return input;
  });
  controls.set(JSON.stringify(path), (v) => { current = rgb(v); current.forEach((c, i) => { if (document.activeElement !== inputs[i]) inputs[i].value = c; }); show(); });
  show();
  return row(label, swatch, element("span", {className: "rgb"}, inputs));
}

// Three sliders for the components of one vector key; each sends the whole vector.
function vector(label, path, value, min, max, step, names = "xyz") {
  let current = value.slice();
  const rows = [], inputs = [];
  const labels = Array.isArray(names) ? names : names.split("");
  labels.forEach((name, i) => {
    const range = element("input", {type: "range", min, max, step, value: current[i]});
    const number = element("input", {type: "number", step, value: current[i]});
    range.dataset.path = number.dataset.path = JSON.stringify([...path, i]);
    const changed = (input, event) => {
      current = current.slice(); current[i] = +input.value;
      range.value = number.value = input.value;
      setKey(path, current, event);
    };
    range.addEventListener("input", (event) => changed(range, event));
    number.addEventListener("change", (event) => changed(number, event));
    inputs.push([range, number]);
    rows.push(row(`${label} ${name}`, range, number));
  });
  controls.set(JSON.stringify(path), (v) => {
    if (!Array.isArray(v)) return;
    current = v.slice();
    inputs.forEach(([range, number], i) => { if (document.activeElement !== range && document.activeElement !== number) range.value = number.value = v[i]; });
  });
  return rows;
}

function choice(label, path, value, options) {
  const select = element("select");
  for (const [text, v] of options) select.append(new Option(text, JSON.stringify(v)));
  select.value = JSON.stringify(value ?? null);
  select.dataset.path = JSON.stringify(path);
  select.addEventListener("change", (event) => setKey(path, JSON.parse(select.value), event));
  controls.set(JSON.stringify(path), (v) => { select.value = JSON.stringify(v ?? null); });
  return row(label, select);
}

function toggle(label, path, value) {
  const box = element("input", {type: "checkbox", checked: !!value});
  box.dataset.path = JSON.stringify(path);
  box.addEventListener("change", (event) => setKey(path, box.checked, event));
  controls.set(JSON.stringify(path), (v) => { box.checked = !!v; });
  return row(label, box);
}

function structure(state) {
  return JSON.stringify([state.scene, state.values.lights.map((l) => l.type), Object.keys(state.values.materials),
                         state.off, state.rendered_lights]);
}

function onState(state) {
  $("error").hidden = true;
  const rebuild = !explorer.state || structure(state) !== structure(explorer.state);
  explorer.state = state;
  $("notices").textContent = state.notices.join("\n");
  if (rebuild) buildControls(state);
  else showValues(state);
}

function showValues(state) {
  const v = state.values;
  for (const [table, keys] of [["render", v.render], ["camera", v.camera]]) {
    for (const [key, value] of Object.entries(keys)) controls.get(JSON.stringify([table, key]))?.(value);
  }
  v.lights.forEach((light, k) => { for (const [key, value] of Object.entries(light)) controls.get(JSON.stringify(["lights", k, key]))?.(value); });
  for (const [name, m] of Object.entries(v.materials)) for (const [key, value] of Object.entries(m)) controls.get(JSON.stringify(["materials", name, key]))?.(value);
}

let view = {mode: "beauty", light: 0, split: "none", denoise: false};

function sendView(event) { send({type: "view", ...view}, event?.timeStamp); }

function buildViewControls(state) {
  view = {...state.view};
  const lights = state.rendered_lights;
  const select = (label, key, options) => {
    const s = element("select", {id: `view-${key}`});
    for (const [text, v] of options) s.append(new Option(text, v));
    s.value = view[key];
    s.addEventListener("change", (event) => { view[key] = key === "light" ? +s.value : s.value; sendView(event); });
    return row(label, s);
  };
  const box = element("input", {type: "checkbox", checked: view.denoise, id: "view-denoise"});
  box.addEventListener("change", (event) => { view.denoise = box.checked; sendView(event); });
  $("view-controls").replaceChildren(
    select("show", "mode", [["the image", "beauty"], ["ambient only", "ambient"], ["diffuse only", "diffuse"],
                            ["specular only", "specular"], ["a single light", "light"], ["emission + L_glob", "emission"],
                            ["C_spot (heat map)", "spot"], ["d, attenuation (heat map)", "attenuation"]]),
    select("light", "light", lights.map((index, k) => [`light ${index}`, k])),
    select("split", "split", [["none", "none"], ["Phong | Blinn", "specular"], ["lecture | OpenGL", "convention"],
                              ["local | path", "integrator"]]),
    row("denoise path", box));
}

function buildRenderControls(state) {
  const r = state.values.render, c = state.values.camera;
  const [width, height] = c.resolution;
  const sizes = [128, 256, 384, 512, 768, 1024, 1536, 2048].filter((w) => w <= state.bounds.max_resolution && Math.round(w * height / width) <= state.bounds.max_resolution);
  if (!sizes.includes(width)) sizes.push(width);
  sizes.sort((a, b) => a - b);
  const resolution = element("select", {id: "resolution"});
  for (const w of sizes) resolution.append(new Option(`${w} × ${Math.max(1, Math.round(w * height / width))}`, w));
  resolution.value = width;
  resolution.addEventListener("change", (event) => setKey(["camera", "resolution"], [+resolution.value, Math.max(1, Math.round(+resolution.value * height / width))], event));
  $("render-controls").replaceChildren(
    choice("integrator", ["render", "integrator"], r.integrator, [["local", "local"], ["Whitted", "whitted"], ["path", "path"], ["ao", "ao"]]),
    choice("specular", ["render", "specular"], r.specular, [["per material", null], ["Phong", "phong"], ["Blinn-Phong", "blinn"]]),
    choice("Blinn match", ["render", "blinn_match"], r.blinn_match, [["none", "none"], ["rule (4×)", "rule"], ["fit", "fit"]]),
    choice("convention", ["render", "convention"], r.convention, [["lecture", "lecture"], ["OpenGL", "opengl"]]),
    choice("shading", ["render", "shading"], r.shading, [["Phong", "phong"], ["Gouraud", "gouraud"], ["flat", "flat"]]),
    toggle("two-sided", ["render", "two_sided"], r.two_sided),
    toggle("local viewer", ["render", "local_viewer"], r.local_viewer),
    colour("L_glob", ["render", "global_ambient"], r.global_ambient),
    colour("background", ["render", "background"], r.background),
    slider("spp", ["render", "spp"], r.spp, 1, r.integrator === "local" ? state.bounds.max_local_spp : 1024, 1, {integer: true}),
    row("resolution", resolution),
    slider("fov", ["camera", "fov"], c.fov, 5, 120, 0.5));
}

function buildLightControls(state) {
  const c = state.values.camera;
  const reach = Math.max(10, 2 * Math.hypot(...c.position.map((p, i) => p - c.look_at[i])));
  const groups = state.values.lights.map((light, k) => {
    const path = (key) => ["lights", k, key];
    const on = element("input", {type: "checkbox", checked: !state.off.includes(k), title: "on or off", id: `light-${k}-on`});
    on.addEventListener("change", (event) => send({type: "switch_light", index: k, on: on.checked}, event.timeStamp));
    const remove = element("button", {textContent: "remove"});
    remove.addEventListener("click", (event) => send({type: "remove_light", index: k}, event.timeStamp));
    const head = element("h4", {}, [on, `light ${k}`, remove]);
    const local = ["directional", "point", "spot"].includes(light.type);
    if (!local) return element("div", {className: "group"}, [head, row("type", element("span", {textContent: `${light.type} (path tracer only)`}))]);
    const parts = [head, choice("type", path("type"), light.type, [["directional", "directional"], ["point", "point"], ["spot", "spot"]])];
    for (const key of ["position", "direction"]) {
      if (key in light) parts.push(...vector(key, path(key), light[key], -reach, reach, 0.01));
    }
    const colours = (key) => light[key] ?? rgb(light.color).map((c) => c * light.intensity);
    parts.push(colour("L_amb", path("ambient"), light.ambient, 2), colour("L_diff", path("diffuse"), colours("diffuse"), 2),
               colour("L_spec", path("specular"), colours("specular"), 2));
    if (light.type !== "directional") {
      const preset = typeof light.attenuation === "string" ? light.attenuation : "custom";
      const att = element("select", {id: `light-${k}-attenuation`});
      for (const p of ["constant", "inverse", "physical", "custom"]) att.append(new Option(p, p));
      att.value = preset;
      const presets = {constant: [1, 0, 0], inverse: [0, 1, 0], physical: [0, 0, 1]};
      const coefficients = typeof light.attenuation === "string" ? presets[light.attenuation] : light.attenuation;
      const custom = element("div", {hidden: preset !== "custom"}, vector("", path("attenuation"), coefficients, 0, 2, 0.01, ["s_c", "s_l", "s_q"]));
      const setCoefficients = controls.get(JSON.stringify(path("attenuation")));
      controls.set(JSON.stringify(path("attenuation")), (v) => {
        if (typeof v === "string") { att.value = v; custom.hidden = true; setCoefficients(presets[v]); }
        else { att.value = "custom"; custom.hidden = false; setCoefficients(v); }
      });
      att.addEventListener("change", (event) => {
        custom.hidden = att.value !== "custom";
        const shown = [...custom.querySelectorAll("input[type=number]")].map((input) => +input.value);
        setKey(path("attenuation"), att.value === "custom" ? shown : att.value, event);
      });
      parts.push(row("attenuation", att), custom);
    }
    if (light.type === "spot") {
      parts.push(slider("spot exponent", path("spot_exponent"), light.spot_exponent, 0, 128, 0.5),
                 slider("spot cutoff °", path("spot_cutoff"), light.spot_cutoff, 0, 90, 0.5, {numberMax: 180}));
    }
    return element("div", {className: "group"}, parts);
  });
  $("light-controls").replaceChildren(...groups);
}

function buildMaterialControls(state) {
  const groups = Object.entries(state.values.materials).map(([name, m]) => {
    const path = (key) => ["materials", name, key];
    return element("div", {className: "group"}, [
      element("h4", {textContent: name}),
      colour("K_amb", path("ambient"), m.ambient), colour("K_diff", path("diffuse"), m.diffuse),
      colour("K_spec", path("specular"), m.specular), slider("K_shi", path("shininess"), m.shininess, 0, 512, 0.5),
      colour("L_emi", path("emission"), m.emission),
      choice("model", path("specular_model"), m.specular_model, [["(render setting)", null], ["Phong", "phong"], ["Blinn-Phong", "blinn"]])]);
  });
  $("material-controls").replaceChildren(...(groups.length ? groups : [element("p", {textContent: "the objects use their meshes' own materials"})]));
}

function buildControls(state) {
  controls.clear();
  buildViewControls(state);
  buildRenderControls(state);
  buildLightControls(state);
  buildMaterialControls(state);
}

// --- the header's buttons ----------------------------------------------------------------

$("scene").addEventListener("change", (event) => {
  const chosen = JSON.parse($("scene").value);
  send({type: "open", scene: chosen.scene, ...(chosen.entry ? {entry: chosen.entry} : {})}, event.timeStamp);
  explorer.explained = null;
});
$("reset").addEventListener("click", (event) => send({type: "reset"}, event.timeStamp));
for (const format of ["png", "exr", "toml"]) $(`download-${format}`).addEventListener("click", (event) => send({type: "download", format}, event.timeStamp));
document.querySelectorAll(".add-light button").forEach((button) => button.addEventListener("click", (event) => send({type: "add_light", kind: button.dataset.kind}, event.timeStamp)));

connect();
