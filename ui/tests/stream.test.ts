import { describe, expect, it, vi } from 'vitest';
import { Stream, backoffMs, streamUrl, type SocketLike, type Timers } from '../src/lib/stream';

class FakeSocket implements SocketLike {
  binaryType = 'blob';
  onopen: ((ev: unknown) => void) | null = null;
  onclose: ((ev: unknown) => void) | null = null;
  onerror: ((ev: unknown) => void) | null = null;
  onmessage: ((ev: { data: unknown }) => void) | null = null;
  closed = false;
  constructor(readonly url: string) {}
  close() { this.closed = true; }
}

function fakeTimers() {
  const queue: { fn: () => void; ms: number; id: number }[] = [];
  let id = 0;
  const timers: Timers = {
    setTimeout: (fn, ms) => { queue.push({ fn, ms, id: ++id }); return id; },
    clearTimeout: (h) => { const i = queue.findIndex((q) => q.id === h); if (i >= 0) queue.splice(i, 1); },
  };
  return { timers, queue, runNext: () => queue.shift()?.fn() };
}

describe('Stream dispatch', () => {
  it('routes text events by type, "*" sees all, and unsubscribing stops a handler', () => {
    const s = new Stream('ws://x', () => new FakeSocket('ws://x'));
    const jobs = vi.fn();
    const all = vi.fn();
    const off = s.on('job', jobs);
    s.on('*', all);
    s.dispatch('{"type":"job","id":"job-1","fraction":0.5}');
    s.dispatch('{"type":"simulation","step":3}');
    expect(jobs).toHaveBeenCalledTimes(1);
    expect(jobs.mock.calls[0][0]).toMatchObject({ id: 'job-1', fraction: 0.5 });
    expect(all).toHaveBeenCalledTimes(2);
    off();
    s.dispatch('{"type":"job","id":"job-2"}');
    expect(jobs).toHaveBeenCalledTimes(1);
  });

  it('sends binary messages to the frame handlers and drops malformed text', () => {
    const s = new Stream('ws://x', () => new FakeSocket('ws://x'));
    const frames = vi.fn();
    const any = vi.fn();
    s.onFrame(frames);
    s.on('*', any);
    const buf = new ArrayBuffer(8);
    s.dispatch(buf);
    const warn = vi.spyOn(console, 'warn').mockImplementation(() => {});
    s.dispatch('not json');
    s.dispatch('{"no":"type"}');
    warn.mockRestore();
    expect(frames).toHaveBeenCalledWith(buf);
    expect(any).not.toHaveBeenCalled();
  });
});

describe('Stream connection', () => {
  it('asks for arraybuffers, reports connection and reconnects with backoff', () => {
    const sockets: FakeSocket[] = [];
    const { timers, queue, runNext } = fakeTimers();
    const s = new Stream('ws://h/api/v1/stream', (u) => { const k = new FakeSocket(u); sockets.push(k); return k; }, timers);
    const states: boolean[] = [];
    s.onConnection((c) => states.push(c));
    const events = vi.fn();
    s.on('job', events);
    s.connect();
    expect(sockets).toHaveLength(1);
    expect(sockets[0].binaryType).toBe('arraybuffer');
    sockets[0].onopen?.({});
    sockets[0].onmessage?.({ data: '{"type":"job","id":"a"}' });
    expect(events).toHaveBeenCalledTimes(1);
    sockets[0].onclose?.({});
    expect(states).toEqual([true, false]);
    expect(queue[0].ms).toBe(500);
    runNext();
    expect(sockets).toHaveLength(2);
    sockets[1].onclose?.({});
    expect(queue[0].ms).toBe(1000);
    runNext();
    sockets[2].onopen?.({});
    expect(states).toEqual([true, false, true]);
    s.close();
    expect(sockets[2].closed).toBe(true);
    expect(queue).toHaveLength(0);
  });

  it('caps the backoff and builds the URL from the page', () => {
    expect(backoffMs(0)).toBe(500);
    expect(backoffMs(10)).toBe(8000);
    expect(streamUrl({ protocol: 'http:', host: '127.0.0.1:8080' })).toBe('ws://127.0.0.1:8080/api/v1/stream');
    expect(streamUrl({ protocol: 'https:', host: 'h' })).toBe('wss://h/api/v1/stream');
  });
});
