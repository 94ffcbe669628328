// Reading graspd's MCAP files with the reference reader (@mcap/core): the indexed reader for
// whole files, the streaming reader for files cut short. zstd chunks through @foxglove/wasm-zstd.
import { readFileSync } from 'node:fs';
import { spawnSync } from 'node:child_process';
import path from 'node:path';
import { fileURLToPath } from 'node:url';
import { McapIndexedReader, McapStreamReader } from '@mcap/core';
import zstd from '@foxglove/wasm-zstd';

const here = path.dirname(fileURLToPath(import.meta.url));
export const sourceDir = path.resolve(here, '../..');
export const graspdBin = process.env.GRASPD_BIN ?? path.join(sourceDir, 'build/server/graspd');

export const decompressHandlers = {
  zstd: (buffer, size) => zstd.decompress(buffer, Number(size)),
};

export async function zstdReady() { await zstd.isLoaded; }

/// An IReadable over bytes in memory.
export function bufferReadable(bytes) {
  return {
    size: async () => BigInt(bytes.byteLength),
    read: async (offset, length) => bytes.subarray(Number(offset), Number(offset + length)),
  };
}

export async function indexedReader(bytes) {
  await zstdReady();
  return McapIndexedReader.Initialize({ readable: bufferReadable(bytes), decompressHandlers });
}

/// Every record the streaming reader yields from `bytes` (chunks included, then their contents).
export async function streamRecords(bytes) {
  await zstdReady();
  const reader = new McapStreamReader({ includeChunks: true, decompressHandlers, validateCrcs: true });
  reader.append(bytes);
  const records = [];
  for (let r; (r = reader.nextRecord());) records.push(r);
  return records;
}

export function readBytes(file) { return new Uint8Array(readFileSync(file)); }

/// Runs the graspd binary; throws with its output when it fails.
export function graspd(args, options = {}) {
  const r = spawnSync(graspdBin, args, { encoding: 'utf8', timeout: 240000, ...options });
  if (r.status !== 0) throw new Error(`graspd ${args.join(' ')} exited ${r.status}: ${r.stdout} ${r.stderr}`);
  return r;
}
