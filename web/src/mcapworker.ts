// Reads an MCAP recording off the page's thread (mcap.ts): a large file takes seconds, during
// which the page keeps drawing and its WebSocket keeps being read.
import { recordingFromMcap } from './mcap';

self.onmessage = async (ev: MessageEvent<{ bytes: Uint8Array; label: string }>) => {
  try {
    const rec = await recordingFromMcap(ev.data.bytes, ev.data.label, 0.005, Infinity);
    self.postMessage({ ok: true, rec });
  } catch (e) {
    self.postMessage({ ok: false, error: (e as Error).message });
  }
};
