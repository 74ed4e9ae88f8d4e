// The SAGE console tested as a person uses it: Debian's chromium (headless, driven by
// playwright-core) opens the page sage-view serves, waits until it shows the map, the
// markers, the trajectory and the mission status, types a query into the box and waits for
// the explorer's status to list it, then takes a screenshot. Prints one JSON object (the DOM
// counters, the page's errors); exit 1 when something did not show up in time.
//   node view_check.mjs URL SCREENSHOT.png QUERY
import { chromium } from "playwright-core";

const [url, shot, query] = process.argv.slice(2);
if (!url || !shot || !query) {
  console.error("usage: node view_check.mjs URL SCREENSHOT.png QUERY");
  process.exit(2);
}
const browser = await chromium.launch({
  executablePath: process.env.SAGE_CHROMIUM ?? "/usr/bin/chromium",
  args: ["--no-sandbox", "--disable-gpu", "--enable-unsafe-swiftshader", "--disable-quic",
         "--no-first-run", "--disable-background-networking", "--disable-component-update",
         "--disable-sync"],
});
const out = { errors: [] };
let ok = true;
try {
  const page = await browser.newPage({ viewport: { width: 1400, height: 860 } });
  page.on("pageerror", (e) => out.errors.push(String(e)));
  page.on("console", (m) => { if (m.type() === "error") out.errors.push(m.text()); });
  await page.goto(url);
  const counts = async () => page.evaluate(() => Object.fromEntries(
    ["n-voxels", "n-markers", "n-poses", "n-status", "n-found", "n-objects", "camera"].map(
      (id) => [id, Number(document.getElementById(id).dataset.count)])));
  try {
    await page.waitForFunction(() => ["n-voxels", "n-markers", "n-poses", "n-status"].every(
      (id) => Number(document.getElementById(id).dataset.count) > 0), null, { timeout: 90000 });
  } catch (e) {
    ok = false;
    out.waiting = "map, markers, poses and status did not all arrive";
  }
  out.before = await counts();
  out.state = await page.textContent("#state");
  await page.fill("#query", query);
  await page.selectOption("#mode", "add");
  await page.click("#send");
  const text = query.split(":")[0];
  try {
    await page.waitForSelector(`#queries li[data-query="${text}"]`, { timeout: 60000 });
    out.query_listed = true;
  } catch (e) {
    ok = false;
    out.query_listed = false;
  }
  out.queries = await page.$$eval("#queries li", (l) => l.map((e) => e.textContent));
  out.log = await page.$$eval("#log div", (l) => l.map((e) => e.textContent));
  out.after = await counts();
  await page.waitForTimeout(500);
  await page.screenshot({ path: shot });
} finally {
  await browser.close();
}
console.log(JSON.stringify(out));
process.exit(ok ? 0 : 1);
