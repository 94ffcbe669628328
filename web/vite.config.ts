// Vite builds the client into web/dist (served by `graspd serve --web web/dist`). `npm run dev`
// serves it with hot reload and forwards /api (REST and WebSocket) to a graspd serve on
// GRASPD_URL (default http://127.0.0.1:8080; start that one with --allow-origin for the dev port).
import { defineConfig } from 'vitest/config';

const target = process.env.GRASPD_URL ?? 'http://127.0.0.1:8080';

export default defineConfig({
  build: { outDir: 'dist', emptyOutDir: true, chunkSizeWarningLimit: 1500, sourcemap: true },
  server: { proxy: { '/api': { target, ws: true, changeOrigin: false } } },
  test: { include: ['src/**/*.test.ts'], environment: 'node' },
});
