// Selene's operator console: a Foxglove WebSocket protocol v1 client
// (subprotocol foxglove.websocket.v1) in plain JavaScript, no libraries, so
// it works offline. Shows the delayed and the predicted views side by side,
// readouts and a speed plot, and drives by keyboard or the Gamepad API with
// a deadman. State for tests: window.selene.
"use strict";
(() => {
  const $ = (id) => document.getElementById(id);
  const state = (window.selene = {
    connected: false, map: null, trail: [], frames: { delayed: 0, predicted: 0 }, frame_times: { delayed: [], predicted: [] }, fps: { delayed: 0, predicted: 0 }, odom: null, predicted: null, link: null,
    power: null, los: null, violations: 0, published: 0, command: { v: 0, w: 0 }, deadman: false, speeds: [],
    // rendered -> shown on this page (decoded into the <img>), ms, the newest 600 of each view; for the
    // delayed view less the link's downlink delay (its stamp is its snapshot's time, which the link's
    // delay runs from, rendering included)
    shown_ms: { delayed: [], predicted: [] },
  });
  // the connection: opened again whenever it is lost. A partition of the
  // network closes nothing (TCP waits), so silence counts as a loss too: no
  // message for kSilenceMs (the server sends telemetry several times a
  // second), or no open within kConnectMs. A lost socket is dropped, not
  // waited for, and its handlers ignore what it still delivers.
  const kSilenceMs = 4000, kConnectMs = 4000, kRetryMs = 1000;
  Object.assign(state, { connects: 0, losses: 0, lost_why: null });
  let ws = null, wsStarted = 0, lastMessage = 0;
  const channels = new Map();  // channel id -> topic
  const subs = new Map();      // subscription id -> topic
  let nextSub = 1, cmdAdvertised = false;  // the client channel of this connection
  const cmdChannel = 1;
  const wanted = ["/camera/delayed", "/camera/predicted", "/odom", "/odom/predicted", "/link", "/power", "/los",
                  "/validation", "/map"];
  const showConnection = (text, good) => { $("connection").textContent = text; $("connection").className = good ? "good" : "bad"; };

  function connect() {
    const sock = new WebSocket(`ws://${location.host}/${location.search}`, ["foxglove.websocket.v1"]);
    sock.binaryType = "arraybuffer";
    ws = sock;
    wsStarted = performance.now();
    channels.clear();
    subs.clear();
    nextSub = 1;
    cmdAdvertised = false;
    sock.onopen = () => {
      if (sock !== ws) return;
      state.connected = true;
      state.connects++;
      lastMessage = performance.now();
      showConnection(state.connects > 1 ? `connected (again, ${state.connects - 1} reconnects)` : "connected", true);
    };
    sock.onclose = () => { if (sock === ws) lost("closed by the server or the network"); };
    sock.onmessage = (ev) => {
      if (sock !== ws) return;
      lastMessage = performance.now();
      if (typeof ev.data === "string") return onJson(JSON.parse(ev.data));
      const view = new DataView(ev.data);
      if (view.getUint8(0) !== 1) return;
      const topic = subs.get(view.getUint32(1, true));
      const msg = JSON.parse(new TextDecoder().decode(new Uint8Array(ev.data, 13)));
      onMessage(topic, msg);
    };
  }

  function lost(why) {
    const sock = ws;
    ws = null;
    state.connected = false;
    state.losses++;
    state.lost_why = why;
    showConnection(`disconnected (${why}); reconnecting`, false);
    if (sock) {
      sock.onopen = sock.onclose = sock.onmessage = null;
      try { sock.close(); } catch (e) { /* already closing */ }
    }
    setTimeout(connect, kRetryMs);
  }

  setInterval(() => {
    if (!ws) return;
    const now = performance.now();
    if (ws.readyState === WebSocket.CONNECTING && now - wsStarted > kConnectMs) lost(`no answer in ${kConnectMs / 1000} s`);
    else if (ws.readyState === WebSocket.OPEN && now - lastMessage > kSilenceMs) lost(`nothing received for ${kSilenceMs / 1000} s`);
  }, 250);
  connect();

  function onJson(m) {
    if (m.op === "advertise") {
      const subscriptions = [];
      for (const c of m.channels) {
        channels.set(c.id, c.topic);
        if (wanted.includes(c.topic)) { subs.set(nextSub, c.topic); subscriptions.push({ id: nextSub++, channelId: c.id }); }
      }
      ws.send(JSON.stringify({ op: "subscribe", subscriptions }));
      ws.send(JSON.stringify({ op: "advertise", channels: [{ id: cmdChannel, topic: "/cmd_vel", encoding: "json",
                                                             schemaName: "geometry_msgs/msg/Twist" }] }));
      cmdAdvertised = true;
    } else if (m.op === "status") {
      console.warn("server:", m.message);
    }
  }

  const fmt = (x, n = 2) => Number(x).toFixed(n);
  function onMessage(topic, m) {
    if (topic === "/camera/delayed" || topic === "/camera/predicted") {
      const which = topic.endsWith("delayed") ? "delayed" : "predicted";
      const img = $(which);
      img.src = "data:image/jpeg;base64," + m.data;
      state.frames[which]++;
      // frames shown per second, over the last two seconds
      const times = state.frame_times[which];
      times.push(performance.now());
      while (times.length && times[0] < performance.now() - 2000) times.shift();
      state.fps[which] = times.length / 2;
      $("rates").textContent = `real view ${fmt(state.fps.delayed, 1)} fps, predicted view ${fmt(state.fps.predicted, 1)} fps`;
      if (m.rendered_unix_ns !== undefined) {
        const rendered_ms = Number(m.rendered_unix_ns) / 1e6;  // a JSON number: to ~0.3 us
        const down = which === "delayed" ? (state.link ? 1000 * state.link.downlink_delay_s : null) : 0;
        img.decode().then(() => {
          if (down === null) return;
          const v = state.shown_ms[which];
          v.push(Date.now() - rendered_ms - down);
          if (v.length > 600) v.shift();
        }, () => {});
      }
    } else if (topic === "/odom") {
      const p = m.pose.position;
      state.odom = { x: p.x, y: p.y, yaw: m.pose.yaw, v: m.twist.linear.x, t: m.timestamp.sec + 1e-9 * m.timestamp.nsec };
      $("odom").textContent = `x ${fmt(p.x)} y ${fmt(p.y)} m, heading ${fmt(m.pose.yaw * 57.2958, 1)}°, ` +
                              `v ${fmt(m.twist.linear.x)} m/s`;
      state.speeds.push(m.twist.linear.x);
      if (state.speeds.length > 1200) state.speeds.shift();
      const last = state.trail[state.trail.length - 1];
      if (!last || Math.hypot(p.x - last.x, p.y - last.y) > 0.2) state.trail.push({ x: p.x, y: p.y });
      drawPlot();
      drawMap();
    } else if (topic === "/odom/predicted") {
      const p = m.pose.position;
      state.predicted = { x: p.x, y: p.y, yaw: m.pose.yaw };
      $("odom-predicted").textContent = `x ${fmt(p.x)} y ${fmt(p.y)} m, heading ${fmt(m.pose.yaw * 57.2958, 1)}°`;
    } else if (topic === "/link") {
      state.link = m;
      $("link").textContent = `link ↑ ${fmt(m.uplink_delay_s)} s ↓ ${fmt(m.downlink_delay_s)} s, telemetry age ` +
                              `${fmt(m.telemetry_age_s)} s, ${m.commands_in_flight} commands in flight, ` +
                              `${m.images_dropped} images dropped`;
      if (m.utc !== undefined) {
        $("sky").textContent = `sim ${fmt(m.sim_time_s, 1)} s, ${m.utc.replace(/\.\d+Z$/, "Z")} UTC; ` +
                               `Sun ${fmt(m.sun_elevation_deg, 1)}°, Earth ${fmt(m.earth_elevation_deg, 1)}° above the horizon`;
      }
    } else if (topic === "/los") {
      state.los = m.visible_terrain_ray;
      $("los").textContent = m.visible_terrain_ray ? "base in sight" : "base hidden";
      $("los").className = m.visible_terrain_ray ? "good" : "bad";
    } else if (topic === "/validation") {
      state.violations = m.total;
      $("validation").textContent = `${m.total} (last: ${m.rule} ${m.detail})`;
    } else if (topic === "/map") {
      if (state.map) return;  // the terrain does not change: the first is kept
      const img = new Image();
      img.onload = () => { state.map = { img, m }; drawMap(); };
      img.src = "data:image/jpeg;base64," + m.data;
    } else if (topic === "/power") {
      state.power = m;
      $("power").textContent = `${fmt(100 * m.state_of_charge, 1)} %, ${fmt(m.energy_Wh, 1)} Wh used`;
    }
  }

  // the plan view: the relief, the path driven, the base, the rover as the
  // delayed telemetry has it (red) and as predicted (yellow); north up
  function drawMap() {
    const c = $("map");
    if (!state.map || !c) return;
    const g = c.getContext("2d"), { img, m } = state.map;
    g.drawImage(img, 0, 0, c.width, c.height);
    const sx = c.width / m.width, sy = c.height / m.height;
    const at = (x, y) => [((x - m.origin_x_m) / m.spacing_m) * sx, (m.height - (y - m.origin_y_m) / m.spacing_m) * sy];
    g.strokeStyle = "#6cf";
    g.lineWidth = 2;
    g.beginPath();
    state.trail.forEach((q, k) => { const [u, v] = at(q.x, q.y); k ? g.lineTo(u, v) : g.moveTo(u, v); });
    g.stroke();
    const dot = (q, colour, r) => {
      if (!q) return;
      const [u, v] = at(q.x, q.y);
      g.fillStyle = colour;
      g.beginPath();
      g.arc(u, v, r, 0, 2 * Math.PI);
      g.fill();
      if (q.yaw !== undefined) {
        g.strokeStyle = colour;
        g.beginPath();
        g.moveTo(u, v);
        g.lineTo(u + 3 * r * Math.cos(q.yaw), v - 3 * r * Math.sin(q.yaw));
        g.stroke();
      }
    };
    dot(m.base, "#f93", 5);
    dot(state.predicted, "#fd0", 4);
    dot(state.odom, "#f44", 4);  // on top: where the rover was last seen
    state.map_drawn = (state.map_drawn || 0) + 1;
  }

  function drawPlot() {
    const c = $("plot"), g = c.getContext("2d");
    g.clearRect(0, 0, c.width, c.height);
    g.strokeStyle = "#6cf";
    g.beginPath();
    const s = state.speeds, top = 1.5;
    s.forEach((v, k) => {
      const x = (k / 1200) * c.width, y = c.height * (1 - Math.max(0, Math.min(v, top)) / top);
      k ? g.lineTo(x, y) : g.moveTo(x, y);
    });
    g.stroke();
  }

  // driving: keyboard with Space as the deadman, or a gamepad with LB
  const keys = new Set();
  addEventListener("keydown", (e) => { keys.add(e.code); if (e.code === "Space" || e.code.startsWith("Arrow")) e.preventDefault(); });
  addEventListener("keyup", (e) => keys.delete(e.code));
  addEventListener("blur", () => keys.clear());
  const V = 0.6, W = 0.3;  // m/s, rad/s at full command
  setInterval(() => {
    let v = 0, w = 0, deadman = keys.has("Space");
    if (deadman) {
      if (keys.has("ArrowUp") || keys.has("KeyW")) v += V;
      if (keys.has("ArrowDown") || keys.has("KeyS")) v -= V;
      if (keys.has("ArrowLeft") || keys.has("KeyA")) w += W;
      if (keys.has("ArrowRight") || keys.has("KeyD")) w -= W;
    }
    for (const pad of navigator.getGamepads ? navigator.getGamepads() : []) {
      if (!pad || deadman) continue;
      if (pad.buttons[4] && pad.buttons[4].pressed) {
        deadman = true;
        const dz = (x) => (Math.abs(x) < 0.08 ? 0 : x);
        v = -dz(pad.axes[1] || 0) * V;
        w = -dz(pad.axes[0] || 0) * W;
      }
    }
    state.deadman = deadman;
    state.command = { v, w };
    $("drive").textContent = deadman ? "driving" : "released";
    $("drive").className = deadman ? "driving" : "idle";
    $("command").textContent = `v ${fmt(v)} m/s, ω ${fmt(w)} rad/s`;
    if (!state.connected || !cmdAdvertised || ws.readyState !== WebSocket.OPEN) return;
    const twist = JSON.stringify({ linear: { x: v, y: 0, z: 0 }, angular: { x: 0, y: 0, z: w } });
    const body = new TextEncoder().encode(twist), buf = new Uint8Array(5 + body.length);
    buf[0] = 1;
    new DataView(buf.buffer).setUint32(1, cmdChannel, true);
    buf.set(body, 5);
    ws.send(buf);
    state.published++;
  }, 100);
})();
