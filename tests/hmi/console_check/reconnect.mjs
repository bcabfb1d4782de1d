// The console page across a partition (tests/interop/netem_test.cc runs it
// in namespace B of netem_link, the console in A): opens the page in
// headless Chromium, waits for both views to show a frame, cuts the link
// (SIGUSR1 to $NETEM_LINK_PID) for PARTITION_S, heals it (SIGUSR2), and
// waits for the page to reconnect by itself and show new frames. Prints one
// JSON object with what it saw and when (seconds).
// Usage: node reconnect.mjs http://HOST:PORT/ PARTITION_S
import { chromium } from "playwright-core";

const [url, partitionS] = [process.argv[2], Number(process.argv[3] ?? 6)];
const link = Number(process.env.NETEM_LINK_PID);
const out = { loaded: false, frames_before: null, lost_after_s: null, lost_why: null, healed_after_s: null,
              connected_after_heal_s: null, reconnected_after_heal_s: null, frames_after: null, connects: null, losses: null, error: null,
              waiting_for: null, console: [] };
// each wait's limit (a Debug build of selene renders its first frames slowly)
const timeout = Number(process.env.SELENE_CHECK_TIMEOUT_MS ?? 60000);
const sleep = (ms) => new Promise((r) => setTimeout(r, ms));
const browser = await chromium.launch({
  executablePath: process.env.CHROMIUM ?? "/usr/bin/chromium",
  headless: true,
  args: ["--no-sandbox", "--disable-gpu", "--disable-dev-shm-usage"],
});
try {
  if (!(link > 0)) throw new Error("NETEM_LINK_PID is not set (run by netem_link)");
  const page = await browser.newPage({ viewport: { width: 1280, height: 960 } });
  page.on("console", (m) => { if (out.console.length < 50) out.console.push(`${m.type()}: ${m.text()}`); });
  // the console starts in the other namespace meanwhile: try until it answers
  for (let k = 0; ; ++k) {
    try {
      await page.goto(url, { timeout: 5000 });
      break;
    } catch (e) {
      if (k >= 60) throw e;
      await sleep(500);
    }
  }
  out.loaded = (await page.title()) === "Selene operator console";
  const state = () => page.evaluate(() => JSON.parse(JSON.stringify(window.selene)));
  const until = async (what, fn, arg) => {
    out.waiting_for = what;
    await page.waitForFunction(fn, arg, { timeout, polling: 50 });
    out.waiting_for = null;
  };
  await until("connection", () => window.selene.connected);
  await until("a frame of each view", () => window.selene.frames.delayed >= 1 && window.selene.frames.predicted >= 1);
  out.frames_before = (await state()).frames;
  // the cut: the page notices by itself (nothing closes a TCP connection in a partition)
  const cut = Date.now();
  process.kill(link, "SIGUSR1");
  await until("the page to see the link lost", () => !window.selene.connected);
  out.lost_after_s = (Date.now() - cut) / 1000;
  out.lost_why = (await state()).lost_why;
  await sleep(Math.max(0, partitionS * 1000 - (Date.now() - cut)));
  process.kill(link, "SIGUSR2");
  const healed = Date.now();
  out.healed_after_s = (healed - cut) / 1000;
  const atHeal = (await state()).frames;
  await until("a connection again", () => window.selene.connected);
  out.connected_after_heal_s = (Date.now() - healed) / 1000;
  await until("2 new frames of each view", (f) => window.selene.frames.delayed >= f.delayed + 2 &&
                                                  window.selene.frames.predicted >= f.predicted + 2, atHeal);
  out.reconnected_after_heal_s = (Date.now() - healed) / 1000;
  const after = await state();
  out.frames_after = after.frames;
  out.connects = after.connects;
  out.losses = after.losses;
} catch (e) {
  out.error = String(e);
} finally {
  await browser.close();
}
console.log(JSON.stringify(out));
