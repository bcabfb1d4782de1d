// Opens Selene's console page in headless Chromium (Debian's /usr/bin/chromium
// driven by playwright-core), waits for both views to update, drives with the
// keyboard (Space as the deadman, ArrowUp forward) until the delayed odometry
// shows the rover moving, releases the deadman and waits for it to stop;
// then drives again and cuts the link: the page closes with the keys held
// (selene's report then says how the rover stopped). Keeps a screenshot.
// Prints one JSON object with what it saw.
// Usage: node check.mjs http://127.0.0.1:PORT/ SCREENSHOT.png
import { chromium } from "playwright-core";

const [url, shot] = process.argv.slice(2);
const out = { loaded: false, frames: null, moved: null, stopped: null, cut: null, error: null, published: 0, waiting_for: null,
              state: null, console: [] };
const browser = await chromium.launch({
  executablePath: process.env.CHROMIUM ?? "/usr/bin/chromium",
  headless: true,
  args: ["--no-sandbox", "--disable-gpu", "--disable-dev-shm-usage"],
});
const sleep = (ms) => new Promise((r) => setTimeout(r, ms));
// each wait's limit (a sanitizer build of selene renders and drives slower)
const timeout = Number(process.env.SELENE_CHECK_TIMEOUT_MS ?? 30000);
try {
  const page = await browser.newPage({ viewport: { width: 1280, height: 960 } });
  await page.goto(url);
  out.loaded = (await page.title()) === "Selene operator console";
  const state = () => page.evaluate(() => JSON.parse(JSON.stringify(window.selene)));
  // what failed to come, when a wait times out: one wait per condition, and
  // the page's state and warnings with the error
  page.on("console", (m) => { if (out.console.length < 50) out.console.push(`${m.type()}: ${m.text()}`); });
  page.on("websocket", (ws) => ws.on("close", () => out.console.push("websocket closed")));
  const until = async (what, fn, arg) => {
    out.waiting_for = what;
    await page.waitForFunction(fn, arg, { timeout });
    out.waiting_for = null;
  };
  // the connection, odometry and both views update
  await until("connection", () => window.selene.connected);
  await until("odometry", () => window.selene.odom !== null);
  await until("3 delayed frames", () => window.selene.frames.delayed >= 3);
  await until("3 predicted frames", () => window.selene.frames.predicted >= 3);
  await until("the map", () => window.selene.map !== null && window.selene.map_drawn > 0);
  const before = await state();
  out.frames = before.frames;
  const x0 = before.odom.x;
  // drive: hold the deadman and forward until the delayed telemetry shows motion
  await page.keyboard.down("Space");
  await page.keyboard.down("ArrowUp");
  await until("the delayed odometry to show motion", (x) => window.selene.odom.x > x + 0.3, x0);
  const driving = await state();
  out.moved = { x0, x: driving.odom.x, v: driving.odom.v, predicted_x: driving.predicted?.x ?? null };
  await page.screenshot({ path: shot });
  // the predicted path on the predicted view: its yellow pixels, as decoded
  out.path_pixels = await page.evaluate(() => {
    const img = document.getElementById("predicted");
    const c = document.createElement("canvas");
    c.width = img.naturalWidth;
    c.height = img.naturalHeight;
    const g = c.getContext("2d");
    g.drawImage(img, 0, 0);
    const d = g.getImageData(0, 0, c.width, c.height).data;
    let n = 0;
    for (let k = 0; k < d.length; k += 4) n += d[k] > 200 && d[k + 1] > 160 && d[k + 2] < 80;
    return { yellow: n, of: c.width * c.height };
  });
  // release: the rover stops (seen a round trip later)
  await page.keyboard.up("ArrowUp");
  await page.keyboard.up("Space");
  const released = Date.now();
  await until("the rover to stop", () => Math.abs(window.selene.odom.v) < 0.05);
  const after = await state();
  out.stopped = { after_s: (Date.now() - released) / 1000, v: after.odom.v, x: after.odom.x };
  out.frames = after.frames;
  out.published = after.published;
  out.fps = after.fps;
  // the map panel: the relief drawn, the rover's marker on it (red pixels)
  out.map = await page.evaluate(() => {
    const c = document.getElementById("map"), d = c.getContext("2d").getImageData(0, 0, c.width, c.height).data;
    let red = 0, grey = 0;
    for (let k = 0; k < d.length; k += 4) {
      red += d[k] > 200 && d[k + 1] < 100 && d[k + 2] < 100;
      grey += Math.abs(d[k] - d[k + 1]) < 8 && Math.abs(d[k + 1] - d[k + 2]) < 8 && d[k] > 20;
    }
    return { red, grey, of: c.width * c.height, trail: window.selene.trail.length };
  });
  out.sky = await page.evaluate(() => document.getElementById("sky").textContent);
  out.rates = await page.evaluate(() => document.getElementById("rates").textContent);
  // frame rendered -> decoded on the page, ms (median, p95, extremes, n)
  const stats = (v) => {
    const s = [...v].sort((a, b) => a - b);
    const q = (p) => s[Math.min(s.length - 1, Math.floor(p * s.length))];
    return { n: s.length, p50_ms: s.length ? q(0.5) : null, p95_ms: s.length ? q(0.95) : null,
             min_ms: s.length ? s[0] : null, max_ms: s.length ? s[s.length - 1] : null };
  };
  out.shown = { delayed: stats(after.shown_ms.delayed), predicted: stats(after.shown_ms.predicted) };
  // the link cut while driving: keys held, the page gone
  await page.keyboard.down("Space");
  await page.keyboard.down("ArrowUp");
  await until("motion again before the cut", (x) => window.selene.odom.x > x + 0.2, after.odom.x);
  const cut = await state();
  out.cut = { x: cut.odom.x, v: cut.odom.v };
  await page.close();
} catch (e) {
  out.error = String(e);
  try {
    const page = browser.contexts()[0]?.pages()[0];
    if (page) {
      out.state = await page.evaluate(() => {
        const s = window.selene;
        return s ? { connected: s.connected, frames: s.frames, odom: s.odom, published: s.published, link: s.link } : null;
      });
    }
  } catch (e2) {
    out.state = `unreadable: ${e2}`;
  }
}
await browser.close();
console.log(JSON.stringify(out));
