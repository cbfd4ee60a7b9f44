// Times three.js's frame on a glTF scene in headless Chromium whose WebGL runs on Mesa's llvmpipe
// (the CPU rasteriser penumbra's lavapipe shares), one fresh page per variant; see frame.js for
// what a frame is. Fails when the WebGL renderer is not llvmpipe (e.g. Chromium fell back to
// SwiftShader), unless --allow-any-renderer.
// Prints one JSON object (renderer, size, triangles, median/min ms per variant) and writes it to
// --json. Usage:
//   node run.js --glb SCENE.glb [--variants none,basic,pcf] [--frames 20] [--warmup 3]
//               [--map-size 2048] [--json OUT.json] [--png-dir DIR] [--chromium /usr/bin/chromium]
//               [--allow-any-renderer] [--timeout-s 900]
import { spawn } from 'node:child_process';
import fs from 'node:fs';
import os from 'node:os';
import path from 'node:path';
import { parseArgs } from 'node:util';
import { chromium } from 'playwright-core';
import { serve } from './serve.js';

const { values: args } = parseArgs({
  options: {
    glb: { type: 'string' },
    variants: { type: 'string', default: 'none,basic,pcf' },
    frames: { type: 'string', default: '20' },
    warmup: { type: 'string', default: '3' },
    'map-size': { type: 'string', default: '2048' },
    json: { type: 'string' },
    'png-dir': { type: 'string' },
    chromium: { type: 'string', default: '/usr/bin/chromium' },
    'allow-any-renderer': { type: 'boolean', default: false },
    'timeout-s': { type: 'string', default: '900' },
  },
});
if (!args.glb) {
  console.error('usage: node run.js --glb SCENE.glb [--variants none,basic,pcf] [--frames N] [--warmup N] [--json FILE]');
  process.exit(2);
}

function chromiumFlags(userDataDir) {
  return [
    '--headless',
    // Root in a container: no user namespaces for the sandbox.
    '--no-sandbox',
    // No network but the local page server.
    '--disable-quic', '--no-first-run', '--disable-background-networking', '--disable-component-update',
    '--disable-sync', '--no-default-browser-check', `--user-data-dir=${userDataDir}`,
    '--remote-debugging-port=0', '--remote-allow-origins=*',
    // WebGL on ANGLE's GLES backend over Mesa's EGL, i.e. llvmpipe here (`--use-angle=gl` wants an X
    // display; Chromium's default is ANGLE on SwiftShader). llvmpipe is on Chromium's GPU blocklist
    // (no WebGL without --ignore-gpu-blocklist); no SwiftShader fallback: without llvmpipe, WebGL fails.
    '--use-gl=angle', '--use-angle=gl-egl', '--ignore-gpu-blocklist', '--disable-software-rasterizer',
    // No frame pacing or throttling of a page nobody looks at.
    '--disable-gpu-vsync', '--disable-frame-rate-limit', '--disable-background-timer-throttling',
    '--disable-renderer-backgrounding', '--disable-backgrounding-occluded-windows',
    // The canvas is 1920×1080 CSS pixels at device pixel ratio 1, wholly inside the window.
    '--window-size=1920,1080', '--force-device-scale-factor=1',
    'about:blank',
  ];
}

/** Starts Chromium with exactly our flags; resolves to { process, wsEndpoint }. */
function launchChromium(flags) {
  return new Promise((resolve, reject) => {
    // Its own process group, so that stopping it stops its GPU, renderer and utility processes too.
    const child = spawn(args.chromium, flags, { stdio: ['ignore', 'ignore', 'pipe'], detached: true });
    let log = '';
    const timer = setTimeout(() => reject(new Error(`Chromium did not start in 60 s:\n${log}`)), 60_000);
    child.on('error', reject);
    child.on('exit', (code) => reject(new Error(`Chromium exited (${code}) before it listened:\n${log}`)));
    child.stderr.on('data', (chunk) => {
      log += chunk;
      const match = /DevTools listening on (ws:\/\/\S+)/.exec(log);
      if (match) {
        clearTimeout(timer);
        resolve({ process: child, wsEndpoint: match[1], log: () => log });
      }
    });
  });
}

/** SIGTERM to the process group `pid` leads, then waits (up to 10 s, then SIGKILL) until it is gone. */
async function stopProcessGroup(pid) {
  const alive = () => {
    try {
      process.kill(-pid, 0);
      return true;
    } catch {
      return false;
    }
  };
  if (alive()) process.kill(-pid, 'SIGTERM');
  for (let waited = 0; alive(); waited += 100) {
    if (waited === 10_000) process.kill(-pid, 'SIGKILL');
    await new Promise((resolve) => setTimeout(resolve, 100));
  }
}

async function runVariant(context, url, variant) {
  const page = await context.newPage();
  const messages = [];
  page.on('console', (m) => messages.push(`${m.type()}: ${m.text()}`));
  page.on('pageerror', (e) => messages.push(`pageerror: ${e}`));
  const query = new URLSearchParams({ variant, frames: args.frames, warmup: args.warmup, map_size: args['map-size'] });
  await page.goto(`${url}/page.html?${query}`);
  await page.waitForFunction(() => window.bench?.status !== 'running', null, { timeout: Number(args['timeout-s']) * 1000, polling: 250 });
  const bench = await page.evaluate(() => window.bench);
  if (bench.status !== 'done') throw new Error(`variant ${variant}: ${bench.error}\n${messages.join('\n')}`);
  if (args['png-dir']) {
    const png = await page.evaluate(() => window.renderPng());
    fs.mkdirSync(args['png-dir'], { recursive: true });
    fs.writeFileSync(path.join(args['png-dir'], `${variant}.png`), Buffer.from(png.split(',')[1], 'base64'));
  }
  await page.close();
  return { ...bench.result, console: messages.filter((m) => !m.startsWith('log:')) };
}

const userDataDir = fs.mkdtempSync(path.join(os.tmpdir(), 'penumbra-threejs-'));
const { server, url } = await serve(args.glb);
const browserProcess = await launchChromium(chromiumFlags(userDataDir));
let exitCode = 0;
try {
  const browser = await chromium.connectOverCDP(browserProcess.wsEndpoint);
  const context = browser.contexts()[0] ?? (await browser.newContext());
  const runs = {};
  for (const variant of args.variants.split(',')) {
    runs[variant] = await runVariant(context, url, variant);
    const renderer = runs[variant].renderer ?? '';
    console.error(`three.js ${variant}: ${runs[variant].median_ms.toFixed(1)} ms median on ${renderer}`);
    if (!/llvmpipe/i.test(renderer) && !args['allow-any-renderer']) {
      throw new Error(`WebGL renderer is '${renderer}', not Mesa's llvmpipe (--allow-any-renderer to time it anyway)`);
    }
  }
  const first = Object.values(runs)[0];
  const report = {
    glb: path.resolve(args.glb),
    renderer: first.renderer,
    vendor: first.vendor,
    gl_version: first.version,
    browser: browser.version(),
    three: first.three,
    chromium_flags: chromiumFlags(userDataDir).filter((f) => !f.startsWith('--user-data-dir') && f !== 'about:blank'),
    width: first.width,
    height: first.height,
    scene_triangles: first.scene_triangles,
    variants: Object.fromEntries(Object.entries(runs).map(([name, r]) => [name, {
      median_ms: r.median_ms, min_ms: r.min_ms, max_ms: r.max_ms,
      frames: r.frames, warmup: r.warmup,
      shadow_map_type: r.shadow_map_type, map_size: r.map_size, triangles_drawn: r.triangles_drawn,
      draw_calls: r.draw_calls, sync: r.sync, lights: r.lights, frame_ms: r.frame_ms,
      console: r.console,
    }])),
  };
  const json = JSON.stringify(report, null, 2);
  if (args.json) fs.writeFileSync(args.json, json + '\n');
  console.log(json);
  await browser.close();
} catch (error) {
  console.error(`error: ${error.stack ?? error}\n--- Chromium's log ---\n${browserProcess.log()}`);
  exitCode = 1;
} finally {
  browserProcess.process.removeAllListeners('exit');
  await stopProcessGroup(browserProcess.process.pid);
  server.close();
  fs.rmSync(userDataDir, { recursive: true, force: true, maxRetries: 5 });
}
process.exit(exitCode);
