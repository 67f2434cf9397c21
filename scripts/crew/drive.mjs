// Drives the crew page in headless Chromium (Debian's /usr/bin/chromium, through
// playwright-core) as a person would look at it, until the daemon's stream ends, and prints
// what the page showed as JSON on stdout (tests/crew.rs asserts on it).
//
//   node scripts/crew/drive.mjs URL [--shots DIR] [--timeout S] [--no-go-after N] [--day-after N]
//                                   [--log N] [--heap-every S]
//
// URL: the page (http://127.0.0.1:PORT/). With --shots, screenshots into DIR: no-go.png (the
// first tick after N = 100 with a no-go light and a quiet window to count down to), day.png
// (after N = 200 ticks), night.png (the theme button clicked), tablet-night.png (a tablet's
// viewport). --log: the page keeps the last N ticks' lights (default 100000); --heap-every:
// the JS heap after a garbage collection every S seconds too (the hour-long run of
// docs/crew.md).
// The JSON: ticks shown, the latencies (ms, publication to the frame that shows it), the
// lights of every tick (seq, forecast seq, "name=light,…"), the legend as the page lists it,
// the JS heap after a garbage collection near the start and at the end, and any page error.
import { chromium } from "playwright-core";
import fs from "node:fs";
import path from "node:path";

const args = process.argv.slice(2);
const url = args[0];
const opt = (name, dflt) => {
  const i = args.indexOf(`--${name}`);
  return i >= 0 ? args[i + 1] : dflt;
};
const shots = opt("shots", null);
const timeoutS = Number(opt("timeout", "600"));
const noGoAfter = Number(opt("no-go-after", "100"));
const dayAfter = Number(opt("day-after", "200"));
const keepLog = Number(opt("log", "100000"));
const heapEvery = Number(opt("heap-every", "0"));
if (!url) {
  console.error("usage: node scripts/crew/drive.mjs URL [--shots DIR] [--timeout S]");
  process.exit(2);
}
const executablePath = process.env.CHROMIUM || "/usr/bin/chromium";
const browser = await chromium.launch({
  executablePath,
  headless: true,
  // As root on a machine with a closed network: no sandbox, nothing fetched in the background.
  args: ["--no-sandbox", "--disable-gpu", "--disable-quic", "--no-first-run",
         "--disable-background-networking", "--disable-component-update", "--disable-sync"],
});
const errors = [];
const out = { url, ticks: 0, latencies: [], log: [], legend: [], shots: [], heap: {}, errors };
try {
  const page = await browser.newPage({ viewport: { width: 1280, height: 900 } });
  page.on("pageerror", (e) => errors.push(`pageerror: ${e.message}`));
  // The event stream cut when the daemon stops, and the page's attempts to reconnect, are
  // what a stopped daemon looks like, not errors of the page.
  page.on("console", (m) => {
    if (m.type() === "error" && !m.location().url.endsWith("/events")) errors.push(`console: ${m.text()} (${m.location().url})`);
  });
  const cdp = await page.context().newCDPSession(page);
  const heap = async () => {
    await cdp.send("HeapProfiler.collectGarbage");
    return (await cdp.send("Runtime.getHeapUsage")).usedSize;
  };
  const deadline = Date.now() + timeoutS * 1000;
  const left = () => Math.max(1000, deadline - Date.now());
  await page.goto(`${url}?theme=day&log=${keepLog}`);
  await page.waitForFunction(() => window.crew && window.crew.ticks > 0, null, { timeout: left() });
  await page.waitForFunction(() => window.crew.legend.length > 0, null, { timeout: left() });
  out.heap.start = await heap();
  out.heap.start_tick = await page.evaluate(() => window.crew.ticks);
  const shoot = async (name) => {
    if (!shots) return;
    // A screenshot of a live page: one taken after the daemon stopped shows its grey lights.
    if (!await page.evaluate(() => window.crew.connected && !document.body.classList.contains("stale"))) {
      errors.push(`${name}: the stream had ended or gone stale before the screenshot (give the daemon more ticks)`);
    }
    fs.mkdirSync(shots, { recursive: true });
    const file = path.join(shots, name);
    await page.screenshot({ path: file, fullPage: true });
    out.shots.push(file);
  };
  const streaming = () => page.evaluate(() => window.crew.connected);
  const ticksAtLeast = (n) => page.waitForFunction((n) => window.crew.ticks >= n, n, { timeout: left() });
  if (shots) {
    // A no-go with a quiet window ahead (the countdown a person waits on), once warmed up.
    await ticksAtLeast(noGoAfter);
    const nogo = await page.waitForFunction(() => [...document.querySelectorAll(".tile")]
      .some((t) => !t.hidden && t.dataset.light === "no_go" && Number(t.querySelector(".quiet").dataset.inS) > 0),
      null, { timeout: left() }).then(() => true, () => false);
    if (nogo) await shoot("no-go.png");
    else errors.push("no tick showed a no-go with a quiet window ahead");
    // The day view once the live verification has scored the leads shown.
    // (a go or a caution when one comes within 20 s: the other light of the pair)
    await ticksAtLeast(dayAfter);
    await page.waitForFunction(() => [...document.querySelectorAll(".tile")]
      .some((t) => !t.hidden && t.dataset.light !== "no_go"), null, { timeout: 20000 }).catch(() => {});
    await shoot("day.png");
    // Heave at the helideck instead of the centre of gravity, as the helideck officer picks it:
    // the chart's value now and both series' of the tick it shows, read in one go.
    const picked = await page.selectOption("#point", "helideck").then(() => true, () => false);
    if (picked) {
      await page.waitForTimeout(600);
      out.point = await page.evaluate(() => {
        const t = window.crew.lastTick;
        const i = t.motion.lead_s.findIndex((l) => Math.abs(l) < 1e-9);
        const at = t.points.find((p) => p.name === "helideck");
        return {
          value: document.getElementById("point").value,
          shown: document.querySelector("#chart-heave .title .meta").textContent,
          point_now: at ? at.points[i].mean : null,
          cg_now: t.motion.dofs.find((d) => d.name === "heave").points[i].mean,
        };
      });
    }
    await page.click("#theme");
    await page.waitForTimeout(600);
    await shoot("night.png");
    await page.setViewportSize({ width: 820, height: 1180 });
    await page.waitForTimeout(600);
    await shoot("tablet-night.png");
  }
  // Until the daemon stops (its stream ends) or the time is up.
  out.heap.samples = [];
  let nextHeap = Date.now() + heapEvery * 1000;
  while (Date.now() < deadline && await streaming()) {
    await page.waitForTimeout(250);
    if (heapEvery > 0 && Date.now() >= nextHeap) {
      nextHeap += heapEvery * 1000;
      const ticks = await page.evaluate(() => window.crew.ticks);
      out.heap.samples.push([ticks, await heap()]);
      process.stderr.write(`drive: ${ticks} ticks, JS heap ${out.heap.samples.at(-1)[1]} bytes\n`);
    }
  }
  out.heap.end = await heap();
  // The stream is gone: the page must say its lights are not current.
  await page.waitForTimeout(4000);
  Object.assign(out, await page.evaluate(() => {
    const c = window.crew;
    const n = Math.min(c.ticks, c.latencies.length);
    return {
      ticks: c.ticks,
      last_seq: c.lastSeq,
      latencies: Array.from(c.latencies.slice(0, n)),
      log: c.log,
      legend: [...document.querySelectorAll("#legend li")].map((li) => [li.dataset.flag, li.textContent]),
      banner: document.getElementById("banner").textContent,
      stale: document.body.classList.contains("stale"),
    };
  }));
  out.heap.end_tick = out.ticks;
} catch (e) {
  errors.push(`driver: ${e.message}`);
} finally {
  await browser.close();
}
process.stdout.write(JSON.stringify(out) + "\n");
