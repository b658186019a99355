// Launches Debian's Chromium headless for the browser tests (tests/report,
// tests/serve) through playwright-core: never a downloaded browser. The flags
// keep it off the network this machine does not have (no background
// connections, no component updates) and let it run as root in CI.
import { createRequire } from "node:module";
import path from "node:path";
import fs from "node:fs";

const require = createRequire(import.meta.url);

export function playwright() {
  const modules = process.env.IMULAB_WEB_NODE_MODULES;
  if (!modules) throw new Error("IMULAB_WEB_NODE_MODULES is not set (ctest sets it to web/node_modules)");
  return require(path.join(modules, "playwright-core"));
}

export async function launchChromium() {
  const executablePath = process.env.IMULAB_CHROMIUM || "/usr/bin/chromium";
  if (!fs.existsSync(executablePath)) throw new Error(`${executablePath} not found: run ./scripts/install-deps (Debian package chromium)`);
  const { chromium } = playwright();
  const browser = await chromium.launch({
    executablePath,
    headless: true,
    args: ["--no-sandbox", "--disable-gpu", "--disable-quic", "--no-first-run", "--disable-background-networking",
           "--disable-component-update", "--disable-sync", "--use-gl=swiftshader", "--enable-unsafe-swiftshader"],
  });
  // playwright gives the browser a fresh temporary profile and removes it on close.
  return { browser, close: () => browser.close() };
}

// A canvas that drew something: any pixel differing from the first one.
export async function canvasIsDrawn(page, selector) {
  return page.$eval(selector, (c) => {
    const ctx = c.getContext("2d");
    if (!ctx) return false;
    const d = ctx.getImageData(0, 0, c.width, c.height).data;
    for (let i = 4; i < d.length; i += 4)
      if (d[i] !== d[0] || d[i + 1] !== d[1] || d[i + 2] !== d[2] || d[i + 3] !== d[3]) return true;
    return false;
  });
}
