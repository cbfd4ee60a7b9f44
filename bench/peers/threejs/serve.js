// A static file server for the benchmark page: this folder (page.html, frame.js, node_modules/three)
// at /, and one glTF file at /scene.glb. Local only (127.0.0.1), read-only, no directory listings.
// Usage as a script, to look at a scene in any browser: node serve.js SCENE.glb [PORT]
import http from 'node:http';
import fs from 'node:fs';
import path from 'node:path';
import { fileURLToPath } from 'node:url';

const root = path.dirname(fileURLToPath(import.meta.url));
const types = { '.html': 'text/html', '.js': 'text/javascript', '.glb': 'model/gltf-binary', '.json': 'application/json' };

/** Starts the server on `port` (0: any free one); resolves to { server, url }. */
export function serve(glbPath, port = 0) {
  const glb = path.resolve(glbPath);
  const server = http.createServer((request, response) => {
    const urlPath = decodeURIComponent(new URL(request.url, 'http://localhost').pathname);
    const file = urlPath === '/scene.glb' ? glb : path.join(root, path.normalize(urlPath === '/' ? '/page.html' : urlPath));
    if (file !== glb && !file.startsWith(root + path.sep)) {
      response.writeHead(403).end();
      return;
    }
    fs.stat(file, (error, stat) => {
      if (error || !stat.isFile()) {
        response.writeHead(404).end();
        return;
      }
      response.writeHead(200, {
        'Content-Type': types[path.extname(file)] ?? 'application/octet-stream',
        'Content-Length': stat.size,
        'Cache-Control': 'no-store',
      });
      fs.createReadStream(file).pipe(response);
    });
  });
  return new Promise((resolve, reject) => {
    server.once('error', reject);
    server.listen(port, '127.0.0.1', () => resolve({ server, url: `http://127.0.0.1:${server.address().port}` }));
  });
}

if (process.argv[1] === fileURLToPath(import.meta.url)) {
  if (process.argv.length < 3) {
    console.error('usage: node serve.js SCENE.glb [PORT]');
    process.exit(2);
  }
  const { url } = await serve(process.argv[2], Number(process.argv[3] ?? 8017));
  console.log(`${url}/page.html?variant=pcf  (variant: none, basic or pcf; add &frames=N&warmup=N)`);
}
