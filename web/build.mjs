// Builds the viewer into web/dist: one classic-script bundle (viewer.js, so
// that the page also works from file://, where ES modules are blocked), the
// page and its stylesheet. The seamesh binary embeds web/dist at build time,
// so rerun this after changing web/src and commit web/dist.
import { build } from 'esbuild';
import { copyFileSync, mkdirSync, rmSync } from 'node:fs';
import { dirname, join } from 'node:path';
import { fileURLToPath } from 'node:url';

const here = dirname(fileURLToPath(import.meta.url));
const dist = join(here, 'dist');
rmSync(dist, { recursive: true, force: true });
mkdirSync(dist, { recursive: true });
await build({
  entryPoints: [join(here, 'src/main.js')],
  bundle: true,
  format: 'iife',
  minify: true,
  target: ['es2020'],
  legalComments: 'eof',
  outfile: join(dist, 'viewer.js'),
  logLevel: 'info',
});
for (const f of ['index.html', 'viewer.css']) copyFileSync(join(here, 'src', f), join(dist, f));
console.log('web/dist written');
