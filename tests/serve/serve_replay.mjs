// imulab serve --replay end to end in headless Chromium (issue 7): a
// recording made on the emulated stick (ideal chips, so the fusion follows
// the turn closely; turning about z at 45 °/s) plays in
// the page; pause holds the position, seek moves it (and the board), speed
// makes it play faster; Ctrl-C stops the program cleanly.
// Saves BINARY_DIR/serve_replay.png.
//   node serve_replay.mjs IMULAB BINARY_DIR
import path from "node:path";
import { spawnSync } from "node:child_process";
import { launchChromium } from "../web/chromium.mjs";
import { startServe, stopServe, quaternionAngleDeg, openPage, sleep, report } from "./serve_helpers.mjs";

const [imulab, outDir] = process.argv.slice(2);
const failures = [];
const check = (ok, what) => { if (!ok) failures.push(what); };
const recording = path.join(outDir, "serve_replay.imrec");
const rec = spawnSync(imulab, ["record", "--bus", "sim", "-o", recording, "--duration", "12", "--turn", "z,45,0", "--ideal", "--overwrite"],
                      { encoding: "utf8" });
if (rec.status !== 0) {
  console.log(`FAIL imulab record: ${rec.status}\n${rec.stderr}`);
  process.exit(1);
}

const serve = startServe(imulab, ["--replay", recording]);
const { browser, close } = await launchChromium();
const replay = (page) => page.evaluate(() => window.imulabServe.state.replay);
try {
  const url = await serve.url;
  const page = await openPage(browser, url, failures);
  await page.goto(url, { waitUntil: "load" });
  await page.waitForFunction(() => window.imulabServe && window.imulabServe.state.replay, null, { timeout: 20000 });
  check(await page.$eval("#replay", (e) => !e.hidden), "replay controls hidden");
  const r0 = await replay(page);
  check(Math.abs(r0.duration_s - 12) < 0.2, `replay state: ${JSON.stringify(r0)}`);
  // A replay waits paused at 0 for a play (src/serve/PROTOCOL.md): the server
  // started seconds before this page, and still nothing has played.
  check(!r0.playing && r0.position_s === 0 && !r0.at_end, `a replay before any play: ${JSON.stringify(r0)}`);
  await sleep(1000);
  const rWait = await replay(page);
  const framesWaiting = await page.evaluate(() => window.imulabServe.state.frames);
  check(!rWait.playing && rWait.position_s === 0 && framesWaiting === 0,
        `a replay nobody pressed play on moved: ${JSON.stringify(rWait)}, ${framesWaiting} frames`);
  check((await page.$eval("#play", (e) => e.textContent)) === "Play", "the play button does not offer Play before the start");
  await page.click("#play");
  await page.waitForFunction(() => window.imulabServe.state.replay.playing && window.imulabServe.state.frames > 10 &&
                             window.imulabServe.state.replay.position_s > 0.1, null, { timeout: 5000 });
  const rPlaying = await replay(page);
  check(rPlaying.position_s < 3, `after play: ${JSON.stringify(rPlaying)}`);

  // Pause holds the position.
  await page.click("#play");
  await page.waitForFunction(() => !window.imulabServe.state.replay.playing, null, { timeout: 5000 });
  const held = (await replay(page)).position_s;
  await sleep(1000);
  const r1 = await replay(page);
  check(!r1.playing && r1.position_s === held, `paused replay moved: ${held} -> ${r1.position_s}`);
  check((await page.$eval("#play", (e) => e.textContent)) === "Play", "the play button does not offer Play when paused");

  // Seek (paused): the position and the board go there. 45 °/s about z: 3 s → 9 s is 270°, i.e. 90° apart.
  const seek = async (s) => {
    await page.$eval("#seek", (e, v) => { e.value = String(v); e.dispatchEvent(new Event("change")); }, s);
    await page.waitForFunction((v) => Math.abs(window.imulabServe.state.replay.position_s - v) < 0.05, s, { timeout: 5000 });
    await sleep(200);
    return page.evaluate(() => window.imulabServe.state.lastQuaternion);
  };
  const qa = await seek(3);
  const qb = await seek(9);
  const apart = quaternionAngleDeg(qa, qb);
  check(Math.abs(apart - 90) < 10, `the board 3 s and 9 s into a 45 °/s turn: ${apart.toFixed(1)}° apart, not ~90°`);
  const qc = await seek(3);
  check(quaternionAngleDeg(qa, qc) < 0.5, `seeking back to 3 s gave another orientation (${quaternionAngleDeg(qa, qc).toFixed(2)}°)`);

  // Speed 4×, play: ~4 s of recording per second.
  await page.selectOption("#speed", "4");
  await page.waitForFunction(() => window.imulabServe.state.replay.speed === 4, null, { timeout: 5000 });
  const before = (await replay(page)).position_s;
  await page.click("#play");
  await sleep(1000);
  const after = (await replay(page)).position_s;
  check(after - before > 2.5 && after - before < 6, `at 4× the position went ${before} -> ${after} in 1 s`);
  await page.screenshot({ path: path.join(outDir, "serve_replay.png"), fullPage: true });
} catch (e) {
  failures.push(String(e && e.stack ? e.stack : e));
} finally {
  await close();
}
const { code } = await stopServe(serve);
check(code === 0, `imulab serve --replay exited ${code} after SIGINT:\n${serve.stderr()}`);
check(/replay of .* stopped at/.test(serve.stderr()), `no replay summary:\n${serve.stderr()}`);
report(failures, `ok: replay pause, seek and speed; screenshot ${path.join(outDir, "serve_replay.png")}`);
