// The session's WebSocket (/api/v1/stream): JSON text events dispatched by their "type" (job,
// simulation, generation, ...) and binary simulation frames to the frame handlers. Reconnects
// with a capped backoff, so a server restart or a laptop waking up only costs a moment.

export interface StreamEvent {
  type: string;
  [key: string]: unknown;
}

export type EventHandler = (event: StreamEvent) => void;
export type FrameHandler = (frame: ArrayBuffer) => void;
export type ConnectionHandler = (connected: boolean) => void;

/** The part of the browser's WebSocket that the stream uses (tests pass a fake). */
export interface SocketLike {
  binaryType: string;
  onopen: ((ev: unknown) => void) | null;
  onclose: ((ev: unknown) => void) | null;
  onerror: ((ev: unknown) => void) | null;
  onmessage: ((ev: { data: unknown }) => void) | null;
  close(): void;
}

export type SocketFactory = (url: string) => SocketLike;

export interface Timers {
  setTimeout(fn: () => void, ms: number): unknown;
  clearTimeout(handle: unknown): void;
}

const kRealTimers: Timers = {
  setTimeout: (fn, ms) => globalThis.setTimeout(fn, ms),
  clearTimeout: (h) => globalThis.clearTimeout(h as ReturnType<typeof setTimeout>),
};

/** ws:// or wss:// URL of the stream on the page's own origin. */
export function streamUrl(location: { protocol: string; host: string }): string {
  return `${location.protocol === 'https:' ? 'wss' : 'ws'}://${location.host}/api/v1/stream`;
}

/** Reconnect delay after `attempt` failures: 0.5 s doubling to 8 s. */
export function backoffMs(attempt: number): number {
  return Math.min(8000, 500 * 2 ** Math.max(0, attempt));
}

export class Stream {
  private readonly handlers = new Map<string, Set<EventHandler>>();
  private readonly frameHandlers = new Set<FrameHandler>();
  private readonly connectionHandlers = new Set<ConnectionHandler>();
  private socket: SocketLike | null = null;
  private attempt = 0;
  private timer: unknown = null;
  private closed = false;
  connected = false;
  readonly url: string;
  private readonly factory: SocketFactory;
  private readonly timers: Timers;

  constructor(url: string, factory: SocketFactory = (u) => new WebSocket(u) as unknown as SocketLike, timers: Timers = kRealTimers) {
    this.url = url;
    this.factory = factory;
    this.timers = timers;
  }

  /** Calls `handler` for every event of `type` ("*" for all); returns the unsubscribe. */
  on(type: string, handler: EventHandler): () => void {
    let set = this.handlers.get(type);
    if (!set) this.handlers.set(type, (set = new Set()));
    set.add(handler);
    return () => set.delete(handler);
  }

  onFrame(handler: FrameHandler): () => void {
    this.frameHandlers.add(handler);
    return () => this.frameHandlers.delete(handler);
  }

  onConnection(handler: ConnectionHandler): () => void {
    this.connectionHandlers.add(handler);
    return () => this.connectionHandlers.delete(handler);
  }

  /** Routes one message: a text one as a JSON event, an ArrayBuffer as a frame. Malformed text
   *  is dropped (logged): a bad event must not take the stream down. */
  dispatch(data: unknown): void {
    if (data instanceof ArrayBuffer) {
      for (const h of this.frameHandlers) h(data);
      return;
    }
    if (typeof data !== 'string') return;
    let event: StreamEvent;
    try {
      event = JSON.parse(data) as StreamEvent;
    } catch {
      console.warn('stream: an event that is not JSON', data.slice(0, 120));
      return;
    }
    if (!event || typeof event.type !== 'string') return;
    for (const h of this.handlers.get(event.type) ?? []) h(event);
    for (const h of this.handlers.get('*') ?? []) h(event);
  }

  connect(): void {
    this.closed = false;
    this.open();
  }

  close(): void {
    this.closed = true;
    if (this.timer !== null) this.timers.clearTimeout(this.timer);
    this.timer = null;
    const s = this.socket;
    this.socket = null;
    if (s) s.close();
    this.setConnected(false);
  }

  private open(): void {
    let s: SocketLike;
    try {
      s = this.factory(this.url);
    } catch {
      this.scheduleReconnect();
      return;
    }
    s.binaryType = 'arraybuffer';
    this.socket = s;
    s.onopen = () => {
      this.attempt = 0;
      this.setConnected(true);
    };
    s.onmessage = (ev) => this.dispatch(ev.data);
    s.onerror = () => {};
    s.onclose = () => {
      if (this.socket !== s) return;
      this.socket = null;
      this.setConnected(false);
      this.scheduleReconnect();
    };
  }

  private scheduleReconnect(): void {
    if (this.closed || this.timer !== null) return;
    const delay = backoffMs(this.attempt++);
    this.timer = this.timers.setTimeout(() => {
      this.timer = null;
      if (!this.closed) this.open();
    }, delay);
  }

  private setConnected(connected: boolean): void {
    if (this.connected === connected) return;
    this.connected = connected;
    for (const h of this.connectionHandlers) h(connected);
  }
}
