/// <reference types="vitest/config" />
import { defineConfig } from 'vite';
import { svelte } from '@sveltejs/vite-plugin-svelte';

// `boodle serve` serves dist/ from / and the API from /api/v1 on the same origin. For `npm run dev`
// against a running server, set BOODLE_URL=http://127.0.0.1:PORT and open the dev page with the
// server's ?token=… (the proxy forwards the cookie).
const target = process.env.BOODLE_URL ?? 'http://127.0.0.1:8765';

export default defineConfig({
  plugins: [svelte()],
  base: './',
  // es2022: src/ahead.ts's top-level await.
  build: { target: 'es2022', outDir: 'dist', emptyOutDir: true, chunkSizeWarningLimit: 1200, reportCompressedSize: true },
  server: { proxy: { '/api/v1/stream': { target, ws: true }, '/api/v1': { target } } },
  test: { include: ['tests/**/*.test.ts'], environment: 'node' },
});
