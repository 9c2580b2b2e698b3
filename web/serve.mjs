// Serves the repository root on loopback (dependency-free) and prints the page's URL with
// the demo loaded. Usage: node web/serve.mjs [port]   (or PORT=…; default 8080; 0 = any free).
// Without web/node_modules (uPlot for the source page) it points at the committed
// single-file build pkg/cascal.html instead, which needs nothing installed.
import { createServer } from 'node:http';
import { readFile, stat } from 'node:fs/promises';
import { existsSync } from 'node:fs';
import { extname, join, normalize, sep } from 'node:path';
import { fileURLToPath } from 'node:url';

const root = fileURLToPath(new URL('..', import.meta.url));
const TYPES = {
  '.html': 'text/html; charset=utf-8', '.js': 'text/javascript; charset=utf-8', '.mjs': 'text/javascript; charset=utf-8',
  '.css': 'text/css; charset=utf-8', '.json': 'application/json', '.wasm': 'application/wasm', '.csv': 'text/csv; charset=utf-8',
  '.png': 'image/png', '.svg': 'image/svg+xml', '.ts': 'text/plain; charset=utf-8', '.md': 'text/plain; charset=utf-8',
};

export function startServer({ port = 8080, host = '127.0.0.1', quiet = false } = {}) {
  const server = createServer(async (req, res) => {
    try {
      const path = decodeURIComponent(new URL(req.url, 'http://x').pathname);
      const file = normalize(join(root, path));
      if (!file.startsWith(root.endsWith(sep) ? root : root + sep) || file.split(sep).includes('.git')) { res.writeHead(403).end('forbidden'); return; }
      let target = file;
      const s = await stat(target).catch(() => null);
      if (s && s.isDirectory()) target = join(target, 'index.html');
      const body = await readFile(target);
      res.writeHead(200, { 'content-type': TYPES[extname(target)] || 'application/octet-stream', 'cache-control': 'no-cache' });
      res.end(body);
    } catch {
      res.writeHead(404, { 'content-type': 'text/plain' }).end('not found');
    }
  });
  return new Promise((resolve, reject) => {
    server.once('error', reject);
    server.listen(port, host, () => {
      const { port: p } = server.address();
      const page = existsSync(join(root, 'web/node_modules/uplot')) ? 'web/index.html' : 'pkg/cascal.html';
      const url = `http://${host}:${p}/${page}#demo=bench`;
      if (!quiet) console.log(`cascal page: ${url}\n(serving ${root} on ${host}:${p}; Ctrl-C stops)`);
      resolve({ server, port: p, url });
    });
  });
}

if (process.argv[1] && fileURLToPath(import.meta.url) === normalize(process.argv[1])) {
  const port = Number(process.argv[2] ?? process.env.PORT ?? 8080);
  if (!Number.isInteger(port) || port < 0 || port > 65535) { console.error(`port: expected a whole number in [0, 65535], found "${process.argv[2] ?? process.env.PORT}"`); process.exit(2); }
  startServer({ port }).catch((e) => { console.error(`cannot listen on 127.0.0.1:${port}: ${e.message}`); process.exit(1); });
}
